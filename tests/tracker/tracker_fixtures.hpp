// SPDX-License-Identifier: MIT
#pragma once
// Shared helpers of the tracker tests: poses, error measures, rendering.
#include <Eigen/Geometry>
#include <cmath>
#include <vector>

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

// A 1280x720 camera with the 640x480 default's vertical field of view
// (f 900 px), 16:9.
inline CameraModel hd_camera() {
  CameraModel c;
  c.width = 1280;
  c.height = 720;
  c.fx = c.fy = 900.0;
  c.cx = 639.5;
  c.cy = 359.5;
  return c;
}

inline GrayImage view(const cv::Mat& m) {
  return GrayImage{m.data, m.cols, m.rows, static_cast<int>(m.step[0])};
}

// The moving trajectory of the accuracy tests, frame i of n: a loop of the
// cube 0.46-0.54 m in front of the camera, turning so that one to three
// faces show.
inline Eigen::Isometry3d moving(int i, int n) {
  const double s = 2.0 * M_PI * i / n;
  return pose(
      {60 * std::sin(s), 40 * std::cos(s), 500 + 40 * std::sin(2 * s)},
      rot(40 * std::sin(s), {0, 1, 0}) * rot(35 * std::cos(s), {1, 0, 0}) * rot(20 * s, {0, 0, 1}));
}

// A tumbling take, frame i of n: the cube 0.41-0.55 m in front of the
// camera, moving across the view and turning a full turn about a tilted
// axis while it wobbles, so that one to three faces show at every view
// angle from frontal to edge-on.
inline Eigen::Isometry3d tumbling(int i, int n) {
  const double s = 2.0 * M_PI * i / n;
  return pose({70 * std::sin(s), 45 * std::sin(2 * s + 0.5), 480 + 70 * std::sin(3 * s)},
              rot(360.0 * i / n, {0.3, 1, 0.2}) * rot(50 * std::sin(2 * s), {1, 0, 0}) *
                  rot(30 * std::cos(s), {0, 0, 1}));
}

// Eight views of the calibration grid (GridTarget's default 4 x 5 tags) at
// 0.4-0.56 m, tilted up to 28 degrees about different axes.
inline std::vector<Eigen::Isometry3d> calibration_views() {
  return {
      pose({0, 0, 520}, rot(0, {0, 1, 0})),
      pose({60, 30, 480}, rot(25, {0, 1, 0})),
      pose({-60, -20, 500}, rot(-28, {0, 1, 0})),
      pose({10, 50, 470}, rot(25, {1, 0, 0})),
      pose({-20, -50, 540}, rot(-25, {1, 0, 0})),
      pose({70, -40, 560}, rot(20, {1, 1, 0}) * rot(15, {0, 0, 1})),
      pose({-70, 45, 450}, rot(-22, {1, -1, 0}) * rot(-20, {0, 0, 1})),
      pose({0, 0, 400}, rot(15, {1, 0.5, 0})),
  };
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
