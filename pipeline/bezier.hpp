// SPDX-License-Identifier: MIT
#pragma once
// Step 3 of method.md: reproduction of the path from keyframes.
// Between keyframes K0 and K1 (T = t1 - t0) position is the cubic Bezier with
// control points P1 = P0 + V0*T/3 and P2 = P3 - V3*T/3 at u = (t - t0)/T
// (identical to cubic Hermite), V0 the outgoing velocity of K0 and V3 the
// incoming one of K1: velocity is continuous at keyframes except at one with
// split tangents (Keyframe::v_in), where it jumps from V_in to V.
// Orientation is slerp between the keyframes' quaternions along the shorter
// arc. Every emitter (mrs, Lua, JS, glTF) reproduces exactly this curve.
#include <array>
#include <span>

#include "pipeline/sample.hpp"

namespace wandrec::pipeline {

struct CurvePoint {
  Eigen::Vector3d p;
  Eigen::Vector3d v;  // dP/dt, mm/s
  Eigen::Quaterniond q;
};

// One segment from k0 to k1 (k0.v leaving k0, v1 arriving at k1) with its
// constants (control points, the arc between the orientations) computed
// once, for evaluating it at many times. at(t) clamps t to [k0.t, k1.t].
class SegmentCurve {
 public:
  SegmentCurve(const Sample& k0, const Sample& k1, const Eigen::Vector3d& v1);
  // k1's incoming velocity (incoming_velocity(k1)) arriving.
  SegmentCurve(const Keyframe& k0, const Keyframe& k1);
  CurvePoint at(double t) const;
  // The position alone (as at(t).p).
  Eigen::Vector3d position(double t) const;
  // The position and orientation alone (as at(t).p and at(t).q).
  void pose(double t, Eigen::Vector3d& p, Eigen::Quaterniond& q) const;
  // pose() at the times of the samples s, into p[k] and q[k]: positions
  // and orientations in passes of their own, so that the samples' chains
  // of dependent steps overlap.
  void poses(std::span<const Sample> s, Eigen::Vector3d* p, Eigen::Quaterniond* q) const;
  // at() at the times of the samples s, appended to out as samples (time,
  // position, orientation, velocity), in passes as poses().
  void append_samples_at(std::span<const Sample> s, Samples& out) const;
  // The orientation alone (as at(t).q).
  Eigen::Quaterniond orientation(double t) const;

 private:
  // sin(x theta) / sin(theta) and sin(y theta) / sin(theta) for x, y in
  // [0, 1], by its Taylor series (coefficients worked out once per segment,
  // to rounding for any arc), both in one pass over the coefficients.
  std::array<double, 2> arc_weights(double x, double y) const;
  Eigen::Quaterniond slerp(double u) const;
  // The segment's parameter u in [0, 1] at time t (T > 0), and the Bezier
  // position at u.
  double param(double t) const;
  Eigen::Vector3d bezier(double u) const;
  Eigen::Vector3d velocity(double u) const;  // dB/du / T

  double t0_, T_;
  Eigen::Vector3d p0_, p1_, p2_, p3_, v0_;
  Eigen::Vector4d q0_, q1_;  // q1 taken with the sign of the shorter arc
  // The weight at x is x (c_[0] + x^2 (c_[1] + ...)), terms_ coefficients.
  std::array<double, 12> c_{};
  int terms_ = 0;
  bool near_ = true;  // orientations (almost) equal: linear weights
};

// Evaluates one segment at time t (clamped to [k0.t, k1.t]) with k0.v
// leaving k0 and k1.v arriving at k1.
CurvePoint evaluate_segment(const Sample& k0, const Sample& k1, double t);
// The same with k1's incoming velocity (incoming_velocity(k1)).
CurvePoint evaluate_segment(const Keyframe& k0, const Keyframe& k1, double t);

// Evaluates the keyframe curve at time t. Outside [first.t, last.t] it
// returns the nearer end keyframe as it is (pose and velocity). At a
// keyframe's own time the segment leaving it is used (outgoing velocity).
// Needs >= 1 keyframe. A time that is NaN or infinite throws
// std::invalid_argument, as the emitted Lua and JS evaluate() do.
CurvePoint evaluate(std::span<const Keyframe> keyframes, double t);

}  // namespace wandrec::pipeline
