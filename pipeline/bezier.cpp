// SPDX-License-Identifier: MIT
#include "pipeline/bezier.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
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

SegmentCurve::SegmentCurve(const Sample& k0, const Sample& k1, const Eigen::Vector3d& v1)
    : t0_(k0.t),
      T_(k1.t - k0.t),
      p0_(k0.p),
      p1_(k0.p + k0.v * (T_ / 3.0)),
      p2_(k1.p - v1 * (T_ / 3.0)),
      p3_(k1.p),
      v0_(k0.v),
      q0_(k0.q.coeffs()),
      q1_(k1.q.coeffs()) {
  // As Eigen's slerp, along the shorter arc.
  const double d = q0_.dot(q1_);
  if (d < 0.0) q1_ = -q1_;
  const double abs_d = std::abs(d);
  near_ = abs_d >= 1.0 - std::numeric_limits<double>::epsilon();
  if (near_) return;
  // sin(x theta) / sin(theta) = sum_k (-1)^k theta^(2k+1) x^(2k+1) / ((2k+1)! sin(theta)).
  // With theta <= pi/2 the terms alternate and fall, so the terms left off
  // add less than the first of them: kept until that is below 1e-17 of the
  // first term (at most 11 terms, at a half turn of the wand).
  const double theta = std::acos(abs_d), theta2 = theta * theta;
  c_[0] = theta / std::sin(theta);
  terms_ = 1;
  double size = 1.0;  // theta^(2k) / (2k+1)!, the k-th term's size relative to the first
  while (terms_ < static_cast<int>(c_.size())) {
    const double f = theta2 / static_cast<double>((2 * terms_) * (2 * terms_ + 1));
    size *= f;
    if (size < 1e-17) break;
    c_[static_cast<std::size_t>(terms_)] = -c_[static_cast<std::size_t>(terms_ - 1)] * f;
    ++terms_;
  }
}

inline std::array<double, 2> SegmentCurve::arc_weights(double x, double y) const {
  const double x2 = x * x, y2 = y * y;
  std::size_t k = static_cast<std::size_t>(terms_ - 1);
  double rx = c_[k], ry = c_[k];
  while (k-- > 0) {
    rx = rx * x2 + c_[k];
    ry = ry * y2 + c_[k];
  }
  return {rx * x, ry * y};
}

inline Eigen::Quaterniond SegmentCurve::slerp(double u) const {
  const double a = 1.0 - u;
  if (near_) return Eigen::Quaterniond(a * q0_ + u * q1_).normalized();
  const auto [w0, w1] = arc_weights(a, u);
  return Eigen::Quaterniond(w0 * q0_ + w1 * q1_).normalized();
}

SegmentCurve::SegmentCurve(const Keyframe& k0, const Keyframe& k1)
    : SegmentCurve(k0.s, k1.s, incoming_velocity(k1)) {}

inline double SegmentCurve::param(double t) const {
  return std::clamp((t - t0_) / T_, 0.0, 1.0);
}

inline Eigen::Vector3d SegmentCurve::bezier(double u) const {
  const double a = 1.0 - u;
  return a * a * a * p0_ + 3.0 * a * a * u * p1_ + 3.0 * a * u * u * p2_ + u * u * u * p3_;
}

// dB/du / T
inline Eigen::Vector3d SegmentCurve::velocity(double u) const {
  const double a = 1.0 - u;
  return (3.0 * a * a * (p1_ - p0_) + 6.0 * a * u * (p2_ - p1_) + 3.0 * u * u * (p3_ - p2_)) / T_;
}

CurvePoint SegmentCurve::at(double t) const {
  if (!(T_ > 0.0)) return {p0_, v0_, Eigen::Quaterniond(q0_)};
  const double u = param(t);
  CurvePoint out;
  out.p = bezier(u);
  out.v = velocity(u);
  out.q = slerp(u);
  return out;
}

Eigen::Vector3d SegmentCurve::position(double t) const {
  if (!(T_ > 0.0)) return p0_;
  return bezier(param(t));
}

void SegmentCurve::pose(double t, Eigen::Vector3d& p, Eigen::Quaterniond& q) const {
  if (!(T_ > 0.0)) {
    p = p0_;
    q = Eigen::Quaterniond(q0_);
    return;
  }
  const double u = param(t);
  p = bezier(u);
  q = slerp(u);
}

void SegmentCurve::poses(std::span<const Sample> s, Eigen::Vector3d* p,
                         Eigen::Quaterniond* q) const {
  if (!(T_ > 0.0)) {
    for (std::size_t k = 0; k < s.size(); ++k) pose(s[k].t, p[k], q[k]);
    return;
  }
  // The parameter waits in q[k].w() for the orientations' pass.
  for (std::size_t k = 0; k < s.size(); ++k) {
    const double u = param(s[k].t);
    p[k] = bezier(u);
    q[k].w() = u;
  }
  for (std::size_t k = 0; k < s.size(); ++k) q[k] = slerp(q[k].w());
}

void SegmentCurve::append_samples_at(std::span<const Sample> s, Samples& out) const {
  if (!(T_ > 0.0)) {
    for (const Sample& x : s) {
      const CurvePoint c = at(x.t);
      out.push_back({x.t, c.p, c.q, c.v});
    }
    return;
  }
  // The parameter waits in the orientation's w for the orientations' pass.
  const std::size_t first = out.size();
  for (const Sample& x : s) {
    const double u = param(x.t);
    out.push_back({x.t, bezier(u), Eigen::Quaterniond(u, 0.0, 0.0, 0.0), velocity(u)});
  }
  for (std::size_t k = first; k < out.size(); ++k) out[k].q = slerp(out[k].q.w());
}

Eigen::Quaterniond SegmentCurve::orientation(double t) const {
  if (!(T_ > 0.0)) return Eigen::Quaterniond(q0_);
  return slerp(param(t));
}

CurvePoint evaluate_segment(const Sample& k0, const Sample& k1, double t) {
  return SegmentCurve(k0, k1, k1.v).at(t);
}

CurvePoint evaluate_segment(const Keyframe& k0, const Keyframe& k1, double t) {
  return SegmentCurve(k0, k1).at(t);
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
