// SPDX-License-Identifier: MIT
#pragma once
// Step "metrics": how far the keyframe curve is from reference
// samples. Position error is the Euclidean distance in mm between the curve
// at the sample's time and the sample; orientation error the rotation angle
// in degrees between the slerped orientation and the sample's. Also a
// least-squares rigid alignment (rotation + translation, no scale; Umeyama)
// for comparing trajectories recorded in different frames.
#include <algorithm>
#include <cmath>
#include <span>

#include "pipeline/sample.hpp"

namespace wandrec::pipeline {

struct ErrorStats {
  double rms = 0.0;
  double max = 0.0;
  std::size_t count = 0;
};

// Errors summed one at a time into their RMS and maximum.
struct ErrorSum {
  double sq = 0.0, max = 0.0;
  std::size_t n = 0;
  void add(double e) {
    sq += e * e;
    max = std::max(max, e);
    ++n;
  }
  ErrorStats stats() const { return {n ? std::sqrt(sq / static_cast<double>(n)) : 0.0, max, n}; }
};

struct CurveError {
  ErrorStats position_mm;
  ErrorStats orientation_deg;
};

// Errors of the keyframe curve against `ref` (same coordinates as the keyframes).
CurveError curve_error(std::span<const Keyframe> keyframes, std::span<const Sample> ref);

// Distances between two position lists of equal length.
ErrorStats point_error(std::span<const Eigen::Vector3d> a, std::span<const Eigen::Vector3d> b);

// The rigid transform T (rotation then translation) minimising
// sum |T(src_i) - dst_i|^2. Needs >= 3 non-collinear points.
Eigen::Isometry3d rigid_fit(std::span<const Eigen::Vector3d> src,
                            std::span<const Eigen::Vector3d> dst);

}  // namespace wandrec::pipeline
