// SPDX-License-Identifier: MIT
// Keyframe extraction (eq. 3 readings, eq. 4, first/last) and the error bound.
#include <gtest/gtest.h>

#include <numbers>

#include "pipeline/bezier.hpp"
#include "pipeline/keyframes.hpp"
#include "pipeline/orientation.hpp"
#include "pipeline/smoothing.hpp"
#include "pipeline/velocity.hpp"
#include "synth.hpp"

using namespace wandrec::pipeline;
using std::numbers::pi;

namespace {
// Noise-free sine x = 40 theta, y = 100 sin theta, theta in [0, 5 pi] over
// n samples at 30 Hz, eq. 1 velocities.
Samples sine(int n) {
  Samples s(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    const double th = 5 * pi * k / (n - 1);
    s[static_cast<std::size_t>(k)].t = k / 30.0;
    s[static_cast<std::size_t>(k)].p = {40 * th, 100 * std::sin(th), 0};
  }
  compute_velocities(s);
  return s;
}

// A cubic in time and its velocity.
Eigen::Vector3d cubic(double t) {
  return {40 * t * t * t - 30 * t, 5 * t * t, 12 * t};
}
Eigen::Vector3d cubic_velocity(double t) {
  return {120 * t * t - 30, 10 * t, 12};
}

// n samples on the cubic at uneven times (every third 0.3 of a step late),
// with its velocities.
Samples on_cubic(std::size_t n) {
  Samples s(n);
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto x = static_cast<double>(i);
    s[i].t = (x + (i % 3 == 1 ? 0.3 : 0.0)) / 30;
    s[i].p = cubic(s[i].t);
    s[i].v = cubic_velocity(s[i].t);
  }
  return s;
}
}  // namespace

// 241 samples put the inflections theta = m pi exactly on samples 48 m, where
// the change of velocity is exactly zero (the chords on both sides are
// parallel): the look past the zero still finds each one, on that sample.
TEST(Keyframes, InflectionExactlyOnASampleIsFound) {
  const Samples s = sine(241);
  for (InflectionTest t : {InflectionTest::Turn, InflectionTest::VelocityChange}) {
    EXPECT_EQ(find_inflections(s, t, 1e-3), (std::vector<std::size_t>{48, 96, 144, 192}))
        << to_string(t);
  }
}

// The same with smoothed (analytic) velocities: two joined degree-12
// sections whose joint (t = 3.2 s, sample 96) is itself an inflection.
TEST(Keyframes, InflectionOnASampleAfterSmoothingAndOnAJoint) {
  Samples s = sine(241);
  smooth(s, {{0.0, 3.2, 12}, {3.2, 8.0, 12}});
  const auto infl = find_inflections(s, InflectionTest::Turn, 1e-3);
  ASSERT_EQ(infl.size(), 4u);
  for (std::size_t m = 0; m < 4; ++m) {
    EXPECT_LE(std::abs(static_cast<double>(infl[m]) - 48.0 * (m + 1)), 1.0) << m;
  }
}

TEST(Keyframes, LiteralReadingNeverFiresOnTheSine) {
  EXPECT_TRUE(find_inflections(sine(249), InflectionTest::Literal, 0).empty());
  // ... but fires where the motion reverses (V_i . V_{i+1} < 0 on one side only).
  Samples back =
      test::sample_curve([](double t) { return Eigen::Vector3d(std::sin(t), 0, 0); }, 40, 0.1);
  compute_velocities(back);
  EXPECT_FALSE(find_inflections(back, InflectionTest::Literal, 0).empty());
}

TEST(Keyframes, StraightStretchBetweenOppositeTurnsGivesOneKeyframeInTheMiddle) {
  // Quarter circle left, 21 samples straight, quarter circle right.
  Samples s;
  double t = 0;
  for (int i = 0; i <= 20; ++i, t += 0.1) {
    const double a = -pi / 2 + (pi / 2) * i / 20.0;
    s.push_back({t, {50 * std::cos(a), 50 + 50 * std::sin(a), 0}});
  }
  for (int i = 1; i <= 20; ++i, t += 0.1) s.push_back({t, {50, 50 + 2.0 * i, 0}});
  const Eigen::Vector3d c(100, 90, 0);
  for (int i = 1; i <= 20; ++i, t += 0.1) {
    const double a = pi - (pi / 2) * i / 20.0;
    s.push_back({t, c + Eigen::Vector3d(50 * std::cos(a), 50 * std::sin(a), 0)});
  }
  compute_velocities(s);
  const auto infl = find_inflections(s, InflectionTest::Turn, 1e-3);
  ASSERT_EQ(infl.size(), 1u);
  EXPECT_NEAR(static_cast<double>(infl[0]), 30.0, 1.0);
}

// Angle rule on a circle: one keyframe each time the direction has turned by
// more than R_K since the last; first and last always.
TEST(Keyframes, AngleRuleOnACircle) {
  const int n = 361;  // one degree per sample, 1.5 turns (540 degrees)
  Samples s(n);
  for (int i = 0; i < n; ++i) {
    const double a = 1.5 * 2 * pi * i / (n - 1);
    s[static_cast<std::size_t>(i)] = {0.01 * i, {100 * std::cos(a), 100 * std::sin(a), 0}};
  }
  compute_velocities(s);
  for (double rk : {90.0, 45.0, 100.0}) {
    Params p = paper_params();
    p.rk_deg = rk;
    const Keyframes k = extract_keyframes(s, p);
    // Keyframe j sits at the first sample past j*(rk + 1.5 deg step) or so:
    // count = floor(540 / step) with step = the first multiple of 1.5 > rk.
    const double step = (std::floor(rk / 1.5) + 1) * 1.5;
    const auto angle_kf = static_cast<std::size_t>(std::floor((540.0 - 1e-9) / step));
    EXPECT_EQ(k.size(), angle_kf + 2 - (std::fmod(540.0, step) == 0 ? 1 : 0)) << rk;
    EXPECT_EQ(k.front().reason, KeyframeReason::First);
    EXPECT_EQ(k.back().reason, KeyframeReason::Last);
    EXPECT_EQ(k.back().index, s.size() - 1);
    for (std::size_t j = 1; j + 1 < k.size(); ++j) EXPECT_EQ(k[j].reason, KeyframeReason::Angle);
  }
}

TEST(Keyframes, ErrorBoundAddsKeyframesUntilWithinTolerance) {
  const Samples s = sine(249);
  Params p = paper_params();
  p.rk_deg = 179;  // few keyframes from the rules
  const Keyframes coarse = extract_keyframes(s, p);
  auto max_err = [&](const Keyframes& k) {
    double e = 0;
    for (const Sample& x : s) e = std::max(e, (evaluate(k, x.t).p - x.p).norm());
    return e;
  };
  ASSERT_GT(max_err(coarse), 1.0);
  for (double tol : {1.0, 0.1, 0.01}) {
    p.tolerance_mm = tol;
    const Keyframes k = extract_keyframes(s, p);
    EXPECT_LE(max_err(k), tol) << tol;
    EXPECT_GT(k.size(), coarse.size());
    for (std::size_t j = 1; j < k.size(); ++j) EXPECT_LT(k[j - 1].index, k[j].index);
  }
}

// With the bound on, the rules' keyframes are seeds: those the bound does
// not need go. The sine at R_K = 20 gets an angle keyframe every few
// samples; within a 1 mm bound far fewer are kept, and within 0.1 mm fewer
// than the rules plus the bound's own, every sample still within it.
TEST(Keyframes, BoundDropsTheRuleKeyframesItDoesNotNeed) {
  const Samples s = sine(249);
  Params p = paper_params();
  p.rk_deg = 20;
  const Keyframes rules = extract_keyframes(s, p);
  std::size_t inflections = 0;
  for (const Keyframe& x : rules) inflections += x.reason == KeyframeReason::Inflection;
  ASSERT_EQ(inflections, 4u);
  ASSERT_GT(rules.size(), 30u);
  for (double tol : {1.0, 0.1}) {
    Keyframes unpruned = rules;
    refine_keyframes(s, unpruned, tol);
    p.tolerance_mm = tol;
    const Keyframes k = extract_keyframes(s, p);
    double worst = 0;
    for (const Sample& x : s) worst = std::max(worst, (evaluate(k, x.t).p - x.p).norm());
    EXPECT_LE(worst, tol) << tol;
    EXPECT_LT(k.size(), unpruned.size()) << tol;
    if (tol == 1.0) {
      EXPECT_LT(k.size(), rules.size() / 2);
    }
    EXPECT_EQ(k.front().index, 0u);
    EXPECT_EQ(k.back().index, s.size() - 1);
  }
}

// Dropping a keyframe refits the velocities of its two neighbours to the
// samples of the segments they shape. Samples on one cubic in time (at
// uneven times), with the first and last velocities wrong (zero) and bound
// keyframes on every fourth sample: the refits recover the cubic, whose one
// Hermite segment with the true end velocities is exact, so only the ends
// stay; with a keyframe that must stay in the middle (a rotation keyframe),
// it too gets the true velocity (all up to the small pull of the fit). One sample moved by twice
// the bound keeps a keyframe near it although the RMS over the take would allow the merge.
TEST(Keyframes, PruningRefitsTheNeighboursVelocities) {
  Samples s = on_cubic(61);
  s.front().v.setZero();
  s.back().v.setZero();
  enum Case { Alone, Middle, Bump };
  for (const Case c : {Alone, Middle, Bump}) {
    Samples x = s;
    if (c == Bump) x[45].p.z() += 0.02;
    Keyframes k;
    for (std::size_t i = 0; i < x.size(); i += 4) {
      k.push_back({x[i], i, i == 0 ? KeyframeReason::First : KeyframeReason::ErrorBound, {}});
      if (c == Middle && i == 32) k.back().reason = KeyframeReason::Rotation;
    }
    k.back().reason = KeyframeReason::Last;
    ASSERT_EQ(k.back().index, x.size() - 1);
    refine_keyframes(x, k, 0.01);  // the bump's sample
    prune_keyframes(x, k, ErrorBound{0.01, 0.0});
    double worst = 0;
    for (const Sample& y : x) worst = std::max(worst, (evaluate(k, y.t).p - y.p).norm());
    EXPECT_LE(worst, 0.01) << c;
    if (c == Bump) {
      EXPECT_GT(k.size(), 2u);
      continue;
    }
    ASSERT_EQ(k.size(), c == Middle ? 3u : 2u);
    // Within the pull towards the wrong velocities (1e-6 of the fit's
    // weight, about 30 mm/s off) of the truth.
    EXPECT_LT((k.front().s.v - cubic_velocity(x.front().t)).norm(), 5e-3);
    EXPECT_LT((incoming_velocity(k.back()) - cubic_velocity(x.back().t)).norm(), 5e-3);
    if (c == Middle) {
      EXPECT_EQ(k[1].index, 32u);
      EXPECT_LT((k[1].s.v - cubic_velocity(k[1].s.t)).norm(), 5e-3);
    }
    for (int j = 0; j <= 240; ++j) {
      const double t = x.back().t * j / 240;
      worst = std::max(worst, (evaluate(k, t).p - cubic(t)).norm());
    }
    EXPECT_LT(worst, 1e-3) << c;
  }
}

// A merged segment over the bound in one pass is tried again in the next when
// a neighbour's velocity has been refitted since. Samples on one cubic in
// time; the keyframe at 24 has a wrong velocity, so dropping the one at 8
// (its neighbours 0 and 16 refitted) first fails. With 16 a rotation
// keyframe, once 24 has gone and 16's velocity is refitted, the next pass
// drops 8 too; with 16 optional, 16 and 24 go, and the next pass drops 8
// with 0 and the last keyframe as its neighbours.
TEST(Keyframes, PruningRetriesAMergeOnceANeighbourIsRefitted) {
  const Samples s = on_cubic(33);
  for (const bool rotation : {true, false}) {
    Keyframes k;
    for (std::size_t i = 0; i < s.size(); i += 8) {
      k.push_back({s[i], i, KeyframeReason::ErrorBound, {}});
    }
    k.front().reason = KeyframeReason::First;
    if (rotation) k[2].reason = KeyframeReason::Rotation;
    k[3].s.v = Eigen::Vector3d(500, -300, 200);
    k.back().reason = KeyframeReason::Last;
    prune_keyframes(s, k, ErrorBound{0.01, 0.0});
    std::vector<std::size_t> at;
    for (const Keyframe& x : k) at.push_back(x.index);
    const std::vector<std::size_t> expected =
        rotation ? std::vector<std::size_t>{0, 16, 32} : std::vector<std::size_t>{0, 32};
    EXPECT_EQ(at, expected) << rotation;
    for (const Sample& y : s) EXPECT_LE((evaluate(k, y.t).p - y.p).norm(), 0.01);
  }
}

// A wand carried along a straight line (no rule of the path fires) while it
// turns 7 degrees per sample about a fixed axis, 693 degrees in all. The
// rotation rule puts a keyframe every 12 samples (84 degrees): the 13th step
// would be 91 degrees from the last keyframe, past the quarter-turn limit.
// Between them slerp is then the recorded turn exactly (a uniform turn about
// one axis); with only the first and last keyframes it would go 27 degrees
// the shorter way instead of 693 degrees round.
TEST(Keyframes, RotationRuleKeepsNeighboursWithinAQuarterTurn) {
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, 2) / 3.0;
  auto truth = [&](double steps) {
    return Eigen::Quaterniond(Eigen::AngleAxisd(7.0 * pi / 180.0 * steps, axis));
  };
  Samples s =
      test::sample_curve([](double t) { return Eigen::Vector3d(30 * t, 0, 0); }, 100, 1.0 / 30);
  for (std::size_t i = 0; i < s.size(); ++i) s[i].q = truth(static_cast<double>(i));
  compute_velocities(s);
  const Keyframes k = extract_keyframes(s, {});
  std::vector<std::size_t> idx, want;
  for (const Keyframe& x : k) idx.push_back(x.index);
  for (std::size_t i = 0; i <= 96; i += 12) want.push_back(i);
  want.push_back(99);
  EXPECT_EQ(idx, want);
  for (std::size_t j = 1; j + 1 < k.size(); ++j) EXPECT_EQ(k[j].reason, KeyframeReason::Rotation);
  double worst = 0;
  for (int j = 0; j <= 99 * 4; ++j) {  // between the samples too
    const double steps = j / 4.0;
    worst = std::max(worst, angle_between(evaluate(k, steps / 30.0).q, truth(steps)));
  }
  EXPECT_LT(worst * 180 / pi, 1e-9);

  // Steps of more than the limit: every sample is a keyframe, and each
  // neighbouring pair is one step apart.
  Samples fast =
      test::sample_curve([](double t) { return Eigen::Vector3d(30 * t, 0, 0); }, 5, 1.0 / 30);
  for (std::size_t i = 0; i < fast.size(); ++i) {
    fast[i].q = Eigen::AngleAxisd(100.0 * pi / 180.0 * static_cast<double>(i), axis);
  }
  compute_velocities(fast);
  EXPECT_EQ(extract_keyframes(fast, {}).size(), 5u);
}

TEST(Keyframes, SingleAndTwoSamples) {
  Samples one(1);
  EXPECT_EQ(extract_keyframes(one, {}).size(), 1u);
  Samples two(2);
  two[1].t = 1;
  two[1].p = {1, 0, 0};
  compute_velocities(two);
  const Keyframes k = extract_keyframes(two, {});
  ASSERT_EQ(k.size(), 2u) << k[1].index << " " << k[1].s.v.transpose() << " / "
                          << k[0].s.v.transpose();
  EXPECT_EQ(k[1].reason, KeyframeReason::Last);
}

// Exact placement. Samples whose eq. 1 velocities are unit vectors in the xy
// plane; turns_deg[j] is the turn from V_j to V_{j+1}, located at sample
// j + 1 (see find_inflections). Velocities are set directly (positions
// follow them), so each case states the turns the method sees.
namespace {
Samples from_turns(const std::vector<double>& turns_deg) {
  const std::size_t n = turns_deg.size() + 2;
  Samples s(n);
  std::vector<double> heading(n, 0.0);  // degrees; exact sums of the turns
  for (std::size_t i = 1; i + 1 < n; ++i) heading[i] = heading[i - 1] + turns_deg[i - 1];
  heading[n - 1] = heading[n - 2];
  for (std::size_t i = 0; i < n; ++i) {
    const double a = heading[i] * pi / 180.0;
    s[i].t = 0.1 * static_cast<double>(i);
    s[i].v = {std::cos(a), std::sin(a), 0.0};
    if (i > 0) s[i].p = s[i - 1].p + s[i - 1].v * 0.1;
  }
  return s;
}

std::vector<std::size_t> turn_flips(const std::vector<double>& turns_deg, double tol_deg = 1e-3) {
  return find_inflections(from_turns(turns_deg), InflectionTest::Turn, tol_deg);
}

using Idx = std::vector<std::size_t>;
}  // namespace

// Neighbouring samples turn opposite ways: the inflection is the one with
// the smaller turn; on an exact tie (mirror-image turns), the earlier.
TEST(KeyframePlacement, AdjacentOppositeTurnsPickTheSmallerTurn) {
  EXPECT_EQ(turn_flips({10, 10, 10, -5, -5, -5}), Idx{4});
  EXPECT_EQ(turn_flips({5, 5, 5, -10, -10, -10}), Idx{3});
  EXPECT_EQ(turn_flips({10, 10, -10, -10}), Idx{2});  // headings 0 10 20 10 0: a tie
}

// Straight samples (exactly zero turn) between opposite turns: the middle
// one; for an even number of them, the earlier of the two middles.
TEST(KeyframePlacement, StraightRunBetweenOppositeTurnsPicksItsMiddle) {
  EXPECT_EQ(turn_flips({10, 10, 0, 0, 0, -10, -10}), Idx{4});  // odd run: 3 4 5
  EXPECT_EQ(turn_flips({10, 10, 0, 0, -10, -10}), Idx{3});     // even run: 3 4
  EXPECT_EQ(turn_flips({10, 0, 0, 0, 0, 0, -10}), Idx{4});     // odd run: 2..6
  EXPECT_EQ(turn_flips({-10, -10, 0, 10, 10}), Idx{3});        // one straight sample
}

// Turns below the tolerance count as straight; of the two middles of an
// even run, the one that turns less is the inflection.
TEST(KeyframePlacement, EvenRunOfSmallTurnsPicksTheStraighterMiddle) {
  EXPECT_EQ(turn_flips({10, 10, 0.5, 0.2, -10}, 1.0), Idx{4});
  EXPECT_EQ(turn_flips({10, 10, 0.2, 0.5, -10}, 1.0), Idx{3});
  EXPECT_EQ(turn_flips({10, 10, 0.2, -0.5, -10}, 1.0), Idx{3});  // sign below tolerance is noise
  // With a smaller tolerance the same small turns are real: the flip is
  // then between the 0.2 and -0.5 turns, at the smaller.
  EXPECT_EQ(turn_flips({10, 10, 0.2, -0.5, -10}, 0.1), Idx{3});
  EXPECT_EQ(turn_flips({10, 10, 0.5, -0.2, -10}, 0.1), Idx{4});
}

// Several flips in one take, each placed by its own rule.
TEST(KeyframePlacement, EveryFlipOfAZigZagIsPlaced) {
  EXPECT_EQ(turn_flips({10, 10, -4, -4, 0, 0, 0, 6, 6, -3, -3}), (Idx{3, 6, 10}));
}

// extract_keyframes marks those samples as inflection keyframes, and the
// angle rule measures from the latest keyframe: with 10 degree turns and
// R_K = 45 it fires at the sample 50 degrees on, every fifth.
TEST(KeyframePlacement, KeyframesSitOnTheInflectionAndAngleSamples) {
  Params p = paper_params();  // the rules alone, no error bound to drop what they place
  p.rk_deg = 179;
  const Samples zig = from_turns({10, 10, 0, 0, 0, -10, -10});
  Keyframes k = extract_keyframes(zig, p);
  ASSERT_EQ(k.size(), 3u);
  EXPECT_EQ(k[1].index, 4u);
  EXPECT_EQ(k[1].reason, KeyframeReason::Inflection);
  EXPECT_EQ(k[2].index, zig.size() - 1);

  p.rk_deg = 45;
  const Samples arc = from_turns(std::vector<double>(21, 10.0));
  k = extract_keyframes(arc, p);
  Idx at;
  for (const Keyframe& f : k) at.push_back(f.index);
  EXPECT_EQ(at, (Idx{0, 5, 10, 15, 20, 22}));
  for (std::size_t j = 1; j + 1 < k.size(); ++j) EXPECT_EQ(k[j].reason, KeyframeReason::Angle);
  // An inflection resets the angle reference: 30 degrees left, then right.
  const Samples s = from_turns({10, 10, 10, -10, -10, -10, -10, -10, -10});
  k = extract_keyframes(s, p);
  at.clear();
  for (const Keyframe& f : k) at.push_back(f.index);
  EXPECT_EQ(at, (Idx{0, 3, 8, 10}));
}

// The segment curve against its definition: cubic Hermite positions and
// velocities, slerp orientations along the shorter arc (here the second
// quaternion is given with the far sign, and one pair is nearly equal).
TEST(SegmentCurve, IsHermiteAndShorterArcSlerp) {
  Sample a, b;
  a.t = 1.0;
  b.t = 1.5;
  a.p = {0, 0, 0};
  b.p = {30, -10, 5};
  a.v = {100, 0, 0};
  b.v = {0, 50, -20};
  a.q = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()));
  const Eigen::Quaterniond far(Eigen::AngleAxisd(2.0, Eigen::Vector3d(1, 2, 3).normalized()));
  for (const Eigen::Quaterniond& qb :
       {Eigen::Quaterniond(-far.coeffs()),
        Eigen::Quaterniond(Eigen::AngleAxisd(0.3 + 1e-9, Eigen::Vector3d::UnitX()))}) {
    b.q = qb;
    const SegmentCurve curve(a, b, b.v);
    for (double u : {0.0, 0.2, 0.5, 0.9, 1.0}) {
      const double t = a.t + 0.5 * u, T = 0.5;
      const double h00 = 2 * u * u * u - 3 * u * u + 1, h10 = u * u * u - 2 * u * u + u;
      const double h01 = -2 * u * u * u + 3 * u * u, h11 = u * u * u - u * u;
      const Eigen::Vector3d p = h00 * a.p + h10 * T * a.v + h01 * b.p + h11 * T * b.v;
      const CurvePoint c = curve.at(t);
      EXPECT_LT((c.p - p).norm(), 1e-12) << u;
      if (u == 0.0) {
        EXPECT_LT((c.v - a.v).norm(), 1e-9);
      }
      if (u == 1.0) {
        EXPECT_LT((c.v - b.v).norm(), 1e-9);
      }
      // slerp by its angle: the rotation from a travels u of the way to b.
      const double total = angle_between(a.q, b.q);
      EXPECT_NEAR(angle_between(a.q, c.q), u * total, 1e-9) << u;
      EXPECT_NEAR(angle_between(c.q, b.q), (1 - u) * total, 1e-9) << u;
      EXPECT_NEAR(c.q.norm(), 1.0, 1e-15);
    }
  }
}

// Evaluated over many samples at once, the curve gives what it gives at each
// time alone, to the bit: inside, at and outside the ends (clamped), and on
// a segment of no duration.
TEST(SegmentCurve, ManyTimesAtOnceAreEachTimeAlone) {
  Sample a, b;
  a.t = 2.0;
  b.t = 2.75;
  a.p = {10, 0, -4};
  b.p = {-20, 35, 8};
  a.v = {80, -30, 0};
  b.v = {-10, 60, 25};
  a.q = Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d(0, 1, 1).normalized()));
  b.q = Eigen::Quaterniond(Eigen::AngleAxisd(-1.1, Eigen::Vector3d(1, 0, 2).normalized()));
  Samples at(40);
  for (std::size_t i = 0; i < at.size(); ++i) at[i].t = 1.9 + 0.025 * static_cast<double>(i);
  for (const double end : {b.t, a.t}) {  // the second: no duration
    Sample e = b;
    e.t = end;
    const SegmentCurve curve(a, e, e.v);
    std::vector<Eigen::Vector3d> p(at.size());
    std::vector<Eigen::Quaterniond> q(at.size());
    curve.poses(at, p.data(), q.data());
    Samples out{Sample{}};  // appended after what is there
    curve.append_samples_at(at, out);
    ASSERT_EQ(out.size(), at.size() + 1);
    for (std::size_t i = 0; i < at.size(); ++i) {
      const CurvePoint c = curve.at(at[i].t);
      Eigen::Vector3d pi;
      Eigen::Quaterniond qi;
      curve.pose(at[i].t, pi, qi);
      EXPECT_EQ(p[i], pi) << end << " " << at[i].t;
      EXPECT_EQ(q[i].coeffs(), qi.coeffs()) << end << " " << at[i].t;
      const Sample& o = out[i + 1];
      EXPECT_EQ(o.t, at[i].t);
      EXPECT_EQ(o.p, c.p) << end << " " << at[i].t;
      EXPECT_EQ(o.v, c.v) << end << " " << at[i].t;
      EXPECT_EQ(o.q.coeffs(), c.q.coeffs()) << end << " " << at[i].t;
    }
  }
}

// The bound's shortcut never hides an error over the floor: for angles all
// over [0, 180] degrees it reports either the exact error or at most the floor.
TEST(BoundError, ReportsEveryErrorThatCanExceedTheFloor) {
  const BoundError error(ErrorBound{0.5, 0.5});
  Sample s;
  s.p = {0, 0, 0};
  s.q = Eigen::Quaterniond::Identity();
  int exact = 0;
  for (double deg = 0.0; deg <= 180.0; deg += 0.0137) {
    CurvePoint c;
    c.p = {0.1, 0, 0};  // 0.2 of the position bound
    c.q = Eigen::Quaterniond(
        Eigen::AngleAxisd(deg * pi / 180.0, Eigen::Vector3d(1, 1, 0).normalized()));
    const double want = std::max(0.2, deg / 0.5);
    for (double floor : {0.5, 1.0, 3.0}) {
      const double got = error.at(c, s, floor);
      if (want > floor) {
        EXPECT_NEAR(got, want, 1e-6 * want) << deg << " " << floor;
        ++exact;
      } else {
        EXPECT_LE(got, floor + 1e-12) << deg << " " << floor;
      }
    }
  }
  EXPECT_GT(exact, 30000);
}
