// SPDX-License-Identifier: MIT
#pragma once
// Camera calibration from frames of an AprilTag grid (GridTarget in
// renderer.hpp): every detected tag of the grid contributes its four
// corners; OpenCV's calibrateCamera estimates fx fy cx cy and k1 k2 p1 p2 k3.
// Stateless functions; safe from any thread.
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "tracker/camera_model.hpp"
#include "tracker/detector_settings.hpp"
#include "tracker/renderer.hpp"

namespace wandrec::tracker {

struct CalibrationOptions {
  int min_tags_per_view = 4;  // views with fewer grid tags are skipped
  bool fix_k3 = true;         // estimate k1 k2 p1 p2 only (stable with few views)
  bool zero_tangential = false;
};

struct CalibrationResult {
  CameraModel camera;
  double rms_px = 0.0;              // OpenCV's overall RMS reprojection error
  std::vector<double> view_rms_px;  // per used view
  std::vector<int> used_views;      // indices into the input images
  std::size_t corners = 0;
};

// Throws std::runtime_error when fewer than 3 views are usable or images
// differ in size.
CalibrationResult calibrate_from_grid(const std::vector<cv::Mat>& images, const GridTarget& grid,
                                      const DetectorSettings& detector,
                                      const CalibrationOptions& opt = {});

}  // namespace wandrec::tracker
