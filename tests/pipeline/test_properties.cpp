// SPDX-License-Identifier: MIT
// Property tests on random smooth curves (seeded): the reproduction passes
// exactly through every keyframe with the keyframe's velocity, and removing
// the noise never increases the keyframe count for the same curve.
#include <gtest/gtest.h>

#include <random>

#include "pipeline/bezier.hpp"
#include "pipeline/keyframes.hpp"
#include "pipeline/process.hpp"
#include "synth.hpp"

using namespace wandrec::pipeline;

namespace {
// Sum of three random sinusoids per axis (amplitudes up to 100 mm, periods 1..6 s).
test::Curve random_curve(std::mt19937& rng) {
  std::uniform_real_distribution<double> amp(10, 100), freq(1.0, 6.0), phase(0, 6.3);
  std::array<std::array<double, 9>, 3> c{};
  for (auto& axis : c) {
    for (int h = 0; h < 3; ++h) {
      axis[static_cast<std::size_t>(3 * h)] = amp(rng) / (h + 1);
      axis[static_cast<std::size_t>(3 * h + 1)] = 2 * 3.14159265 / freq(rng);
      axis[static_cast<std::size_t>(3 * h + 2)] = phase(rng);
    }
  }
  return [c](double t) {
    Eigen::Vector3d p;
    for (int a = 0; a < 3; ++a) {
      double v = 0;
      for (int h = 0; h < 3; ++h) {
        const auto& x = c[static_cast<std::size_t>(a)];
        v += x[static_cast<std::size_t>(3 * h)] *
             std::sin(x[static_cast<std::size_t>(3 * h + 1)] * t +
                      x[static_cast<std::size_t>(3 * h + 2)]);
      }
      p[a] = v;
    }
    return p;
  };
}
}  // namespace

TEST(Properties, ReproductionPassesThroughEveryKeyframeWithItsVelocity) {
  std::mt19937 rng(1234);
  for (int trial = 0; trial < 12; ++trial) {
    const test::Curve f = random_curve(rng);
    Samples in = test::sample_curve(f, 300, 1.0 / 60);
    test::add_noise(in, 0.5, static_cast<unsigned>(trial));
    Params p;
    p.rd_mm_s = 1e5;
    p.section_length_s = 1.0;
    p.tolerance_mm = trial % 2 ? 0.5 : 0.0;
    const Result r = process(in, p);
    ASSERT_GE(r.keyframes.size(), 2u);
    for (std::size_t j = 0; j < r.keyframes.size(); ++j) {
      const Keyframe& k = r.keyframes[j];
      // The keyframe is the optimised sample it names, and the curve through it.
      EXPECT_EQ(k.s.p, r.optimized[k.index].p);
      const CurvePoint c = evaluate(r.keyframes, k.s.t);
      EXPECT_LT((c.p - k.s.p).norm(), 1e-9 * (1 + k.s.p.norm())) << trial << " kf " << j;
      EXPECT_LT((c.v - k.s.v).norm(), 1e-9 * (1 + k.s.v.norm())) << trial << " kf " << j;
      // Velocity is continuous: from each side of an interior keyframe.
      if (j > 0 && j + 1 < r.keyframes.size()) {
        const CurvePoint l = evaluate_segment(r.keyframes[j - 1].s, k.s, k.s.t);
        const CurvePoint rr = evaluate_segment(k.s, r.keyframes[j + 1].s, k.s.t);
        EXPECT_LT((l.v - rr.v).norm(), 1e-9 * (1 + k.s.v.norm()));
        EXPECT_LT((l.p - rr.p).norm(), 1e-9 * (1 + k.s.p.norm()));
      }
    }
    if (p.tolerance_mm > 0) {
      EXPECT_LE(r.metrics.vs_optimized.position_mm.max, p.tolerance_mm);
    }
  }
}

// On the method's extraction itself (eq. 1 velocities, no smoothing): noise
// of at least 1/6 of a sample step (0.5 mm against ~3 mm steps) only adds
// turns and flips. Not asserted, because it is not a property: after
// smoothing, or with noise far below a step (0.05 mm: one curve in 20 lost
// one keyframe), the counts agree only up to where the angle rule happens to
// fire, +-1.
TEST(Properties, RemovingNoiseNeverIncreasesTheKeyframeCount) {
  std::mt19937 rng(777);
  for (int trial = 0; trial < 20; ++trial) {
    const test::Curve f = random_curve(rng);
    const Samples clean = test::sample_curve(f, 240, 1.0 / 30);
    Params p;
    p.rd_mm_s = 1e5;
    p.auto_smoothing = false;  // the extraction itself, on the samples as given
    const std::size_t kc = process(clean, p).keyframes.size();
    for (double sigma : {0.5, 1.0, 3.0}) {
      Samples noisy = clean;
      test::add_noise(noisy, sigma, static_cast<unsigned>(100 * trial + 10 * sigma));
      const std::size_t kn = process(noisy, p).keyframes.size();
      EXPECT_LE(kc, kn) << "trial " << trial << " sigma " << sigma;
    }
  }
}
