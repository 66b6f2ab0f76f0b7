// SPDX-License-Identifier: MIT
#pragma once
// Keyframe sets for the emitter tests: the shapes of the paper's three
// experiments (sine, circle, crescent; keyframes sampled from closed forms
// with their exact derivatives) and seeded random curves.
#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "emit/emit.hpp"

namespace wandrec::emit::testing {

inline pipeline::Keyframe key(double t, Eigen::Vector3d p, Eigen::Vector3d v, Eigen::Quaterniond q,
                              pipeline::KeyframeReason r = pipeline::KeyframeReason::Angle) {
  pipeline::Keyframe k;
  k.s.t = t;
  k.s.p = p;
  k.s.v = v;
  k.s.q = q.normalized();
  k.reason = r;
  return k;
}

inline void mark_ends(pipeline::Keyframes& ks) {
  for (std::size_t i = 0; i < ks.size(); ++i) ks[i].index = 3 * i;
  ks.front().reason = pipeline::KeyframeReason::First;
  ks.back().reason = pipeline::KeyframeReason::Last;
}

// Heading about z along the velocity (a wand carried along the path).
inline Eigen::Quaterniond heading(const Eigen::Vector3d& v, double tilt) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(std::atan2(v.y(), v.x()), Eigen::Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitX()));
}

// Experiment 1: y = 80 sin(2 pi x / 200) in the XY plane, x = 40 t, 11 keyframes.
inline EmitInput sine_case() {
  EmitInput in;
  in.name = "exp1_sine";
  in.source = "experiment 1: generated sine curve";
  const double w = 2 * std::numbers::pi * 40.0 / 200.0;
  for (int i = 0; i <= 10; ++i) {
    const double t = 0.5 * i + 0.05 * std::sin(i);  // not uniform
    const Eigen::Vector3d p(40 * t, 80 * std::sin(w * t), 0);
    const Eigen::Vector3d v(40, 80 * w * std::cos(w * t), 0);
    in.keyframes.push_back(key(t, p, v, heading(v, 0.0), pipeline::KeyframeReason::Inflection));
  }
  mark_ends(in.keyframes);
  in.origin = Eigen::Vector3d(250, -120.5, 30);
  return in;
}

// Experiment 2: circle of radius 115 mm at 7 rev/min, 16 keyframes over 10.8 s.
inline EmitInput circle_case() {
  EmitInput in;
  in.name = "exp2_circle";
  in.source = "experiment 2: motor-driven circle r=115 mm, 7 rev/min";
  const double r = 115.0, w = 2 * std::numbers::pi * 7.0 / 60.0;
  for (int i = 0; i < 16; ++i) {
    const double t = 0.1 + 10.8 * i / 15.0;
    const Eigen::Vector3d p(r * std::cos(w * t), r * std::sin(w * t), 12.0);
    const Eigen::Vector3d v(-r * w * std::sin(w * t), r * w * std::cos(w * t), 0);
    in.keyframes.push_back(key(t, p, v, heading(v, 0.3)));
  }
  mark_ends(in.keyframes);
  in.origin = Eigen::Vector3d(0, 0, 0);
  in.relative = false;
  in.playback.loop = true;
  in.playback.start = 2.5;
  return in;
}

// Experiment 3: a hand-drawn crescent. Outer arc (centre 0, radius 100,
// -90 deg to 90 deg), then the inner arc back between the same tips (centre
// (-50, 0), radius sqrt(50^2 + 100^2)), the hand slowing to rest at the tips
// (smoothstep timing) with a 5 mm wobble in z; 12 keyframes.
inline EmitInput crescent_case() {
  EmitInput in;
  in.name = "exp3-crescent";
  in.source = "experiment 3: crescent drawn by hand";
  const double pi = std::numbers::pi;
  const double half = 3.0;  // s per arc
  const double ri = std::sqrt(50.0 * 50.0 + 100.0 * 100.0), ai = std::atan2(100.0, 50.0);
  auto arc = [&](double tl, double R, double cx, double a0, double a1, Eigen::Vector3d& p,
                 Eigen::Vector3d& v) {
    const double u = tl / half;
    const double s = 3 * u * u - 2 * u * u * u, ds = (6 * u - 6 * u * u) / half;
    const double a = a0 + (a1 - a0) * s, da = (a1 - a0) * ds;
    p = Eigen::Vector3d(cx + R * std::cos(a), R * std::sin(a), 5 * std::sin(2 * pi * u));
    v = Eigen::Vector3d(-R * std::sin(a) * da, R * std::cos(a) * da,
                        5 * 2 * pi * std::cos(2 * pi * u) / half);
  };
  for (int i = 0; i < 12; ++i) {
    const double t = 2 * half * i / 11.0;
    Eigen::Vector3d p, v;
    if (t <= half) {
      arc(t, 100, 0, -pi / 2, pi / 2, p, v);
    } else {
      arc(t - half, ri, -50, ai, -ai, p, v);
    }
    const Eigen::Quaterniond q(Eigen::AngleAxisd(0.4 * t, Eigen::Vector3d(1, 2, 3).normalized()));
    in.keyframes.push_back(key(t, p, v, q));
  }
  mark_ends(in.keyframes);
  in.origin = Eigen::Vector3d(-310.25, 42, 1000.125);
  in.playback.time_scale = 1.5;
  return in;
}

// Random keyframes: positions within +-200 mm, velocities within +-150 mm/s,
// random unit quaternions with random signs (tests the shorter arc), time
// steps 0.05..0.6 s, span below 8 s (the glTF float32 time bound).
inline EmitInput random_case(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> pos(-200, 200), vel(-150, 150), dt(0.05, 0.6), g(-1, 1);
  std::uniform_int_distribution<int> count(2, 13);
  EmitInput in;
  in.name = "random_" + std::to_string(seed);
  in.source = "random seed " + std::to_string(seed);
  const int n = count(rng);
  double t = dt(rng) - 0.3;
  for (int i = 0; i < n; ++i) {
    Eigen::Quaterniond q(g(rng), g(rng), g(rng), g(rng));
    if (q.norm() < 1e-3) q = Eigen::Quaterniond::Identity();
    in.keyframes.push_back(
        key(t, {pos(rng), pos(rng), pos(rng)}, {vel(rng), vel(rng), vel(rng)}, q));
    t += dt(rng);
  }
  mark_ends(in.keyframes);
  in.origin = Eigen::Vector3d(pos(rng), pos(rng), pos(rng));
  in.relative = seed % 2 == 0;
  in.playback.start = g(rng) * 3;
  in.playback.time_scale = 0.5 + std::abs(g(rng)) * 2;
  in.playback.loop = seed % 3 == 0;
  return in;
}

// A wand spinning 1.5 rev/s about its nodding z axis along a slow
// arc: 5.85 turns in 3.9 s, keyframes 0.15 s (81 degrees of spin) apart as the rotation
// rule keeps them, quaternion signs alternating (the same rotations).
inline EmitInput spin_case() {
  EmitInput in;
  in.name = "spin";
  in.source = "a wand spinning 1.5 rev/s";
  const double pi = std::numbers::pi;
  for (int i = 0; i <= 26; ++i) {
    const double t = 0.15 * i;
    const Eigen::Vector3d p(100 * std::cos(0.8 * t), 100 * std::sin(0.8 * t), 20 * t);
    const Eigen::Vector3d v(-80 * std::sin(0.8 * t), 80 * std::cos(0.8 * t), 20);
    Eigen::Quaterniond q(Eigen::AngleAxisd(0.4 * std::sin(1.3 * t), Eigen::Vector3d::UnitX()) *
                         Eigen::AngleAxisd(3 * pi * t, Eigen::Vector3d::UnitZ()));
    if (i % 2) q.coeffs() = -q.coeffs();
    in.keyframes.push_back(key(t, p, v, q, pipeline::KeyframeReason::Rotation));
  }
  mark_ends(in.keyframes);
  in.origin = Eigen::Vector3d(20, 30, 40);
  return in;
}

// A ball bouncing elastically off the floor z = 0 while drifting along x
// and turning: keyframes at every apex and every bounce, where the velocity
// jumps from falling to rising (split tangents, reason break). Between them
// the Hermite with these velocities is the exact parabola.
inline EmitInput bounce_case() {
  EmitInput in;
  in.name = "bounce";
  in.source = "a ball bouncing off the floor";
  const double g = 9810, H = 400, T = 2 * std::sqrt(2 * H / g), vb = std::sqrt(2 * g * H);
  for (int i = 0; i <= 6; ++i) {
    const double t = 0.05 + i * T / 2;
    const bool bounce = i % 2 == 1;
    const Eigen::Vector3d p(150 * t, -20, bounce ? 0.0 : H);
    const Eigen::Quaterniond q(Eigen::AngleAxisd(1.1 * t, Eigen::Vector3d(0, 1, 0)));
    auto k = key(t, p, {150, 0, bounce ? vb : 0.0}, q,
                 bounce ? pipeline::KeyframeReason::Break : pipeline::KeyframeReason::Angle);
    if (bounce) k.v_in = Eigen::Vector3d(150, 0, -vb);
    in.keyframes.push_back(k);
  }
  mark_ends(in.keyframes);
  in.origin = Eigen::Vector3d(10, 20, 30);
  return in;
}

// random_case with split tangents on every other interior keyframe.
inline EmitInput random_split_case(unsigned seed) {
  EmitInput in = random_case(seed);
  in.name = "random_split_" + std::to_string(seed);
  std::mt19937 rng(seed + 100);
  std::uniform_real_distribution<double> vel(-150, 150);
  for (std::size_t i = 1; i + 1 < in.keyframes.size(); i += 2) {
    in.keyframes[i].v_in = Eigen::Vector3d(vel(rng), vel(rng), vel(rng));
    in.keyframes[i].reason = pipeline::KeyframeReason::Break;
  }
  return in;
}

inline std::vector<EmitInput> all_cases() {
  std::vector<EmitInput> out = {sine_case(), circle_case(), crescent_case(), spin_case(),
                                bounce_case()};
  for (unsigned s = 1; s <= 12; ++s) out.push_back(random_case(s));
  for (unsigned s = 13; s <= 16; ++s) out.push_back(random_split_case(s));
  return out;
}

// Times to test at: before, inside (dense, out of order too), exactly on
// keyframes, and after the span; plus caller clock times for play().
inline std::vector<double> probe_times(const EmitInput& in) {
  const double t0 = in.keyframes.front().s.t, t1 = in.keyframes.back().s.t;
  std::vector<double> ts = {t0 - 1.0, t0, t1, t1 + 2.0};
  for (int i = 0; i <= 400; ++i) ts.push_back(t0 + (t1 - t0) * i / 400.0);
  for (const auto& k : in.keyframes) ts.push_back(k.s.t);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(t0 - 0.5, t1 + 0.5);
  for (int i = 0; i < 200; ++i) ts.push_back(u(rng));  // random order: cursor jumps back
  return ts;
}

}  // namespace wandrec::emit::testing
