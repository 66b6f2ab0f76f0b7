// SPDX-License-Identifier: MIT
// Orientation through many turns: smoothing in local charts, the angular
// error bound, and the reproduction of a spinning wand against the truth.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "pipeline/orientation.hpp"
#include "pipeline/process.hpp"
#include "pipeline/smoothing.hpp"
#include "synth.hpp"

using namespace wandrec::pipeline;

namespace {
constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

// A wand spinning `rev_s` turns per second about its own z axis while that
// axis nods slowly, carried along a slow circle; 60 Hz.
Eigen::Quaterniond spin_truth(double t, double rev_s) {
  return Eigen::AngleAxisd(0.4 * std::sin(1.3 * t), Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd(2.0 * kPi * rev_s * t, Eigen::Vector3d::UnitZ());
}

Samples spinning_wand(double seconds, double rev_s, double noise_deg, unsigned seed) {
  const int n = static_cast<int>(seconds * 60.0) + 1;
  Samples s = test::sample_curve(
      [](double t) {
        return Eigen::Vector3d(100 * std::cos(0.8 * t), 100 * std::sin(0.8 * t), 20 * t);
      },
      n, 1.0 / 60.0);
  std::mt19937 rng(seed);
  // Per-axis sigma so that the noise rotation angle has RMS noise_deg.
  std::normal_distribution<double> g(0.0, noise_deg * kDeg / std::sqrt(3.0));
  for (Sample& x : s) x.q = spin_truth(x.t, rev_s) * quaternion_exp({g(rng), g(rng), g(rng)});
  return s;
}

struct AngleStats {
  double rms = 0, max = 0;
};

AngleStats angle_vs_truth(const Samples& s, double rev_s) {
  AngleStats a;
  for (const Sample& x : s) {
    const double e = angle_between(x.q, spin_truth(x.t, rev_s)) / kDeg;
    a.rms += e * e;
    a.max = std::max(a.max, e);
  }
  a.rms = std::sqrt(a.rms / static_cast<double>(s.size()));
  return a;
}
}  // namespace

TEST(Turns, SmoothingFollowsThreeTurnsInOneSection) {
  // 3 turns within one degree-5 section; one chart for the section would wrap.
  Samples s = spinning_wand(2.0, 1.5, 0.3, 3);
  const AngleStats before = angle_vs_truth(s, 1.5);
  const std::vector<SectionFit> fits = smooth(s, {{0.0, 2.0, 5}});
  const AngleStats after = angle_vs_truth(s, 1.5);
  ASSERT_EQ(fits.size(), 1u);
  EXPECT_EQ(fits[0].orientation_unsmoothed, 0u);
  EXPECT_NEAR(before.rms, 0.3, 0.05);  // the noise as made
  EXPECT_LT(after.rms, 0.5 * before.rms);
  EXPECT_LT(after.max, 0.6);
  for (const Sample& x : s) EXPECT_NEAR(x.q.norm(), 1.0, 1e-12);
  std::cout << "three turns: noise rms " << before.rms << " deg, smoothed vs truth rms "
            << after.rms << " max " << after.max << " deg\n";
}

TEST(Turns, JoinedSectionsBlendWithoutAStep) {
  // Noise-free spin over joined sections: what is left is the fits' own bias
  // (a third of the 0.3 deg noise of the other cases at most), with no step
  // at the joints: each step between neighbours stays the spin's own.
  Samples s = spinning_wand(4.0, 1.5, 0.0, 1);
  smooth(s, auto_sections(s, 1.0, 5));
  const AngleStats e = angle_vs_truth(s, 1.5);
  EXPECT_LT(e.max, 0.1);
  const double step = 360.0 * 1.5 / 60.0;  // 9 degrees per sample
  for (std::size_t i = 1; i < s.size(); ++i) {
    EXPECT_NEAR(angle_between(s[i - 1].q, s[i].q) / kDeg, step, 0.2) << i;
  }
}

TEST(Turns, SpinningWandIsReproducedWithinTheAngleBound) {
  // 1.5 rev/s for 4 s at 60 Hz with 0.3 deg noise. The bound holds against
  // the optimised samples exactly; against the truth the reproduction can
  // only add the smoothing error (below the noise) to it.
  const Samples in = spinning_wand(4.0, 1.5, 0.3, 7);
  Params p;
  p.rd_mm_s = 2000;
  p.section_length_s = 1.0;
  p.section_degree = 5;
  p.tolerance_mm = 0.5;
  p.angle_tolerance_deg = 0.5;
  const Result r = process(in, p);
  EXPECT_LE(r.metrics.vs_optimized.orientation_deg.max, 0.5 + 1e-9);
  EXPECT_LE(r.metrics.vs_optimized.position_mm.max, 0.5 + 1e-9);
  const AngleStats opt = angle_vs_truth(r.optimized, 1.5);
  const AngleStats rep = angle_vs_truth(r.reproduced, 1.5);
  EXPECT_LT(opt.rms, 0.15);
  EXPECT_LT(rep.rms, 0.5 + 0.3);  // tolerance + noise
  EXPECT_LT(rep.max, 0.5 + opt.max + 1e-6);
  // Slerp follows the recorded turn only while neighbouring keyframes are
  // less than half a turn apart; the bound keeps them well inside that.
  for (std::size_t j = 1; j < r.keyframes.size(); ++j) {
    EXPECT_LT(angle_between(r.keyframes[j - 1].s.q, r.keyframes[j].s.q) / kDeg, 150.0);
  }
  std::cout << "spin: " << r.keyframes.size() << " keyframes for " << in.size()
            << " samples; optimised vs truth rms " << opt.rms << " max " << opt.max
            << " deg; reproduction vs truth rms " << rep.rms << " max " << rep.max << " deg\n";
}

TEST(Turns, AngleBoundAddsKeyframesWherePositionAloneDoesNot) {
  // A wand turning in place on a straight line: the position needs two
  // keyframes, the orientation many.
  Samples s =
      test::sample_curve([](double t) { return Eigen::Vector3d(50 * t, 0, 0); }, 121, 1.0 / 60.0);
  for (Sample& x : s) {
    x.q = Eigen::Quaterniond(Eigen::AngleAxisd(kPi * x.t * x.t, Eigen::Vector3d::UnitY()));
  }
  Params p;
  p.rd_mm_s = 1e6;
  p.tolerance_mm = 0.5;
  Result r = process(s, p);
  EXPECT_EQ(r.keyframes.size(), 2u);
  EXPECT_GT(r.metrics.vs_optimized.orientation_deg.max, 90.0);  // pi t^2 rad: 720 deg in 2 s
  p.angle_tolerance_deg = 1.0;
  r = process(s, p);
  EXPECT_GT(r.keyframes.size(), 10u);
  EXPECT_LE(r.metrics.vs_optimized.orientation_deg.max, 1.0 + 1e-9);
  EXPECT_LE(r.metrics.vs_optimized.position_mm.max, 0.5 + 1e-9);
}
