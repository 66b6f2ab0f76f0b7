// SPDX-License-Identifier: MIT
#pragma once
// Shared helpers of the tracker tests: poses, error measures, rendering.
#include <Eigen/Geometry>
#include <cmath>

#include "tracker/camera_model.hpp"
#include "tracker/cube_model.hpp"
#include "tracker/gray_image.hpp"
#include "tracker/renderer.hpp"

namespace wandrec::tracker::testing {

inline Eigen::Isometry3d pose(const Eigen::Vector3d& p_mm, const Eigen::Quaterniond& q) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q.normalized().toRotationMatrix();
  T.translation() = p_mm;
  return T;
}

inline Eigen::Quaterniond rot(double deg, const Eigen::Vector3d& axis) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(deg * M_PI / 180.0, axis.normalized()));
}

inline double angle_deg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return Eigen::AngleAxisd((a.conjugate() * b).normalized()).angle() * 180.0 / M_PI;
}

inline GrayImage view(const cv::Mat& m) {
  return GrayImage{m.data, m.cols, m.rows, static_cast<int>(m.step[0])};
}

// The cube's faces whose outward normal points towards the camera.
inline int visible_faces(const CubeModel& cube, const Eigen::Isometry3d& camera_from_cube) {
  int n = 0;
  for (const auto& f : cube.faces) {
    const Eigen::Vector3d nc = camera_from_cube.linear() * f.normal;
    const Eigen::Vector3d c = camera_from_cube * (f.normal * cube.edge_mm / 2.0);
    if (nc.dot(c) < 0.0) ++n;
  }
  return n;
}

}  // namespace wandrec::tracker::testing
