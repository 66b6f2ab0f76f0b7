// SPDX-License-Identifier: MIT
// The default outlier gate (pipeline/outliers.hpp, gate_outliers): real
// hand motion at its limits stays whole, jumps go, and the shipped crescent
// keeps every sample.
#include <gtest/gtest.h>

#include <iostream>
#include <numbers>
#include <random>

#include "break_cases.hpp"
#include "pipeline/io/csv.hpp"
#include "pipeline/noise.hpp"
#include "pipeline/outliers.hpp"
#include "pipeline/process.hpp"
#include "synth.hpp"

using namespace wandrec::pipeline;
using std::numbers::pi;

namespace {

// A hand at the gate's limits, 4 s: a circle of 900 mm radius at 3 m/s
// (it turns with 3^2 / 0.9 = 10 m/s^2 throughout), or a back-and-forth of
// 900 mm at 3.33 rad/s (3 m/s through the middle, 10 m/s^2 at the ends).
Samples hand_at_limits(bool circle, double rate_hz, double sigma, unsigned seed) {
  const double w = 3000.0 / 900.0;  // rad/s
  auto f = [=](double t) {
    if (circle) return Eigen::Vector3d(900 * std::cos(w * t), 900 * std::sin(w * t), 0);
    return Eigen::Vector3d(0, 0, 900 * std::sin(w * t));
  };
  Samples s = test::sample_curve(f, static_cast<int>(4 * rate_hz), 1.0 / rate_hz);
  test::add_noise(s, sigma, seed);
  return s;
}

GateSettings settings_for(const Samples& s) {
  GateSettings g;
  g.noise_mm = estimate_noise_mm(s);
  return g;
}

double peak_speed(const Samples& s) {
  double v = 0;
  for (std::size_t i = 1; i < s.size(); ++i) {
    v = std::max(v, (s[i].p - s[i - 1].p).norm() / (s[i].t - s[i - 1].t));
  }
  return v;
}

}  // namespace

TEST(Gate, HandMotionAtThreeMetresPerSecondAndTenGIsKeptWhole) {
  for (double rate : {30.0, 60.0, 120.0}) {
    for (double sigma : {0.3, 1.0, 2.0}) {
      for (unsigned seed = 1; seed <= 5; ++seed) {
        for (bool circle : {true, false}) {
          const Samples s = hand_at_limits(circle, rate, sigma, seed);
          const OutlierResult r = gate_outliers(s, settings_for(s));
          EXPECT_TRUE(r.removed.empty())
              << (circle ? "circle " : "back-and-forth ") << rate << " Hz, sigma " << sigma
              << ", seed " << seed << ": " << r.removed.size() << " removed";
          EXPECT_EQ(r.kept.size(), s.size());
        }
      }
    }
  }
  // The paper's speed rule at its 50 mm/s would keep almost nothing of it.
  const Samples s = hand_at_limits(true, 60, 1.0, 1);
  EXPECT_GT(peak_speed(s), 2900.0);
  EXPECT_GT(remove_outliers(s, 50.0).removed.size(), s.size() / 2);
}

TEST(Gate, MotionBeyondTheAllowanceIsNotAllKept) {
  // The 10 m/s^2 path against an allowance of a quarter of that: the
  // acceleration allowance is what keeps it, the gate is not simply open.
  const Samples s = hand_at_limits(false, 60, 0.0, 1);
  GateSettings g = settings_for(s);
  EXPECT_TRUE(gate_outliers(s, g).removed.empty());
  g.accel_mm_s2 = 2500;
  EXPECT_FALSE(gate_outliers(s, g).removed.empty());
}

TEST(Gate, SpikesAndABurstAreRemovedAndNothingElse) {
  for (double rate : {30.0, 60.0, 120.0}) {
    for (unsigned seed = 1; seed <= 5; ++seed) {
      Samples s = hand_at_limits(seed % 2 == 0, rate, 1.0, seed);
      std::mt19937 rng(seed);
      std::uniform_real_distribution<double> mag(80, 200), dir(-1, 1);
      std::vector<std::size_t> injected;
      auto jump = [&] {
        const Eigen::Vector3d d(dir(rng), dir(rng), dir(rng));
        return Eigen::Vector3d(mag(rng) * d.normalized());
      };
      // Single spikes, one right at the start and one at the end.
      for (std::size_t i : {std::size_t{0}, s.size() / 7, s.size() / 3, s.size() - 1}) {
        s[i].p += jump();
        injected.push_back(i);
      }
      // A burst of 3 samples displaced alike (a tracker locked on a wrong
      // pose for 3 frames).
      const std::size_t b = s.size() / 2;
      const Eigen::Vector3d d = jump();
      for (std::size_t i = b; i < b + 3; ++i) {
        s[i].p += d;
        injected.push_back(i);
      }
      // Two spikes with one good sample between.
      const std::size_t c = 3 * s.size() / 4;
      s[c].p += jump();
      s[c + 2].p += jump();
      injected.push_back(c);
      injected.push_back(c + 2);
      std::sort(injected.begin(), injected.end());
      const OutlierResult r = gate_outliers(s, settings_for(s));
      EXPECT_EQ(r.removed, injected) << rate << " Hz, seed " << seed;
    }
  }
}

TEST(Gate, ABounceIsMotionNotAnOutlier) {
  // The ball's velocity reverses by 5.6 m/s between two samples: far
  // beyond 10 m/s^2, but each side is a smooth run, so both are kept.
  const test::BreakCase c = test::bouncing_ball();
  const Samples s = c.samples();
  EXPECT_TRUE(gate_outliers(s, settings_for(s)).removed.empty());
}

TEST(Gate, ShortTakesAreKept) {
  Samples s = test::sample_curve([](double t) { return Eigen::Vector3d(t * 1e5, 0, 0); }, 3, 0.01);
  EXPECT_TRUE(gate_outliers(s, GateSettings{}).removed.empty());
  s.resize(1);
  EXPECT_TRUE(gate_outliers(s, GateSettings{}).removed.empty());
  EXPECT_TRUE(gate_outliers(Samples{}, GateSettings{}).kept.empty());
}

TEST(Gate, TheShippedCrescentKeepsEverySample) {
  const Samples s =
      read_samples_csv(std::string(WANDREC_SOURCE_DIR) + "/data/replay/crescent/poses.csv");
  ASSERT_EQ(s.size(), 166u);
  const Result r = process(s, Params{});
  EXPECT_EQ(r.metrics.outliers_removed, 0u);
  EXPECT_EQ(r.metrics.kept_points, 166u);
  // The paper's 50 mm/s drops most of it (the wand moves at up to 0.3 m/s).
  const Result paper = process(s, paper_params());
  EXPECT_GT(paper.metrics.outliers_removed, 100u);
  std::cout << "[gate] crescent: default keeps " << r.metrics.kept_points << " of " << s.size()
            << " (" << r.metrics.keyframes << " keyframes); paper method keeps "
            << paper.metrics.kept_points << "\n";
}
