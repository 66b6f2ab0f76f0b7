// SPDX-License-Identifier: MIT
#pragma once
// The camera the calibration tests render an AprilTag grid through, and
// what a calibration of those frames must recover of it (the library call
// in test_calibration.cpp and `wandrec calibrate` in test_cli_track.cpp).
//
// Bounds: what tracking needs of a calibration, the model projecting within
// 1 px of the truth over the part of the image the views' grid corners
// cover (points up to 150 x 110 mm off axis at 0.5 m: the central 58 % x
// 55 %; outside it the distortion is extrapolated), as the tracker rejects
// poses over 3 px RMS and its corners carry about 0.5 px of noise; and each
// parameter within what 0.17 px of corner noise on 640 corners leaves:
// focal lengths 0.5 %, principal point 2 px, k1 0.03.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>

#include "tracker/camera_model.hpp"

namespace wandrec::tracker::testing {

inline CameraModel calibration_truth() {
  CameraModel truth;
  truth.fx = 612.0;
  truth.fy = 606.0;
  truth.cx = 324.2;
  truth.cy = 236.7;
  truth.dist = {-0.12, 0.05, 0.0, 0.0, 0.0};
  return truth;
}

// The largest distance in px between where `c` and `truth` project points
// of the covered part of the view.
inline double worst_projection_px(const CameraModel& c, const CameraModel& truth) {
  double worst = 0.0;
  for (double x : {-150.0, -75.0, 0.0, 75.0, 150.0}) {
    for (double y : {-110.0, -55.0, 0.0, 55.0, 110.0}) {
      const Eigen::Vector3d p(x, y, 500.0);
      worst = std::max(worst, (c.project(p) - truth.project(p)).norm());
    }
  }
  return worst;
}

inline void expect_intrinsics_near(const CameraModel& c, const CameraModel& truth) {
  EXPECT_EQ(c.width, truth.width);
  EXPECT_EQ(c.height, truth.height);
  EXPECT_NEAR(c.fx, truth.fx, 0.005 * truth.fx);
  EXPECT_NEAR(c.fy, truth.fy, 0.005 * truth.fy);
  EXPECT_NEAR(c.cx, truth.cx, 2.0);
  EXPECT_NEAR(c.cy, truth.cy, 2.0);
  EXPECT_NEAR(c.dist[0], truth.dist[0], 0.03);
  EXPECT_LT(worst_projection_px(c, truth), 1.0);
}

}  // namespace wandrec::tracker::testing
