// SPDX-License-Identifier: MIT
#include "pipeline/bezier.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "common/number_format.hpp"

namespace wandrec::pipeline {

const char* to_string(KeyframeReason r) {
  switch (r) {
    case KeyframeReason::First: return "first";
    case KeyframeReason::Last: return "last";
    case KeyframeReason::Inflection: return "inflection";
    case KeyframeReason::Angle: return "angle";
    case KeyframeReason::ErrorBound: return "error_bound";
    case KeyframeReason::Break: return "break";
    case KeyframeReason::Rotation: return "rotation";
  }
  return "unknown";
}

namespace {

CurvePoint segment(const Sample& k0, const Sample& k1, const Eigen::Vector3d& v1, double t) {
  const double T = k1.t - k0.t;
  if (!(T > 0.0)) {
    return {k0.p, k0.v, k0.q};
  }
  const double u = std::clamp((t - k0.t) / T, 0.0, 1.0);
  const Eigen::Vector3d p0 = k0.p;
  const Eigen::Vector3d p1 = k0.p + k0.v * (T / 3.0);
  const Eigen::Vector3d p2 = k1.p - v1 * (T / 3.0);
  const Eigen::Vector3d p3 = k1.p;
  const double a = 1.0 - u;
  CurvePoint out;
  out.p = a * a * a * p0 + 3.0 * a * a * u * p1 + 3.0 * a * u * u * p2 + u * u * u * p3;
  // dB/du / T
  out.v = (3.0 * a * a * (p1 - p0) + 6.0 * a * u * (p2 - p1) + 3.0 * u * u * (p3 - p2)) / T;
  out.q = k0.q.slerp(u, k1.q).normalized();  // Eigen's slerp takes the shorter arc
  return out;
}

}  // namespace

CurvePoint evaluate_segment(const Sample& k0, const Sample& k1, double t) {
  return segment(k0, k1, k1.v, t);
}

CurvePoint evaluate_segment(const Keyframe& k0, const Keyframe& k1, double t) {
  return segment(k0.s, k1.s, incoming_velocity(k1), t);
}

CurvePoint evaluate(std::span<const Keyframe> keyframes, double t) {
  if (keyframes.empty()) {
    throw std::invalid_argument("evaluate: no keyframes");
  }
  if (!std::isfinite(t)) {
    // As the emitted scripts (Lua, JS) and evaluate_mrs: a time that is not a
    // finite number is a caller's bug, not a time past the ends.
    throw std::invalid_argument("evaluate: time is not finite: " + describe_double(t));
  }
  if (t <= keyframes.front().s.t || keyframes.size() == 1) {
    const Sample& s = keyframes.front().s;
    return {s.p, s.v, s.q};
  }
  if (t >= keyframes.back().s.t) {
    const Sample& s = keyframes.back().s;
    return {s.p, s.v, s.q};
  }
  // First keyframe with time > t; the segment starts one before it.
  auto it = std::upper_bound(keyframes.begin(), keyframes.end(), t,
                             [](double x, const Keyframe& k) { return x < k.s.t; });
  const Keyframe& k1 = *it;
  const Keyframe& k0 = *(it - 1);
  return evaluate_segment(k0, k1, t);
}

}  // namespace wandrec::pipeline
