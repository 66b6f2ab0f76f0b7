// SPDX-License-Identifier: MIT
// Calibration: frames the renderer makes of a known AprilTag grid through a
// camera with known intrinsics and distortion; calibrate_from_grid must
// recover them.
#include <gtest/gtest.h>

#include <iostream>

#include "tests/tracker/intrinsics_bounds.hpp"
#include "tests/tracker/tracker_fixtures.hpp"
#include "tracker/calibration.hpp"

namespace wandrec::tracker {
namespace {

// Bounds: tests/tracker/intrinsics_bounds.hpp.
TEST(Calibration, RecoversKnownIntrinsicsFromRenderedGrid) {
  const CameraModel truth = testing::calibration_truth();
  GridTarget grid;  // 4 x 5 tags of 30 mm, 10 mm apart
  std::vector<cv::Mat> frames;
  const std::vector<Eigen::Isometry3d> views = testing::calibration_views();
  for (std::size_t i = 0; i < views.size(); ++i) {
    RenderOptions o;
    o.noise_sigma = 1.5;
    o.supersample = 2;
    o.seed = 100 + i;
    frames.push_back(render_grid(grid, truth, views[i], o));
  }
  DetectorSettings ds;
  ds.decimate = 1.0;
  const CalibrationResult r = calibrate_from_grid(frames, grid, ds);
  const CameraModel& c = r.camera;
  std::cout << "[calibration] " << r.used_views.size() << " views, " << r.corners
            << " corners, RMS " << r.rms_px << " px: fx " << c.fx << " fy " << c.fy << " cx "
            << c.cx << " cy " << c.cy << " k1 " << c.dist[0] << " k2 " << c.dist[1] << "\n";
  EXPECT_EQ(r.used_views.size(), views.size());
  EXPECT_EQ(c.width, 640);
  EXPECT_LT(r.rms_px, 0.3);
  testing::expect_intrinsics_near(c, truth);
}

TEST(Calibration, TooFewViewsIsAnError) {
  const CameraModel cam;
  std::vector<cv::Mat> frames(2, cv::Mat(480, 640, CV_8UC1, cv::Scalar(100)));
  EXPECT_THROW(calibrate_from_grid(frames, GridTarget{}, DetectorSettings{}), std::runtime_error);
  frames.push_back(cv::Mat(240, 320, CV_8UC1, cv::Scalar(100)));
  EXPECT_THROW(calibrate_from_grid(frames, GridTarget{}, DetectorSettings{}), std::runtime_error);
}

}  // namespace
}  // namespace wandrec::tracker
