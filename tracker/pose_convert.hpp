// SPDX-License-Identifier: MIT
#pragma once
// OpenCV's pose form (a Rodrigues rotation vector and a translation, as
// solvePnP gives them) as an Eigen rigid transform.
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

namespace wandrec::tracker {

Eigen::Isometry3d to_isometry(const cv::Mat& rvec, const cv::Mat& tvec);

}  // namespace wandrec::tracker
