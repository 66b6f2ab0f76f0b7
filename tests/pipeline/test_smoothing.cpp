// SPDX-License-Identifier: MIT
// Least-squares smoothing: accuracy at high degree, noise reduction, samples
// outside sections untouched, joints continuous, orientation on the tangent space.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <numbers>
#include <random>

#include "pipeline/keyframes.hpp"
#include "pipeline/orientation.hpp"
#include "pipeline/smoothing.hpp"
#include "synth.hpp"

using namespace wandrec::pipeline;
using wandrec::pipeline::test::sample_curve;

TEST(Legendre, MatchesClosedFormsAndDerivatives) {
  double v[5], d1[5], d2[5], d3[5];
  for (double x : {-1.0, -0.3, 0.0, 0.6, 1.0}) {
    legendre_basis(x, 4, 0, v);
    legendre_basis(x, 4, 1, d1);
    legendre_basis(x, 4, 2, d2);
    legendre_basis(x, 4, 3, d3);
    EXPECT_NEAR(v[2], 0.5 * (3 * x * x - 1), 1e-15);
    EXPECT_NEAR(v[3], 0.5 * (5 * x * x * x - 3 * x), 1e-15);
    EXPECT_NEAR(v[4], (35 * std::pow(x, 4) - 30 * x * x + 3) / 8, 1e-15);
    EXPECT_NEAR(d1[3], 0.5 * (15 * x * x - 3), 1e-14);
    EXPECT_NEAR(d1[4], (140 * x * x * x - 60 * x) / 8, 1e-14);
    EXPECT_NEAR(d2[4], (420 * x * x - 60) / 8, 1e-13);
    EXPECT_NEAR(d3[4], 840 * x / 8, 1e-13);
    EXPECT_NEAR(d3[3], 15.0, 1e-13);
  }
}

// A degree-20 polynomial (given by its roots, values of order 100 mm) is
// reproduced to 1e-6 mm with its analytic derivative: the monomial normal
// equations would lose every digit here (condition ~1e13 squared).
TEST(Smoothing, Degree20IsExactOnPolynomialData) {
  auto f = [](double t) {
    double y = 100.0;
    for (int r = 0; r < 20; ++r) y *= (t - (0.05 + 0.2 * r)) / 1.7;
    return y;
  };
  auto df = [&](double t) { return (f(t + 1e-6) - f(t - 1e-6)) / 2e-6; };
  Samples s =
      sample_curve([&](double t) { return Eigen::Vector3d(f(t), -f(t), 2 * t); }, 400, 0.01);
  const Samples truth = s;
  smooth(s, {{0.0, 3.99, 20}});
  double worst = 0, worst_v = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    worst = std::max(worst, (s[i].p - truth[i].p).norm());
    worst_v = std::max(worst_v, std::abs(s[i].v.x() - df(s[i].t)));
  }
  EXPECT_LT(worst, 1e-6);
  EXPECT_LT(worst_v, 1e-3);
  EXPECT_NEAR(s[100].v.z(), 2.0, 1e-9);
}

TEST(Smoothing, ReducesNoiseAndLeavesOutsideSamplesUnchanged) {
  const auto curve = [](double t) {
    return Eigen::Vector3d(80 * std::cos(t), 80 * std::sin(t), 10 * t);
  };
  Samples s = sample_curve(curve, 300, 1.0 / 30);
  test::add_noise(s, 2.0, 7);
  const Samples noisy = s;
  const auto fits = smooth(s, {{2.0, 8.0, 7}});
  ASSERT_EQ(fits.size(), 1u);
  double sq_before = 0, sq_after = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i].t < 2.0 || s[i].t > 8.0) {
      EXPECT_EQ(s[i].p, noisy[i].p) << i;
      continue;
    }
    sq_before += (noisy[i].p - curve(s[i].t)).squaredNorm();
    sq_after += (s[i].p - curve(s[i].t)).squaredNorm();
    ++n;
  }
  EXPECT_EQ(n, fits[0].count);
  // 8 parameters over 181 points: expected error sqrt(8/181) of the noise,
  // plus the bias of a degree-7 fit to 6 rad of circle (< 0.05 mm).
  EXPECT_LT(std::sqrt(sq_after / n), 0.35 * std::sqrt(sq_before / n));
  // Velocity from the analytic derivative: close to the true one, unlike eq. 1 on noise.
  const std::size_t mid = 150;
  EXPECT_LT((s[mid].v - test::derivative(curve, s[mid].t)).norm(), 5.0);
}

TEST(Smoothing, TooFewSamplesAndOverlapsAreErrors) {
  Samples s = sample_curve([](double t) { return Eigen::Vector3d(t, 0, 0); }, 10, 0.1);
  EXPECT_THROW(smooth(s, {{0.0, 0.5, 8}}), std::invalid_argument);
  EXPECT_THROW(smooth(s, {{0.0, 0.5, 1}, {0.4, 0.9, 1}}), std::invalid_argument);
  try {
    smooth(s, {{0.0, 0.5, 8}});
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "smoothing: section 0:0.5:8 holds 6 samples; degree 8 needs at least 9");
  }
}

// Two joined sections over data of one cubic: the constrained fit recovers
// it exactly (the cubic satisfies every constraint), and on noisy data the
// joint is continuous in value, velocity and acceleration.
TEST(Smoothing, JoinedSectionsAreContinuousAtTheJoint) {
  const auto cubic = [](double t) { return Eigen::Vector3d(t * t * t - 2 * t, 5 * t * t, -t); };
  Samples exact = sample_curve(cubic, 101, 0.02);
  smooth(exact, {{0.0, 1.0, 3}, {1.0, 2.0, 5}});
  for (const Sample& x : exact) EXPECT_LT((x.p - cubic(x.t)).norm(), 1e-10);

  Samples s = sample_curve(
      [](double t) { return Eigen::Vector3d(100 * std::sin(2 * t), 50 * std::cos(3 * t), 0); }, 181,
      1.0 / 60);
  test::add_noise(s, 1.0, 3);
  const auto fits = smooth(s, {{0.0, 1.5, 6}, {1.5, 3.0, 4}}, {3, true});
  ASSERT_EQ(fits.size(), 2u);
  EXPECT_EQ(fits[0].joined_to_next, 3);
  // Evaluate both sides' velocities just around the joint: the sample at t=1.5
  // starts the right section; its left neighbour ends the left one.
  const std::size_t j = fits[1].first;
  ASSERT_NEAR(s[j].t, 1.5, 1e-12);
  // A C3 joint makes the second difference of velocity smooth across it:
  const Eigen::Vector3d a_left = (s[j - 1].v - s[j - 2].v), a_right = (s[j + 1].v - s[j].v),
                        a_mid = (s[j].v - s[j - 1].v);
  EXPECT_LT((a_mid - 0.5 * (a_left + a_right)).norm(), 0.05 * a_mid.norm() + 1e-3);
}

// On a noisy arc that turns one way only, joined sections give no jump, no
// velocity kink and no inflection keyframe; two independent fits of the same
// sections leave a step at the joint far beyond the smooth path's.
TEST(Smoothing, JointMakesNoJumpAndNoSpuriousInflection) {
  const auto arc = [](double t) {
    return Eigen::Vector3d(115 * std::cos(t), 115 * std::sin(t), 0);
  };
  auto noisy = [&] {
    Samples s = sample_curve(arc, 121, 1.0 / 30);
    test::add_noise(s, 2.0, 21);
    return s;
  };
  Samples joined = noisy();
  const auto fits = smooth(joined, {{0.0, 2.0, 3}, {2.0, 4.0, 3}});
  const std::size_t j = fits[1].first;
  auto step_error = [&](const Samples& s) {  // deviation of the step from the trapezoid rule
    return (s[j].p - s[j - 1].p - 0.5 * (s[j].v + s[j - 1].v) * (s[j].t - s[j - 1].t)).norm();
  };
  EXPECT_LT(step_error(joined), 1e-3);
  // Velocity changes by about |a| dt = 115 mm/s^2 * dt across the joint: no kink.
  EXPECT_LT((joined[j].v - joined[j - 1].v).norm(), 1.5 * 115 * (1.0 / 30));
  EXPECT_TRUE(find_inflections(joined, InflectionTest::Turn, 1e-3).empty());

  Samples left = noisy(), right = noisy();
  smooth(left, {{0.0, 2.0 - 1e-6, 3}});
  smooth(right, {{2.0, 4.0, 3}});
  Samples ind = left;
  for (std::size_t i = j; i < ind.size(); ++i) ind[i] = right[i];
  EXPECT_GT(step_error(ind), 100 * step_error(joined));
}

// Exact check of the constrained optimum: compare with a dense null-space
// solution of the same problem (QR of the constraint matrix).
TEST(Smoothing, ChainSolutionIsTheConstrainedLeastSquaresOptimum) {
  Samples s =
      sample_curve([](double t) { return Eigen::Vector3d(30 * std::sin(5 * t), t, 0); }, 121, 0.01);
  test::add_noise(s, 0.5, 11);
  const Samples raw = s;
  smooth(s, {{0.0, 0.4, 4}, {0.4, 0.8, 3}, {0.8, 1.2, 5}}, {2, false});
  // Dense: unknowns c = [c0(5) c1(4) c2(6)], x channel only.
  const int deg[3] = {4, 3, 5};
  const double a[3] = {0.0, 0.4, 0.8}, b[3] = {0.4, 0.8, 1.2};
  const int off[3] = {0, 5, 9};
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(121, 15);
  Eigen::VectorXd y(121);
  for (int i = 0; i < 121; ++i) {
    const double t = raw[static_cast<std::size_t>(i)].t;
    const int k = t < 0.4 - 1e-12 ? 0 : (t < 0.8 - 1e-12 ? 1 : 2);
    double basis[6];
    legendre_basis((2 * t - a[k] - b[k]) / (b[k] - a[k]), deg[k], 0, basis);
    for (int c = 0; c <= deg[k]; ++c) A(i, off[k] + c) = basis[c];
    y(i) = raw[static_cast<std::size_t>(i)].p.x();
  }
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(6, 15);
  for (int jn = 0; jn < 2; ++jn) {
    for (int o = 0; o <= 2; ++o) {
      double bl[6], br[6];
      legendre_basis(1.0, deg[jn], o, bl);
      legendre_basis(-1.0, deg[jn + 1], o, br);
      const double hl = std::pow(2.0 / (b[jn] - a[jn]), o),
                   hr = std::pow(2.0 / (b[jn + 1] - a[jn + 1]), o);
      for (int c = 0; c <= deg[jn]; ++c) C(3 * jn + o, off[jn] + c) = bl[c] * hl;
      for (int c = 0; c <= deg[jn + 1]; ++c) C(3 * jn + o, off[jn + 1] + c) = -br[c] * hr;
    }
  }
  Eigen::HouseholderQR<Eigen::MatrixXd> qc(C.transpose());
  const Eigen::MatrixXd Q = qc.householderQ();
  const Eigen::MatrixXd Z = Q.rightCols(15 - 6);
  const Eigen::VectorXd z = (A * Z).householderQr().solve(y);
  const Eigen::VectorXd fit = A * (Z * z);
  for (int i = 0; i < 121; ++i) {
    EXPECT_NEAR(s[static_cast<std::size_t>(i)].p.x(), fit(i), 1e-9) << i;
  }
}

TEST(Smoothing, OrientationIsFittedOnTheTangentSpace) {
  // Rotation about a fixed axis by a quadratic angle, plus an offset rotation:
  // exactly representable, so a degree-2 fit reproduces it.
  const Eigen::Quaterniond base(Eigen::AngleAxisd(2.5, Eigen::Vector3d(0, 1, 1).normalized()));
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 0.2, -0.5).normalized();
  Samples s = sample_curve([](double t) { return Eigen::Vector3d(t, 0, 0); }, 50, 0.02);
  for (Sample& x : s)
    x.q = base * Eigen::Quaterniond(Eigen::AngleAxisd(0.8 * x.t * x.t - 0.3, axis));
  const Samples truth = s;
  smooth(s, {{0.0, 1.0, 2}});
  for (std::size_t i = 0; i < s.size(); ++i) {
    EXPECT_LT(angle_between(s[i].q, truth[i].q), 1e-9);
    EXPECT_NEAR(s[i].q.norm(), 1.0, 1e-12);
  }
  // Noisy orientations get closer to the truth.
  Samples n = truth;
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0.0, 0.02);
  for (Sample& x : n) x.q = x.q * quaternion_exp({g(rng), g(rng), g(rng)});
  double before = 0, after = 0;
  for (std::size_t i = 0; i < n.size(); ++i)
    before += std::pow(angle_between(n[i].q, truth[i].q), 2);
  smooth(n, {{0.0, 1.0, 2}});
  for (std::size_t i = 0; i < n.size(); ++i)
    after += std::pow(angle_between(n[i].q, truth[i].q), 2);
  EXPECT_LT(after, 0.3 * before);
}

// Joined sections' charts are blended across each joint: on a noisy steady
// turn the smoothed turn from one sample to the next changes about as
// little at the joints as anywhere else (without the blend, the two fits'
// difference would be a step at each joint).
TEST(Smoothing, OrientationIsContinuousAcrossTheJoints) {
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, 1, -0.4).normalized();
  Samples s = sample_curve([](double t) { return Eigen::Vector3d(t, 0, 0); }, 601, 0.01);
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0.0, 0.01);
  for (Sample& x : s)
    x.q = Eigen::Quaterniond(Eigen::AngleAxisd(0.8 * x.t, axis)) *
          quaternion_exp({g(rng), g(rng), g(rng)});
  std::vector<Section> sections(12);
  for (int k = 0; k < 12; ++k) sections[static_cast<std::size_t>(k)] = {0.5 * k, 0.5 * (k + 1), 3};
  smooth(s, sections);
  // The change of the turn between neighbouring steps (rad), in the
  // middle of the sections and at their joints.
  std::vector<double> inside, joints;
  for (std::size_t i = 1; i + 1 < s.size(); ++i) {
    const Eigen::Vector3d before = quaternion_log(s[i - 1].q.conjugate() * s[i].q);
    const Eigen::Vector3d after = quaternion_log(s[i].q.conjugate() * s[i + 1].q);
    const double change = (after - before).norm();
    const double to_joint = std::remainder(s[i].t, 0.5);
    (std::abs(to_joint) < 0.03 ? joints : inside).push_back(change);
  }
  std::sort(inside.begin(), inside.end());
  const double typical = inside[inside.size() * 9 / 10];  // 90th percentile
  const double worst = *std::max_element(joints.begin(), joints.end());
  EXPECT_LT(worst, 4.0 * typical) << "worst at a joint " << worst << " rad, typical " << typical;
}

TEST(Smoothing, AutoSectionsCoverTheRecordingAndMergeSparseParts) {
  Samples s = sample_curve([](double t) { return Eigen::Vector3d(t, 0, 0); }, 301, 0.01);
  const auto secs = auto_sections(s, 1.0, 5);
  ASSERT_EQ(secs.size(), 3u);
  EXPECT_EQ(secs.front().start, 0.0);
  EXPECT_EQ(secs.back().end, s.back().t);
  for (std::size_t i = 0; i + 1 < secs.size(); ++i) EXPECT_EQ(secs[i].end, secs[i + 1].start);
}

// A recording with a gap of 1.51 s (151 sample periods) in a circle at
// 1 rev/s: no section spans it, the chains end and start at its two
// samples, and the velocities there are the circle's (a polynomial across
// the gap, fitted to both sides, would give them any size).
TEST(Smoothing, AutoSectionsDoNotSpanAGap) {
  auto f = [](double t) {
    const double a = 2 * std::numbers::pi * t;
    return Eigen::Vector3d(100 * std::cos(a), 100 * std::sin(a), 0);
  };
  Samples g;
  for (int i = 0; i < 100; ++i) g.push_back({0.01 * i, f(0.01 * i)});
  for (int i = 0; i < 100; ++i) g.push_back({2.5 + 0.01 * i, f(2.5 + 0.01 * i)});
  for (const double length : {0.1, 0.3}) {
    const auto gs = auto_sections(g, length, 5);
    bool ends = false, starts = false;
    for (const Section& x : gs) {
      EXPECT_TRUE(x.end > x.start);
      EXPECT_FALSE(x.start < 0.99 + 1e-9 && x.end > 2.5 - 1e-9) << x.start << ":" << x.end;
      ends |= std::abs(x.end - 0.99) < 1e-12;
      starts |= std::abs(x.start - 2.5) < 1e-12;
    }
    EXPECT_TRUE(ends && starts) << length;
    Samples gg = g;
    const std::vector<SectionFit> fits = smooth(gg, gs);
    EXPECT_EQ(fits.size(), gs.size());
    for (const std::size_t i : {std::size_t{99}, std::size_t{100}}) {
      const double a = 2 * std::numbers::pi * gg[i].t;
      const Eigen::Vector3d v(-200 * std::numbers::pi * std::sin(a),
                              200 * std::numbers::pi * std::cos(a), 0);
      EXPECT_LT((gg[i].v - v).norm(), 0.01 * v.norm()) << length << " " << i;
    }
  }
  // Samples at even times: no gap, one chain as before.
  const auto even = auto_sections(sample_curve(f, 301, 0.01), 1.0, 5);
  ASSERT_EQ(even.size(), 3u);
  for (std::size_t i = 0; i + 1 < even.size(); ++i) EXPECT_EQ(even[i].end, even[i + 1].start);
}

// The reduced fit solves the same least-squares problem as a QR of the
// whole basis matrix, on uneven samples; samples on too few distinct times
// for the degree are reported as not full rank.
TEST(Smoothing, ReducedLegendreFitIsTheLeastSquaresSolution) {
  std::vector<double> x(50);
  for (int k = 0; k < 50; ++k)
    x[static_cast<std::size_t>(k)] = -1.0 + 2.0 * std::pow(k / 49.0, 1.7);
  Eigen::MatrixX3d B(50, 3);
  for (int k = 0; k < 50; ++k) {
    B.row(k) << std::sin(3 * x[k]), std::exp(x[k]), 1.0 / (2.0 + x[k]);
  }
  for (int degree : {0, 3, 6, 12}) {
    const LegendreFit f = reduce_legendre(x, B, degree);
    ASSERT_TRUE(f.full_rank);
    Eigen::MatrixXd A(50, degree + 1);
    std::vector<double> row(static_cast<std::size_t>(degree + 1));
    for (int k = 0; k < 50; ++k) {
      legendre_basis(x[k], degree, 0, row.data());
      for (int c = 0; c <= degree; ++c) A(k, c) = row[static_cast<std::size_t>(c)];
    }
    const Eigen::MatrixXd want = A.householderQr().solve(Eigen::MatrixXd(B));
    const Eigen::MatrixXd got = f.R.triangularView<Eigen::Upper>().solve(f.y);
    EXPECT_LT((got - want).cwiseAbs().maxCoeff(), 1e-10) << degree;
    EXPECT_LT((f.R.transpose() * f.R - A.transpose() * A).cwiseAbs().maxCoeff(), 1e-10);
  }
  // Samples crowded into the last tenth of the interval: A's condition is over
  // 1e6, where the normal equations would lose most digits; the fit is still
  // the least-squares solution.
  {
    std::vector<double> near_end;
    Eigen::MatrixX3d Bn(40, 3);
    for (int k = 0; k < 40; ++k) {
      near_end.push_back(0.9 + 0.1 * k / 39.0);
      Bn.row(k) << std::sin(20 * near_end.back()), near_end.back(), 1.0;
    }
    const int degree = 5;
    const LegendreFit f = reduce_legendre(near_end, Bn, degree);
    ASSERT_TRUE(f.full_rank);
    Eigen::MatrixXd A(40, degree + 1);
    std::vector<double> row(degree + 1);
    for (int k = 0; k < 40; ++k) {
      legendre_basis(near_end[k], degree, 0, row.data());
      for (int c = 0; c <= degree; ++c) A(k, c) = row[static_cast<std::size_t>(c)];
    }
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A);
    const auto& sv = svd.singularValues();
    ASSERT_GT(sv(0) / sv(sv.size() - 1), 1e6) << sv(0) / sv(sv.size() - 1);
    const Eigen::MatrixXd want = A.householderQr().solve(Eigen::MatrixXd(Bn));
    const Eigen::MatrixXd got = f.R.triangularView<Eigen::Upper>().solve(f.y);
    EXPECT_LT((got - want).cwiseAbs().maxCoeff(), 1e-9 * want.cwiseAbs().maxCoeff());
  }
  // Three distinct times cannot carry degree 4.
  const std::vector<double> clustered{-0.5, -0.5, 0.0, 0.0, 0.5, 0.5, 0.5};
  EXPECT_FALSE(reduce_legendre(clustered, Eigen::MatrixX3d::Ones(7, 3), 4).full_rank);
  EXPECT_TRUE(reduce_legendre(clustered, Eigen::MatrixX3d::Ones(7, 3), 2).full_rank);
}

// q and -q are the same orientation: recorded quaternions whose sign flips
// from sample to sample smooth to the same orientations as unflipped ones.
TEST(Smoothing, OrientationIgnoresTheSignOfEachQuaternion) {
  Samples a(240);
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double t = static_cast<double>(i) / 120.0;
    a[i].t = t;
    a[i].p = {100 * t, 0, 0};
    a[i].q = Eigen::Quaterniond(Eigen::AngleAxisd(0.8 * t + 0.01 * std::sin(37.0 * t),
                                                  Eigen::Vector3d(0.2, 1, 0.3).normalized()));
  }
  Samples b = a;
  for (std::size_t i = 0; i < b.size(); i += 2) b[i].q.coeffs() = -b[i].q.coeffs();
  const std::vector<Section> secs{{0.0, 1.0, 5}, {1.0, a.back().t, 5}};
  smooth(a, secs, SmoothingOptions{2, true});
  smooth(b, secs, SmoothingOptions{2, true});
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, angle_between(a[i].q, b[i].q));
  EXPECT_LT(worst, 1e-9);
}
