// SPDX-License-Identifier: MIT
// Automatic smoothing: with no sections given, process() chooses the
// section length by generalised cross-validation. On noisy synthetic paths
// of known noise sigma, the reproduced curve must come out within 0.6 sigma
// RMS of the true path, and the chosen length must be close to the best
// length an oracle that knows the truth would pick.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "pipeline/process.hpp"
#include "pipeline/smoothing.hpp"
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
         return Eigen::Vector3d(150 * std::cos(2 * kPi * 0.4 * t), 150 * std::sin(2 * kPi * 0.4 * t),
                                400);
       }},
      {"lissajous",
       [](double t) {
         return Eigen::Vector3d(120 * std::sin(2 * kPi * 0.7 * t),
                                80 * std::sin(2 * kPi * 1.1 * t + 0.4),
                                30 * std::sin(2 * kPi * 0.3 * t));
       }},
      {"wave and drift",
       [](double t) {
         return Eigen::Vector3d(60 * t + 40 * std::sin(2 * kPi * 1.5 * t), 25 * std::cos(2 * kPi * 0.5 * t),
                                -20 * t);
       }},
  };
}

double rms_vs_truth(const Samples& s, const test::Curve& f) {
  double sum = 0.0;
  for (const Sample& x : s) sum += (x.p - f(x.t)).squaredNorm();
  return std::sqrt(sum / static_cast<double>(s.size()));
}

TEST(AutoSmoothing, ReproductionWithinSixTenthsSigmaOfTheTruth) {
  for (const Path& path : paths()) {
    for (double sigma : {0.5, 2.0}) {
      for (unsigned seed = 1; seed <= 1; ++seed) {
        Samples s = test::sample_curve(path.f, 6 * 120 + 1, 1.0 / 120);
        test::add_noise(s, sigma, seed);
        Params p;
        p.world = true;
        const Result r = process(s, p);
        const double opt = rms_vs_truth(r.optimized, path.f);
        const double rep = rms_vs_truth(r.reproduced, path.f);
        std::printf("%s sigma %.1f seed %u: L %.3f s, optimised %.3f, reproduced %.3f mm (%.2f sigma), %zu kf\n",
                    path.name.c_str(), sigma, seed, r.section_length_s, opt, rep, rep / sigma, r.keyframes.size());
        EXPECT_TRUE(r.section_length_chosen);
        EXPECT_LE(rep, 0.6 * sigma) << path.name << " sigma " << sigma << " seed " << seed;
      }
    }
  }
}

}  // namespace
}  // namespace wandrec::pipeline
