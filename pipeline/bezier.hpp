// SPDX-License-Identifier: MIT
#pragma once
// Step 3 of method.md: reproduction of the path from keyframes.
// Between keyframes K0 and K1 (T = t1 - t0) position is the cubic Bezier with
// control points P1 = P0 + V0*T/3 and P2 = P3 - V3*T/3 at u = (t - t0)/T
// (identical to cubic Hermite; velocity is continuous at keyframes).
// Orientation is slerp between the keyframes' quaternions along the shorter
// arc. Every emitter (mrs, Lua, JS, glTF) reproduces exactly this curve.
#include <span>

#include "pipeline/sample.hpp"

namespace wandrec::pipeline {

struct CurvePoint {
  Eigen::Vector3d p;
  Eigen::Vector3d v;  // dP/dt, mm/s
  Eigen::Quaterniond q;
};

// Evaluates one segment at time t (clamped to [k0.t, k1.t]).
CurvePoint evaluate_segment(const Sample& k0, const Sample& k1, double t);

// Evaluates the keyframe curve at time t. Outside [first.t, last.t] it
// returns the nearer end keyframe as it is (pose and velocity). Needs >= 1 keyframe.
CurvePoint evaluate(std::span<const Keyframe> keyframes, double t);

}  // namespace wandrec::pipeline
