// SPDX-License-Identifier: MIT
// Velocity (eq. 1), outlier removal (eq. 2), orientation helpers, metrics.
#include <gtest/gtest.h>

#include <algorithm>
#include <numbers>
#include <random>
#include <vector>

#include "pipeline/median.hpp"
#include "pipeline/metrics.hpp"
#include "pipeline/orientation.hpp"
#include "pipeline/outliers.hpp"
#include "pipeline/velocity.hpp"
#include "synth.hpp"

using namespace wandrec::pipeline;

TEST(Velocity, ForwardDifferenceDividedByTimeStep) {
  Samples s(3);
  s[0].t = 0.0;
  s[1].t = 0.5;
  s[2].t = 0.75;
  s[1].p = {1, 2, 3};
  s[2].p = {2, 2, 3};
  compute_velocities(s);
  EXPECT_EQ(s[0].v, Eigen::Vector3d(2, 4, 6));
  EXPECT_EQ(s[1].v, Eigen::Vector3d(4, 0, 0));
  EXPECT_EQ(s[2].v, s[1].v);  // last takes its predecessor's
}

TEST(Outliers, SpeedTestAgainstLastKeptSampleScaledByTime) {
  // 100 mm/s along x at 10 Hz, R_D = 150 mm/s; two spikes and one double spike.
  Samples s = test::sample_curve([](double t) { return Eigen::Vector3d(100 * t, 0, 0); }, 50, 0.1);
  s[10].p.y() += 40;  // 40 mm in 0.1 s -> 400 mm/s
  s[20].p.z() -= 25;
  s[30].p.y() += 30;
  s[31].p.y() += 30;  // consecutive outliers: each compared with sample 29
  const OutlierResult r = remove_outliers(s, 150.0);
  EXPECT_EQ(r.removed, (std::vector<std::size_t>{10, 20, 30, 31}));
  EXPECT_EQ(r.kept.size(), 46u);
  // A sample after a gap is judged against the elapsed time: 3 steps of 10 mm
  // with R_D = 101 mm/s pass, a single 10.2 mm step would not.
  Samples g(3);
  g[1].t = 0.1;
  g[1].p.x() = 10.2;
  g[2].t = 0.3;
  g[2].p.x() = 30;
  const OutlierResult rg = remove_outliers(g, 101.0);
  EXPECT_EQ(rg.removed, (std::vector<std::size_t>{1}));
}

TEST(Orientation, EulerRoundTripAndLogExp) {
  for (double a : {-3.0, -1.2, 0.0, 0.4, 3.1}) {
    const Eigen::Vector3d e(a, 0.7 * std::sin(a), -a / 2);
    EXPECT_TRUE(euler_from_quaternion(quaternion_from_euler(e)).isApprox(e, 1e-12));
    const Eigen::Vector3d w(0.3 * a, -0.2, 0.9 * std::cos(a));
    EXPECT_TRUE(quaternion_log(quaternion_exp(w)).isApprox(w, 1e-12));
  }
  EXPECT_NEAR(angle_between(Eigen::Quaterniond::Identity(),
                            Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitY()))),
              0.5, 1e-15);
  // Sign of the quaternion does not matter.
  Eigen::Quaterniond q(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitY()));
  Eigen::Quaterniond mq(-q.w(), -q.x(), -q.y(), -q.z());
  EXPECT_NEAR(angle_between(q, mq), 0.0, 1e-15);
}

// The rotation vector of q and of -q is the same, with its angle in [0, pi]:
// a turn of 4 rad about an axis is one of 2 pi - 4 about the opposite axis.
TEST(Orientation, LogTakesTheShorterArc) {
  const Eigen::Vector3d axis = Eigen::Vector3d(2, -1, 2) / 3.0;
  for (double angle : {0.5, 3.0, 4.0, 6.0}) {
    const Eigen::Quaterniond q(Eigen::AngleAxisd(angle, axis));
    const Eigen::Quaterniond mq(-q.w(), -q.x(), -q.y(), -q.z());
    const double shorter = angle <= std::numbers::pi ? angle : angle - 2.0 * std::numbers::pi;
    EXPECT_TRUE(quaternion_log(q).isApprox(shorter * axis, 1e-12)) << angle;
    EXPECT_TRUE(quaternion_log(mq).isApprox(shorter * axis, 1e-12)) << angle;
  }
}

// Over many at once, the logarithm and the exponential give each what it
// gives alone, to the bit, across their series' ranges and beyond them.
TEST(Orientation, ManyLogsAndExpsAreEachAlone) {
  std::vector<Eigen::Vector3d> w;
  std::vector<Eigen::Quaterniond> q;
  const Eigen::Vector3d axis = Eigen::Vector3d(1, -2, 2) / 3.0;
  for (double angle : {0.0, 1e-5, 0.01, 0.2, 0.9, 1.6, 2.5, 3.1}) {
    w.emplace_back(angle * axis);
    q.emplace_back(Eigen::AngleAxisd(angle, axis));
    q.emplace_back(-q.back().coeffs() * 1.5);  // any sign and length
  }
  std::vector<Eigen::Quaterniond> exps(w.size());
  std::vector<Eigen::Vector3d> logs(q.size());
  quaternion_exp(w, exps.data());
  quaternion_log(q, logs.data());
  for (std::size_t i = 0; i < w.size(); ++i)
    EXPECT_EQ(exps[i].coeffs(), quaternion_exp(w[i]).coeffs()) << i;
  for (std::size_t i = 0; i < q.size(); ++i) EXPECT_EQ(logs[i], quaternion_log(q[i])) << i;
}

// The dot-product test agrees with angle_between on either side of the
// limit, for any sign and scale of the quaternions.
TEST(Orientation, RotationLimitIsTheAngleTest) {
  const Eigen::Vector3d axis = Eigen::Vector3d(1, -2, 2) / 3.0;
  const Eigen::Quaterniond a(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX()));
  for (double limit_deg : {10.0, 90.0, 170.0}) {
    const RotationLimit limit(limit_deg * std::numbers::pi / 180.0);
    for (double d : {-1e-6, 1e-6}) {
      const double angle = (limit_deg + d) * std::numbers::pi / 180.0;
      Eigen::Quaterniond b = a * Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis));
      for (double scale : {1.0, -3.0}) {
        b.coeffs() *= scale;
        EXPECT_EQ(limit.exceeded(a, b), d > 0) << limit_deg << " " << d << " " << scale;
      }
    }
  }
}

TEST(Metrics, RigidFitRecoversAKnownTransform) {
  std::vector<Eigen::Vector3d> a, b;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.rotate(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  T.pretranslate(Eigen::Vector3d(10, -20, 30));
  for (int i = 0; i < 20; ++i) {
    a.emplace_back(std::sin(i), std::cos(2 * i), 0.1 * i * i);
    b.push_back(T * a.back());
  }
  const Eigen::Isometry3d F = rigid_fit(a, b);
  EXPECT_TRUE(F.matrix().isApprox(T.matrix(), 1e-10));
  std::vector<Eigen::Vector3d> fa;
  fa.reserve(a.size());
  for (auto& x : a) fa.push_back(F * x);
  EXPECT_LT(point_error(fa, b).max, 1e-9);
}

TEST(Metrics, ErrorStatsAreRmsAndMax) {
  std::vector<Eigen::Vector3d> a{{0, 0, 0}, {0, 0, 0}}, b{{3, 4, 0}, {0, 0, 0}};
  const ErrorStats e = point_error(a, b);
  EXPECT_DOUBLE_EQ(e.rms, std::sqrt(25.0 / 2));
  EXPECT_EQ(e.max, 5.0);
}

// The median found through its bin equals nth_element's on values spread
// over many octaves, clustered in one bin, tied, with zeros, and at sizes
// on either side of the cut-over and of odd and even counts.
TEST(Median, UpperMedianIsNthElementsMiddle) {
  std::mt19937 rng(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(1.0, 1.0 + 1e-9);
  std::uniform_int_distribution<int> small(0, 3);
  const std::vector<std::size_t> sizes = {1, 2, 3, 1200, 65535, 65536, 65537, 216001};
  for (int kind = 0; kind < 5; ++kind) {
    for (const std::size_t n : sizes) {
      std::vector<double> v(n);
      for (std::size_t i = 0; i < n; ++i) {
        double& x = v[i];
        const auto t = static_cast<double>(i);
        switch (kind) {
          case 0: x = std::abs(normal(rng)) * std::exp(3.0 * normal(rng)); break;  // many octaves
          case 1: x = uniform(rng); break;                                         // one bin
          case 2: x = static_cast<double>(small(rng)); break;                      // ties, zeros
          case 3: x = 1.0 / 120.0 + 1e-6 * normal(rng); break;                     // sample steps
          default: x = (t + 1.0) / 120.0 - t / 120.0; break;  // steps apart in their last bits
        }
      }
      std::vector<double> sorted = v;
      std::sort(sorted.begin(), sorted.end());
      EXPECT_EQ(upper_median(v), sorted[n / 2]) << "kind " << kind << ", " << n << " values";
    }
  }
  // The middle rank just past a bin: the lower half all 1, the upper all 2.
  std::vector<double> halves(std::size_t{1} << 16, 2.0);
  std::fill(halves.begin() + static_cast<std::ptrdiff_t>(halves.size() / 2), halves.end(), 1.0);
  EXPECT_EQ(upper_median(halves), 2.0);
}
