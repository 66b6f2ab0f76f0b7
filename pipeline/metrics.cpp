// SPDX-License-Identifier: MIT
#include "pipeline/metrics.hpp"

#include <Eigen/Geometry>
#include <numbers>
#include <stdexcept>

#include "pipeline/bezier.hpp"
#include "pipeline/orientation.hpp"

namespace wandrec::pipeline {

CurveError curve_error(std::span<const Keyframe> keyframes, std::span<const Sample> ref) {
  ErrorSum p, q;
  if (keyframes.empty()) return {};
  for (const Sample& s : ref) {
    const CurvePoint c = evaluate(keyframes, s.t);
    p.add((c.p - s.p).norm());
    q.add(angle_between(c.q, s.q) * 180.0 / std::numbers::pi);
  }
  return {p.stats(), q.stats()};
}

ErrorStats point_error(std::span<const Eigen::Vector3d> a, std::span<const Eigen::Vector3d> b) {
  if (a.size() != b.size()) throw std::invalid_argument("point_error: lengths differ");
  ErrorSum acc;
  for (std::size_t i = 0; i < a.size(); ++i) acc.add((a[i] - b[i]).norm());
  return acc.stats();
}

Eigen::Isometry3d rigid_fit(std::span<const Eigen::Vector3d> src,
                            std::span<const Eigen::Vector3d> dst) {
  if (src.size() != dst.size() || src.size() < 3) {
    throw std::invalid_argument("rigid_fit: need two lists of >= 3 points of equal length");
  }
  const auto n = static_cast<Eigen::Index>(src.size());
  Eigen::Matrix3Xd a(3, n), b(3, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    a.col(i) = src[static_cast<std::size_t>(i)];
    b.col(i) = dst[static_cast<std::size_t>(i)];
  }
  Eigen::Isometry3d t;
  t.matrix() = Eigen::umeyama(a, b, false);
  return t;
}

}  // namespace wandrec::pipeline
