// SPDX-License-Identifier: MIT
#pragma once
// Synthetic motion for the pipeline tests: analytic curves sampled at given
// times, with optional Gaussian noise from a seeded generator.
#include <cmath>
#include <functional>
#include <random>

#include "pipeline/sample.hpp"

namespace wandrec::pipeline::test {

using Curve = std::function<Eigen::Vector3d(double)>;

inline Samples sample_curve(const Curve& f, int n, double dt) {
  Samples s(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    s[static_cast<std::size_t>(i)].t = i * dt;
    s[static_cast<std::size_t>(i)].p = f(i * dt);
  }
  return s;
}

inline void add_noise(Samples& s, double sigma, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, sigma);
  for (Sample& x : s) x.p += Eigen::Vector3d(g(rng), g(rng), g(rng));
}

// Central-difference derivative of a curve (for reference velocities).
inline Eigen::Vector3d derivative(const Curve& f, double t, double h = 1e-5) {
  return (f(t + h) - f(t - h)) / (2.0 * h);
}

}  // namespace wandrec::pipeline::test
