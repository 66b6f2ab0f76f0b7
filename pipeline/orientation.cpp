// SPDX-License-Identifier: MIT
#include "pipeline/orientation.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace wandrec::pipeline {
namespace {

// Power series, evaluated by Horner's rule in the square of the argument,
// for the angles of a chart (up to about a quarter turn) where they reach
// double precision with the terms below: atan(t) / t for t <= tan(pi/8)
// (t^2 <= 0.172: the first term left out is below 1e-18), cos(a) and
// sin(a) / a for a <= pi/4 (a^2 <= 0.62: below 1e-20).
constexpr int kAtanTerms = 22;
constexpr int kTrigTerms = 10;

constexpr auto kAtanSeries = [] {
  std::array<double, kAtanTerms> c{};
  for (int k = 0; k < kAtanTerms; ++k) c[k] = (k % 2 == 0 ? 1.0 : -1.0) / (2.0 * k + 1.0);
  return c;
}();

// (-1)^k / (2k + offset)! for offset 0 (cos) and 1 (sin(a) / a).
constexpr std::array<double, kTrigTerms> trig_series(int offset) {
  std::array<double, kTrigTerms> c{};
  double f = 1.0;  // (2k + offset)!
  for (int k = 0; k < kTrigTerms; ++k) {
    if (k > 0) f *= static_cast<double>((2 * k + offset - 1) * (2 * k + offset));
    c[k] = (k % 2 == 0 ? 1.0 : -1.0) / f;
  }
  return c;
}
constexpr auto kCosSeries = trig_series(0);
constexpr auto kSincSeries = trig_series(1);

// The series' terms K.. up to `Terms` at x by Horner's rule (a fixed
// count, unrolled).
template <std::size_t Terms, std::size_t K = 0, std::size_t N>
double horner(const std::array<double, N>& c, double x) {
  static_assert(K < Terms && Terms <= N);
  if constexpr (K + 1 == Terms) {
    return c[K];
  } else {
    return horner<Terms, K + 1>(c, x) * x + c[K];
  }
}

// Terms enough for double precision: the first one left out, x^k / k at
// most for atan, x^k / (2k)! for cos and sin / a, stays below 1e-17.
double atan_series(double x) {
  return x <= 1e-4   ? horner<5>(kAtanSeries, x)
         : x <= 1e-2 ? horner<9>(kAtanSeries, x)
                     : horner<kAtanTerms>(kAtanSeries, x);
}
template <std::size_t Terms>
Eigen::Quaterniond exp_series(const Eigen::Vector3d& w, double h2) {
  const double s = 0.5 * horner<Terms>(kSincSeries, h2);
  return {horner<Terms>(kCosSeries, h2), s * w.x(), s * w.y(), s * w.z()};
}

}  // namespace

Eigen::Quaterniond quaternion_from_euler(const Eigen::Vector3d& r) {
  const Eigen::Quaterniond q = Eigen::AngleAxisd(r.z(), Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(r.y(), Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(r.x(), Eigen::Vector3d::UnitX());
  return q.normalized();
}

Eigen::Vector3d euler_from_quaternion(const Eigen::Quaterniond& qin) {
  const Eigen::Quaterniond q = qin.normalized();
  const double w = q.w(), x = q.x(), y = q.y(), z = q.z();
  const double rx = std::atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y));
  const double ry = std::asin(std::clamp(2.0 * (w * y - z * x), -1.0, 1.0));
  const double rz = std::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
  return {rx, ry, rz};
}

Eigen::Vector3d quaternion_log(const Eigen::Quaterniond& qin) {
  Eigen::Quaterniond q = qin.normalized();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // shorter arc: angle in [0, pi]
  const double s2 = q.vec().squaredNorm();
  if (s2 <= q.w() * q.w()) {
    // A quarter turn or less: half the angle is atan2(s, w) = 2 atan(t)
    // with t = s / (1 + w) <= tan(pi/8), so the angle is 4 t atan(t)/t and
    // the rotation vector vec * 4 (atan(t)/t) / (1 + w): no division by s.
    const double u = 1.0 / (1.0 + q.w());
    const double t2 = s2 * u * u;
    return q.vec() * (4.0 * u * atan_series(t2));
  }
  const double s = std::sqrt(s2);
  const double angle = 2.0 * std::atan2(s, q.w());
  return q.vec() * (angle / s);
}

Eigen::Quaterniond quaternion_exp(const Eigen::Vector3d& w) {
  const double a2 = w.squaredNorm();
  if (a2 <= 2.4) {
    // A turn of up to 88.8 deg: cos(angle/2) and sin(angle/2) / angle by
    // their series in (angle/2)^2, exact to rounding and for angle 0 too.
    const double h2 = 0.25 * a2;
    return h2 <= 1e-4   ? exp_series<4>(w, h2)
           : h2 <= 1e-2 ? exp_series<6>(w, h2)
                        : exp_series<kTrigTerms>(w, h2);
  }
  const double angle = std::sqrt(a2);
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, w / angle));
}

void quaternion_log(std::span<const Eigen::Quaterniond> q, Eigen::Vector3d* out) {
  for (std::size_t k = 0; k < q.size(); ++k) out[k] = quaternion_log(q[k]);
}

void quaternion_exp(std::span<const Eigen::Vector3d> w, Eigen::Quaterniond* out) {
  for (std::size_t k = 0; k < w.size(); ++k) out[k] = quaternion_exp(w[k]);
}

double angle_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  const Eigen::Quaterniond d = a.normalized().conjugate() * b.normalized();
  return 2.0 * std::atan2(d.vec().norm(), std::abs(d.w()));
}

RotationLimit::RotationLimit(double angle_rad) {
  const double c = std::cos(0.5 * angle_rad);
  cos2_ = c * c;
}

}  // namespace wandrec::pipeline
