// SPDX-License-Identifier: MIT
#pragma once
// A wand spinning `rev_s` turns per second about its own z axis while that
// axis nods slowly, carried along a slow helix; 60 Hz, with orientation
// noise of a given RMS angle. For the orientation tests and the methods'
// comparison.
#include <cmath>
#include <numbers>
#include <random>

#include "pipeline/orientation.hpp"
#include "synth.hpp"

namespace wandrec::pipeline::test {

inline Eigen::Vector3d spin_path(double t) {
  return Eigen::Vector3d(100 * std::cos(0.8 * t), 100 * std::sin(0.8 * t), 20 * t);
}

inline Eigen::Quaterniond spin_truth(double t, double rev_s) {
  return Eigen::AngleAxisd(0.4 * std::sin(1.3 * t), Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd(2.0 * std::numbers::pi * rev_s * t, Eigen::Vector3d::UnitZ());
}

inline Samples spinning_wand(double seconds, double rev_s, double noise_deg, unsigned seed) {
  const int n = static_cast<int>(seconds * 60.0) + 1;
  Samples s = sample_curve(spin_path, n, 1.0 / 60.0);
  std::mt19937 rng(seed);
  // Per-axis sigma so that the noise rotation angle has RMS noise_deg.
  std::normal_distribution<double> g(0.0, noise_deg * (std::numbers::pi / 180.0) / std::sqrt(3.0));
  for (Sample& x : s) x.q = spin_truth(x.t, rev_s) * quaternion_exp({g(rng), g(rng), g(rng)});
  return s;
}

}  // namespace wandrec::pipeline::test
