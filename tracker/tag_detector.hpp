// SPDX-License-Identifier: MIT
#pragma once
// Thin RAII wrapper of the AprilTag detector: detects tags of one family in a
// borrowed grey image, without copying it, and returns the corners in
// OpenCV pixel convention (the library's coordinates are shifted by half a
// pixel: it puts pixel centres at +0.5). Owns the detector and the family.
// Not thread-safe: one thread calls detect() at a time (the detector itself
// may use `threads` worker threads inside one call).
#include <apriltag/apriltag.h>

#include <array>
#include <string>
#include <vector>

#include "tracker/detector_settings.hpp"
#include "tracker/gray_image.hpp"
#include "tracker/tag_family.hpp"

namespace wandrec::tracker {

struct TagObservation {
  int id = 0;
  int hamming = 0;
  double decision_margin = 0.0;
  std::array<std::array<double, 2>, 4>
      corners{};  // pixels, OpenCV convention, corner order of the library
};

class TagDetector {
 public:
  TagDetector(const std::string& family, const DetectorSettings& settings);
  ~TagDetector();
  TagDetector(const TagDetector&) = delete;
  TagDetector& operator=(const TagDetector&) = delete;

  // Detections passing max_hamming and min_decision_margin. Throws
  // std::invalid_argument for an image with bad geometry (null data,
  // stride < width).
  std::vector<TagObservation> detect(const GrayImage& image);
  // The same in the rectangle [x, x + w) x [y, y + h) of `image` (clipped
  // to it), searched for quads at `decimate` instead of the settings' value;
  // corners are in the coordinates of the whole image. Still no copy.
  std::vector<TagObservation> detect_region(const GrayImage& image, int x, int y, int w, int h,
                                            double decimate);
  const apriltag_family_t& family() const { return *family_; }
  apriltag_detector_t* raw() { return detector_; }

 private:
  TagFamilyPtr family_;
  std::vector<TagObservation> run(const GrayImage& image, int x0, int y0);

  apriltag_detector_t* detector_ = nullptr;
  DetectorSettings settings_;
};

}  // namespace wandrec::tracker
