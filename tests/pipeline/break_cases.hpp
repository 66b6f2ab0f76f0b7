// SPDX-License-Identifier: MIT
#pragma once
// Synthetic takes with velocity breaks (and without) for the break tests and
// the yardstick comparison, each with its closed-form truth and the true
// break instants.
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "synth.hpp"

namespace wandrec::pipeline::test {

struct BreakCase {
  std::string name;
  Curve truth;
  double rate_hz = 120;
  double duration_s = 3;
  double sigma_mm = 0.3;
  unsigned seed = 1;
  std::vector<double> jumps;  // true velocity-jump instants (s)
  std::vector<double> stops;  // true instants a rest begins (s)
  std::vector<double> goes;   // true instants a rest ends (s)

  Samples samples() const {
    Samples s =
        sample_curve(truth, static_cast<int>(std::lround(duration_s * rate_hz)) + 1, 1.0 / rate_hz);
    add_noise(s, sigma_mm, seed);
    return s;
  }
};

// A ball dropped from 400 mm above the floor at 120 Hz, bouncing
// elastically (gravity 9810 mm/s^2, period 0.571 s, impact speed 2.8 m/s)
// while drifting 150 mm/s sideways; bounces at T/2 + kT, between samples.
inline BreakCase bouncing_ball() {
  BreakCase c;
  c.name = "bounce";
  const double g = 9810, H = 400;
  const double T = 2 * std::sqrt(2 * H / g);
  c.truth = [=](double t) {
    const double phi = std::fmod(t + T / 2, T) - T / 2;  // time since the apex
    return Eigen::Vector3d(150 * t, 20, H - 0.5 * g * phi * phi);
  };
  for (double tb = T / 2; tb < c.duration_s; tb += T) c.jumps.push_back(tb);
  c.seed = 7;
  return c;
}

// A 120 mm square drawn by hand at 120 Hz: each side a minimum-jerk stroke
// of 0.6 s bowed 2 mm sideways and 1 mm in z, with a 0.2 s rest before the
// first stroke, at every corner and at the end.
inline BreakCase hand_square() {
  BreakCase c;
  c.name = "square";
  const double side = 120, stroke = 0.6, rest = 0.2;
  const Eigen::Vector3d corner[5] = {
      {0, 0, 0}, {side, 0, 0}, {side, side, 0}, {0, side, 0}, {0, 0, 0}};
  c.duration_s = rest + 4 * (stroke + rest);
  c.truth = [=](double t) {
    double tt = t - rest;
    for (int k = 0; k < 4; ++k) {
      if (tt < 0) return corner[k];
      if (tt < stroke) {
        const double s = tt / stroke;
        const double m = s * s * s * (10 - 15 * s + 6 * s * s);  // minimum jerk
        const Eigen::Vector3d d = corner[k + 1] - corner[k];
        const Eigen::Vector3d side_dir(-d.y() / side, d.x() / side, 0);
        const double bow = std::sin(std::numbers::pi * m);
        return Eigen::Vector3d(corner[k] + m * d + 2.0 * bow * side_dir +
                               Eigen::Vector3d(0, 0, 1.0 * bow));
      }
      tt -= stroke + rest;
    }
    return corner[4];
  };
  for (int k = 0; k < 4; ++k) {
    const double go = rest + k * (stroke + rest);
    c.goes.push_back(go);
    c.stops.push_back(go + stroke);
  }
  c.seed = 11;
  return c;
}

// A circle of radius 100 mm at 1 rev/s, 3 s at 120 Hz: no break.
inline BreakCase circle() {
  BreakCase c;
  c.name = "circle";
  const double w = 2 * std::numbers::pi;
  c.truth = [=](double t) {
    return Eigen::Vector3d(100 * std::cos(w * t), 100 * std::sin(w * t), 5 * std::sin(3 * t));
  };
  c.seed = 3;
  return c;
}

}  // namespace wandrec::pipeline::test
