// SPDX-License-Identifier: MIT
// Velocity breaks (pipeline/discontinuities.hpp): detection on synthetic
// takes with known break instants, no false positive on smooth noisy motion,
// smoothing cut at the breaks, split tangents, and the reproduction against
// the truth.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <iostream>
#include <numbers>
#include <string>

#include "break_cases.hpp"
#include "pipeline/bezier.hpp"
#include "pipeline/discontinuities.hpp"
#include "pipeline/noise.hpp"
#include "pipeline/process.hpp"
#include "synth.hpp"

using namespace wandrec::pipeline;
using test::BreakCase;

namespace {

Params base_params() {
  Params p;
  p.rd_mm_s = 1e6;
  return p;
}

std::vector<Break> of_kind(const std::vector<Break>& b, BreakKind k) {
  std::vector<Break> out;
  for (const Break& x : b) {
    if (x.kind == k) out.push_back(x);
  }
  return out;
}

// Every true instant has exactly one break of the list within `tol_samples`
// samples, and the list has no other.
void expect_matches(const std::vector<Break>& found, const std::vector<double>& truth, double dt,
                    double tol_samples, const std::string& what) {
  EXPECT_EQ(found.size(), truth.size()) << what;
  for (double t : truth) {
    int n = 0;
    for (const Break& b : found) n += std::abs(b.t - t) <= tol_samples * dt ? 1 : 0;
    EXPECT_EQ(n, 1) << what << " at t = " << t;
  }
}

// Reproduction vs truth at every input sample (mm).
ErrorStats vs_truth(const Result& r, const test::Curve& truth) {
  std::vector<Eigen::Vector3d> a, b;
  for (std::size_t i = 0; i < r.input.size(); ++i) {
    a.emplace_back(r.reproduced[i].p + (r.relative ? r.origin : Eigen::Vector3d::Zero()));
    b.push_back(truth(r.input[i].t));
  }
  return point_error(a, b);
}

}  // namespace

TEST(Breaks, NoiseEstimateFromThirdDifferences) {
  for (double sigma : {0.1, 0.5, 2.0}) {
    BreakCase c = test::circle();
    c.sigma_mm = sigma;
    const double est = estimate_noise_mm(c.samples());
    EXPECT_NEAR(est, sigma, 0.1 * sigma) << sigma;
  }
  // The bounces (a few huge third differences) do not move the estimate.
  EXPECT_NEAR(estimate_noise_mm(test::bouncing_ball().samples()), 0.3, 0.03);
}

TEST(Breaks, BouncingBallEveryBounceWithinASample) {
  const BreakCase c = test::bouncing_ball();
  const Samples s = c.samples();
  const std::vector<Break> b = detect_breaks(s, base_params());
  ASSERT_EQ(c.jumps.size(), 5u);
  expect_matches(b, c.jumps, 1.0 / c.rate_hz, 1.0, "bounce");
  for (const Break& x : b) {
    EXPECT_EQ(x.kind, BreakKind::Jump);
    // The vertical velocity turns from -2801 to +2801 mm/s: a jump of 5602,
    // read a little short when the bounce is half a sample from the knot.
    EXPECT_NEAR(x.jump.z(), 2 * std::sqrt(2 * 9810.0 * 400), 0.12 * 5602) << x.t;
    EXPECT_LT(std::abs(x.jump.x()) + std::abs(x.jump.y()), 100) << x.t;
  }
}

// A break's jump and score are the window's own least-squares fit: the
// x+ coefficient of 1, x, x^2, x+, x+^2 over up to kBreakWindow samples each
// side (x = (t - t_i) / h, h the longer side), over h, and its size in
// standard errors. Checked with a frame dropped at every offset from 3 to
// 12 samples either side of each bounce, where evenly spaced windows and
// the one holding the gap meet.
TEST(Breaks, JumpIsTheWindowsLeastSquaresFitWithAFrameDropped) {
  const BreakCase c = test::bouncing_ball();
  const Samples all = c.samples();
  const double sigma = c.sigma_mm;
  for (int offset = -12; offset <= 12; ++offset) {
    if (std::abs(offset) < 3) continue;
    Samples s = all;
    // Drop one frame beside every bounce (from the last backwards).
    for (auto t = c.jumps.rbegin(); t != c.jumps.rend(); ++t) {
      const auto at = static_cast<std::ptrdiff_t>(std::lround(*t * c.rate_hz)) + offset;
      s.erase(s.begin() + at);
    }
    const std::vector<Break> found = detect_breaks(s, base_params(), sigma);
    ASSERT_EQ(found.size(), c.jumps.size()) << "offset " << offset;
    for (const Break& b : found) {
      const std::size_t i = b.index;
      const std::size_t L = std::min(kBreakWindow, i), R = std::min(kBreakWindow, s.size() - 1 - i);
      const double h = std::max(s[i + R].t - s[i].t, s[i].t - s[i - L].t);
      Eigen::MatrixXd X(static_cast<Eigen::Index>(L + R + 1), 5);
      Eigen::MatrixXd Y(X.rows(), 3);
      for (std::size_t k = 0; k <= L + R; ++k) {
        const double x = (s[i - L + k].t - s[i].t) / h, xp = std::max(x, 0.0);
        X.row(static_cast<Eigen::Index>(k)) << 1.0, x, x * x, xp, xp * xp;
        Y.row(static_cast<Eigen::Index>(k)) = s[i - L + k].p.transpose();
      }
      const Eigen::Vector3d coef = X.colPivHouseholderQr().solve(Y).row(3).transpose();
      const double var = (X.transpose() * X).inverse()(3, 3);
      const std::string where = "offset " + std::to_string(offset) + " t " + std::to_string(b.t);
      EXPECT_LT((b.jump - coef / h).norm(), 1e-6 * coef.norm() / h) << where;
      EXPECT_NEAR(b.score, coef.norm() / (sigma * std::sqrt(var)), 1e-6 * b.score) << where;
    }
  }
}

TEST(Breaks, HandSquareStopsAndGoes) {
  const BreakCase c = test::hand_square();
  const std::vector<Break> b = detect_breaks(c.samples(), base_params());
  // The minimum-jerk speed ramps smoothly: it is below 20 mm/s for the last
  // 35 ms (4 samples) of a stroke, and the speed fit spans 8 samples, so a
  // Stop or Go lies within 6 samples of the true rest.
  expect_matches(of_kind(b, BreakKind::Stop), c.stops, 1.0 / c.rate_hz, 6, "stop");
  expect_matches(of_kind(b, BreakKind::Go), c.goes, 1.0 / c.rate_hz, 6, "go");
  EXPECT_TRUE(of_kind(b, BreakKind::Jump).empty());
  // A stop speed of 0 turns rests off: the square's rests are not breaks
  // (its samples still lie below their noise's speed there).
  Params off = base_params();
  off.break_stop_mm_s = 0.0;
  EXPECT_TRUE(detect_breaks(c.samples(), off).empty());
}

TEST(Breaks, CornerAtSpeedIsAJump) {
  // An L at 300 mm/s with no slowing down, corner at t = 1.0041 s.
  const double tc = 1.0041;
  auto truth = [&](double t) {
    return t < tc ? Eigen::Vector3d(300 * t, 0, 0) : Eigen::Vector3d(300 * tc, 300 * (t - tc), 0);
  };
  Samples s = test::sample_curve(truth, 241, 1.0 / 120);
  test::add_noise(s, 0.3, 5);
  const std::vector<Break> b = detect_breaks(s, base_params());
  expect_matches(b, {tc}, 1.0 / 120, 1.0, "corner");
  ASSERT_EQ(b.size(), 1u);
  // The true jump is (-300, 300, 0) mm/s, half a sample from the knot at
  // the sample: its direction is kept, its size read up to a quarter short.
  const Eigen::Vector3d want(-300, 300, 0);
  EXPECT_GT(b[0].jump.normalized().dot(want.normalized()), std::cos(10 * std::numbers::pi / 180));
  EXPECT_GT(b[0].jump.norm(), 0.7 * want.norm());
  EXPECT_LT(b[0].jump.norm(), 1.1 * want.norm());
}

TEST(Breaks, NoneOnSmoothNoisyMotion) {
  const double pi = std::numbers::pi;
  struct Smooth {
    const char* name;
    test::Curve f;
    double sigma;
  };
  const std::vector<Smooth> cases = {
      {"circle 1 rev/s", test::circle().truth, 0.3},
      {"circle 1 rev/s sigma 1", test::circle().truth, 1.0},
      {"fast circle 1.5 rev/s",
       [&](double t) {
         return Eigen::Vector3d(100 * std::cos(3 * pi * t), 100 * std::sin(3 * pi * t), 0);
       },
       0.5},
      {"straight 300 mm/s", [](double t) { return Eigen::Vector3d(300 * t, -0.5 * 300 * t, 10); },
       0.5},
      {"lissajous",
       [&](double t) {
         return Eigen::Vector3d(120 * std::sin(2 * pi * 0.7 * t),
                                80 * std::sin(2 * pi * 1.1 * t + 0.4),
                                30 * std::sin(2 * pi * 0.3 * t));
       },
       0.5},
      {"sine reversal",
       [&](double t) { return Eigen::Vector3d(100 * std::sin(2 * pi * 0.8 * t), 0, 0); }, 0.3},
  };
  for (const Smooth& c : cases) {
    for (unsigned seed = 1; seed <= 5; ++seed) {
      Samples s = test::sample_curve(c.f, 361, 1.0 / 120);
      test::add_noise(s, c.sigma, seed);
      const std::vector<Break> b = detect_breaks(s, base_params());
      EXPECT_TRUE(b.empty()) << c.name << " seed " << seed << ": " << b.size()
                             << " breaks, first at " << (b.empty() ? 0.0 : b[0].t) << " s ("
                             << (b.empty() ? "" : to_string(b[0].kind)) << ")";
    }
  }
}

TEST(Breaks, SmoothingNeverStraddlesABreak) {
  const BreakCase c = test::bouncing_ball();
  Params p = base_params();
  p.sections = {{0.0, 3.0, 8}};
  const Result r = process(c.samples(), p);
  ASSERT_EQ(r.breaks.size(), 5u);
  for (const SectionFit& f : r.sections) {
    for (const Break& b : r.breaks) {
      // A fit may end or start on the break sample, never hold it inside.
      EXPECT_FALSE(b.index > f.first && b.index + 1 < f.first + f.count)
          << "section " << f.section.start << ":" << f.section.end << " holds break " << b.t;
    }
  }
  EXPECT_EQ(r.sections.size(), 6u);
}

TEST(Breaks, SplitTangentsAtABounce) {
  const BreakCase c = test::bouncing_ball();
  Params p = base_params();
  p.section_length_s = 0.5;
  p.tolerance_mm = 0.5;
  const Result r = process(c.samples(), p);
  std::size_t n_break = 0;
  const double v_impact = std::sqrt(2 * 9810.0 * 400);
  for (std::size_t j = 0; j < r.keyframes.size(); ++j) {
    const Keyframe& k = r.keyframes[j];
    if (k.reason != KeyframeReason::Break) {
      EXPECT_FALSE(k.v_in.has_value());
      continue;
    }
    ++n_break;
    ASSERT_TRUE(k.v_in.has_value());
    // Falling in, rising out, each near the impact speed (the break sample
    // is up to half a sample from the floor: 12 mm/s of gravity per ms).
    EXPECT_NEAR(k.v_in->z(), -v_impact, 80) << k.s.t;
    EXPECT_NEAR(k.s.v.z(), v_impact, 80) << k.s.t;
    // The curve arrives with v_in and leaves with v.
    ASSERT_GT(j, 0u);
    const CurvePoint before = evaluate_segment(r.keyframes[j - 1], k, k.s.t);
    const CurvePoint after = evaluate(r.keyframes, k.s.t);
    EXPECT_LT((before.v - *k.v_in).norm(), 1e-6);
    EXPECT_LT((after.v - k.s.v).norm(), 1e-6);
    EXPECT_LT((before.p - after.p).norm(), 1e-9);
  }
  EXPECT_EQ(n_break, 5u);
}

// One take processed with breaks on and off (automatic sections of 0.5 s,
// degree 5, bound 0.5 mm), each reproduction against the truth.
struct OnOff {
  Result on, off;
  ErrorStats e_on, e_off;
};

OnOff on_and_off(const BreakCase& c) {
  Params p = base_params();
  p.section_length_s = 0.5;
  p.tolerance_mm = 0.5;
  OnOff r;
  r.on = process(c.samples(), p);
  p.breaks = false;
  r.off = process(c.samples(), p);
  r.e_on = vs_truth(r.on, c.truth);
  r.e_off = vs_truth(r.off, c.truth);
  std::cout << "[" << c.name << "] breaks on: " << r.on.keyframes.size()
            << " keyframes, vs truth rms " << r.e_on.rms << " max " << r.e_on.max
            << " mm; off: " << r.off.keyframes.size() << " keyframes, rms " << r.e_off.rms
            << " max " << r.e_off.max << " mm\n";
  EXPECT_LE(r.on.metrics.vs_optimized.position_mm.max, 0.5);
  return r;
}

TEST(Breaks, ReproductionOfTheBounceAgainstTruth) {
  const OnOff r = on_and_off(test::bouncing_ball());
  // Between bounces a parabola: degree-5 smoothing of 68 samples of noise
  // 0.3 mm leaves about 0.3 sqrt(6/68) sqrt 3 = 0.15 mm (3-D); the
  // keyframes stay within the 0.5 mm bound of the smoothed samples.
  EXPECT_LT(r.e_on.rms, 0.3);
  EXPECT_LT(r.e_on.max, 0.9);
  // Smoothing over the bounces rounds them off by centimetres.
  EXPECT_GT(r.e_off.max, 10.0);
  // The ends, the 5 bounces, and per arc (6) its angle keyframe (the
  // direction turns by 174 degrees over an arc) and at most two that the
  // bound adds.
  EXPECT_LE(r.on.keyframes.size(), 2u + 5 + 3 * 6);
  EXPECT_LT(r.on.keyframes.size(), r.off.keyframes.size());
}

TEST(Breaks, SquareReproductionAgainstTruth) {
  const OnOff r = on_and_off(test::hand_square());
  EXPECT_LT(r.e_on.rms, 0.3);
  EXPECT_LT(r.e_on.max, 1.2);
  EXPECT_LT(r.e_on.rms, 0.6 * r.e_off.rms);
}

TEST(Breaks, OffLeavesTheResultAsWithout) {
  const BreakCase c = test::circle();
  Params p = base_params();
  p.section_length_s = 0.5;
  p.tolerance_mm = 0.5;
  const Result on = process(c.samples(), p);
  p.breaks = false;
  const Result off = process(c.samples(), p);
  EXPECT_TRUE(on.breaks.empty());
  ASSERT_EQ(on.keyframes.size(), off.keyframes.size());
  for (std::size_t j = 0; j < on.keyframes.size(); ++j) {
    EXPECT_EQ(on.keyframes[j].index, off.keyframes[j].index);
    EXPECT_EQ(on.keyframes[j].s.p, off.keyframes[j].s.p);
  }
}

TEST(Breaks, ShortPieceLowersTheSectionDegree) {
  const BreakCase c = test::bouncing_ball();
  Params p = base_params();
  p.sections = {{0.0, 0.3, 40}};  // 37 samples before the first bounce, degree 40
  const Result r = process(c.samples(), p);
  ASSERT_FALSE(r.sections.empty());
  EXPECT_LT(r.sections.front().section.degree, 40);
  bool warned = false;
  for (const std::string& w : r.warnings)
    warned |= w.find("cut at velocity breaks") != std::string::npos;
  EXPECT_TRUE(warned);
}
