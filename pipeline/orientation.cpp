// SPDX-License-Identifier: MIT
#include "pipeline/orientation.hpp"

#include <algorithm>
#include <cmath>

namespace wandrec::pipeline {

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
  const double s = q.vec().norm();
  if (s < 1e-12) return 2.0 * q.vec();  // first order, exact to rounding here
  const double angle = 2.0 * std::atan2(s, q.w());
  return q.vec() * (angle / s);
}

Eigen::Quaterniond quaternion_exp(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  if (angle < 1e-12) {
    return Eigen::Quaterniond(1.0, 0.5 * w.x(), 0.5 * w.y(), 0.5 * w.z()).normalized();
  }
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, w / angle));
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
