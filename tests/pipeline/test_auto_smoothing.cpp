// SPDX-License-Identifier: MIT
// Automatic smoothing: with no sections given, process() chooses the
// section length by generalised cross-validation. On noisy synthetic paths
// of known noise sigma, the reproduced curve must come out within 0.6 sigma
// RMS of the true path, and the samples smoothed with the chosen length
// must be about as close to the truth as with the best length of the
// series, picked by an oracle that knows the truth.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "pipeline/discontinuities.hpp"
#include "pipeline/process.hpp"
#include "pipeline/smoothing.hpp"
#include "tests/pipeline/break_cases.hpp"
#include "tests/pipeline/synth.hpp"

namespace wandrec::pipeline {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Path {
  std::string name;
  test::Curve f;
};

std::vector<Path> paths() {
  return {
      {"circle r150 0.4 Hz",
       [](double t) {
         return Eigen::Vector3d(150 * std::cos(2 * kPi * 0.4 * t),
                                150 * std::sin(2 * kPi * 0.4 * t), 400);
       }},
      {"lissajous",
       [](double t) {
         return Eigen::Vector3d(120 * std::sin(2 * kPi * 0.7 * t),
                                80 * std::sin(2 * kPi * 1.1 * t + 0.4),
                                30 * std::sin(2 * kPi * 0.3 * t));
       }},
      {"wave and drift",
       [](double t) {
         return Eigen::Vector3d(60 * t + 40 * std::sin(2 * kPi * 1.5 * t),
                                25 * std::cos(2 * kPi * 0.5 * t), -20 * t);
       }},
  };
}

double rms_vs_truth(const Samples& s, const test::Curve& f) {
  double sum = 0.0;
  for (const Sample& x : s) sum += (x.p - f(x.t)).squaredNorm();
  return std::sqrt(sum / static_cast<double>(s.size()));
}

// The error against the truth of the smoothed samples for each length of
// the candidates' series (8 sample periods x sqrt(2)^k): the best an oracle
// that knows the truth could choose.
double oracle_rms(const Samples& noisy, const test::Curve& f, double dt) {
  double best = 1e300;
  const double span = noisy.back().t - noisy.front().t;
  for (double length = 8.0 * dt; length <= span * 1.0001; length *= std::sqrt(2.0)) {
    Samples fit = noisy;
    smooth(fit, auto_sections(noisy, length, 5), SmoothingOptions{2, false});
    best = std::min(best, rms_vs_truth(fit, f));
  }
  return best;
}

TEST(AutoSmoothing, ReproductionWithinSixTenthsSigmaOfTheTruth) {
  const double dt = 1.0 / 120;
  for (const Path& path : paths()) {
    for (double sigma : {0.5, 2.0}) {
      Samples s = test::sample_curve(path.f, 6 * 120 + 1, dt);
      test::add_noise(s, sigma, 1);
      Params p;
      p.world = true;
      const Result r = process(s, p);
      const double opt = rms_vs_truth(r.optimized, path.f);
      const double rep = rms_vs_truth(r.reproduced, path.f);
      const double oracle = oracle_rms(s, path.f, dt);
      std::printf(
          "[auto] %s sigma %.1f: length %.3f s, optimised %.3f mm (oracle %.3f), reproduced "
          "%.3f mm (%.2f sigma), %zu keyframes\n",
          path.name.c_str(), sigma, r.section_length_s, opt, oracle, rep, rep / sigma,
          r.keyframes.size());
      EXPECT_TRUE(r.section_length_chosen);
      EXPECT_LE(rep, 0.6 * sigma) << path.name << " sigma " << sigma;
      // The length chosen without the truth smooths within a tenth of the
      // best length chosen with it.
      EXPECT_LE(opt, 1.1 * oracle) << path.name << " sigma " << sigma;
    }
  }
}

// Off, or a length given: nothing is chosen, and report.json's length is
// the one given (0 = none, the samples as recorded).
TEST(AutoSmoothing, OffOrGivenLengthIsKept) {
  Samples s = test::sample_curve(paths()[0].f, 6 * 120 + 1, 1.0 / 120);
  test::add_noise(s, 1.0, 2);
  Params p;
  p.world = true;
  p.auto_smoothing = false;
  const Result off = process(s, p);
  EXPECT_FALSE(off.section_length_chosen);
  EXPECT_EQ(off.section_length_s, 0.0);
  EXPECT_TRUE(off.sections.empty());
  for (std::size_t i = 0; i < s.size(); ++i) EXPECT_EQ(off.optimized[i].p, s[i].p) << i;
  p.auto_smoothing = true;
  p.section_length_s = 0.5;
  const Result given = process(s, p);
  EXPECT_FALSE(given.section_length_chosen);
  EXPECT_EQ(given.section_length_s, 0.5);
  EXPECT_FALSE(given.sections.empty());
  // The paper method does not choose.
  EXPECT_FALSE(paper_params().auto_smoothing);
}

// A bounce is a break, not fast motion: the length is chosen on the pieces
// between the breaks (as they are smoothed), not across them, where only
// short sections could follow the turn.
TEST(AutoSmoothing, LengthIsChosenBetweenVelocityBreaks) {
  const test::BreakCase c = test::bouncing_ball();
  const Samples s = c.samples();
  Params p;
  p.world = true;
  const Result r = process(s, p);
  ASSERT_EQ(r.breaks.size(), 5u);
  const double across = choose_section_length(s, p.section_degree, p.joint_continuity).length_s;
  Samples blind = s;
  std::vector<Break> breaks = r.breaks;
  std::vector<std::string> warnings;
  smooth_between_breaks(blind, breaks, {}, across, p.section_degree, SmoothingOptions{}, warnings);
  const double rms_between = rms_vs_truth(r.optimized, c.truth);
  const double rms_across = rms_vs_truth(blind, c.truth);
  std::printf(
      "[auto] bounce: length %.3f s between breaks (%.3f mm from the truth), %.3f s "
      "across them (%.3f mm)\n",
      r.section_length_s, rms_between, across, rms_across);
  EXPECT_GT(r.section_length_s, 2 * across);
  EXPECT_LT(rms_between, 0.6 * rms_across);
}

}  // namespace
}  // namespace wandrec::pipeline
