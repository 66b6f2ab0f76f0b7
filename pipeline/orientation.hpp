// SPDX-License-Identifier: MIT
#pragma once
// Orientation helpers shared by the file edges and the smoothing step.
// Euler angles (rad, "rotation about each axis", table 1 of the paper) use
// the fixed-axis x-y-z convention: q = Rz(rz) * Ry(ry) * Rx(rx), i.e. first
// rx about the world x axis, then ry about world y, then rz about world z.
// Stateless free functions; safe from any thread.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <span>

namespace wandrec::pipeline {

Eigen::Quaterniond quaternion_from_euler(const Eigen::Vector3d& rxyz);
// Inverse of quaternion_from_euler; ry in [-pi/2, pi/2], rx, rz in [-pi, pi].
Eigen::Vector3d euler_from_quaternion(const Eigen::Quaterniond& q);

// Rotation vector (axis * angle, angle in [0, pi]) of a unit quaternion and back.
Eigen::Vector3d quaternion_log(const Eigen::Quaterniond& q);
Eigen::Quaterniond quaternion_exp(const Eigen::Vector3d& w);
// The same for many, out[k] = quaternion_log(q[k]) and quaternion_exp(w[k]):
// one loop with the function inlined, so that the elements' steps overlap.
void quaternion_log(std::span<const Eigen::Quaterniond> q, Eigen::Vector3d* out);
void quaternion_exp(std::span<const Eigen::Vector3d> w, Eigen::Quaterniond* out);

// Angle between two orientations in radians, in [0, pi] (sign of q ignored).
double angle_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b);

// Whether the rotation between two orientations is larger than a fixed angle
// (radians, [0, pi]): the same test as angle_between(a, b) > angle, by one
// dot product (|a . b| = cos(angle / 2) |a| |b|), for per-sample scans.
class RotationLimit {
 public:
  explicit RotationLimit(double angle_rad);
  bool exceeded(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) const {
    const double d = a.coeffs().dot(b.coeffs());
    return d * d < cos2_ * a.coeffs().squaredNorm() * b.coeffs().squaredNorm();
  }

 private:
  double cos2_;  // cos^2(angle / 2)
};

}  // namespace wandrec::pipeline
