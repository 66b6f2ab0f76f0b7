// SPDX-License-Identifier: MIT
#include "tracker/calibration.hpp"

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <stdexcept>

#include "tracker/tag_detector.hpp"

namespace wandrec::tracker {

CalibrationResult calibrate_from_grid(const std::vector<cv::Mat>& images, const GridTarget& grid,
                                      const DetectorSettings& detector,
                                      const CalibrationOptions& opt) {
  if (images.empty()) throw std::runtime_error("calibrate: no images");
  TagDetector det(grid.family, detector);
  const cv::Size size = images.front().size();
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> image;
  CalibrationResult res;
  for (std::size_t i = 0; i < images.size(); ++i) {
    const cv::Mat& im = images[i];
    if (im.size() != size) {
      throw std::runtime_error("calibrate: image " + std::to_string(i) + " is " +
                               std::to_string(im.cols) + "x" + std::to_string(im.rows) +
                               ", the first is " + std::to_string(size.width) + "x" +
                               std::to_string(size.height));
    }
    if (im.type() != CV_8UC1)
      throw std::runtime_error("calibrate: image " + std::to_string(i) + " is not 8-bit grey");
    const GrayImage g{im.data, im.cols, im.rows, static_cast<int>(im.step[0])};
    std::vector<cv::Point3f> obj;
    std::vector<cv::Point2f> img;
    int tags = 0;
    for (const TagObservation& o : det.detect(g)) {
      bool ok = true;
      std::vector<cv::Point3f> o3;
      for (int k = 0; k < 4 && ok; ++k) {
        Eigen::Vector3d c;
        ok = grid.corner(o.id, k, c);
        o3.emplace_back(static_cast<float>(c.x()), static_cast<float>(c.y()), 0.0f);
      }
      if (!ok) continue;
      ++tags;
      for (int k = 0; k < 4; ++k) {
        obj.push_back(o3[static_cast<std::size_t>(k)]);
        img.emplace_back(static_cast<float>(o.corners[static_cast<std::size_t>(k)][0]),
                         static_cast<float>(o.corners[static_cast<std::size_t>(k)][1]));
      }
    }
    if (tags < opt.min_tags_per_view) continue;
    res.used_views.push_back(static_cast<int>(i));
    res.corners += obj.size();
    object.push_back(std::move(obj));
    image.push_back(std::move(img));
  }
  if (object.size() < 3) {
    throw std::runtime_error("calibrate: only " + std::to_string(object.size()) + " of " +
                             std::to_string(images.size()) + " images show at least " +
                             std::to_string(opt.min_tags_per_view) +
                             " grid tags; need 3 or more such views");
  }
  cv::Mat K, dist;
  std::vector<cv::Mat> rvecs, tvecs;
  cv::Mat std_intr, std_extr, per_view;
  int flags = 0;
  if (opt.fix_k3) flags |= cv::CALIB_FIX_K3;
  if (opt.zero_tangential) flags |= cv::CALIB_ZERO_TANGENT_DIST;
  res.rms_px = cv::calibrateCamera(object, image, size, K, dist, rvecs, tvecs, std_intr, std_extr,
                                   per_view, flags);
  for (int i = 0; i < per_view.rows; ++i) res.view_rms_px.push_back(per_view.at<double>(i, 0));
  CameraModel& c = res.camera;
  c.width = size.width;
  c.height = size.height;
  c.fx = K.at<double>(0, 0);
  c.fy = K.at<double>(1, 1);
  c.cx = K.at<double>(0, 2);
  c.cy = K.at<double>(1, 2);
  for (int i = 0; i < 5; ++i) {
    c.dist[static_cast<std::size_t>(i)] = i < dist.cols * dist.rows ? dist.at<double>(i) : 0.0;
  }
  return res;
}

}  // namespace wandrec::tracker
