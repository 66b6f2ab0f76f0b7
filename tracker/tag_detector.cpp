// SPDX-License-Identifier: MIT
#include "tracker/tag_detector.hpp"

#include <algorithm>
#include <cstddef>
#include <stdexcept>

namespace wandrec::tracker {

TagDetector::TagDetector(const std::string& family, const DetectorSettings& settings)
    : family_(make_tag_family(family)), settings_(settings) {
  detector_ = apriltag_detector_create();
  if (detector_ == nullptr) throw std::runtime_error("apriltag_detector_create failed");
  apriltag_detector_add_family_bits(detector_, family_.get(), settings.max_hamming);
  detector_->quad_decimate = static_cast<float>(settings.decimate);
  detector_->quad_sigma = static_cast<float>(settings.blur);
  detector_->nthreads = settings.threads;
  detector_->refine_edges = settings.refine_edges;
  detector_->decode_sharpening = settings.decode_sharpening;
}

TagDetector::~TagDetector() {
  if (detector_ != nullptr) apriltag_detector_destroy(detector_);
}

namespace {

void check_geometry(const GrayImage& image) {
  if (image.data == nullptr || image.width <= 0 || image.height <= 0 ||
      image.stride < image.width) {
    throw std::invalid_argument("grey image: bad geometry (" + std::to_string(image.width) + "x" +
                                std::to_string(image.height) + ", stride " +
                                std::to_string(image.stride) + ")");
  }
}

}  // namespace

std::vector<TagObservation> TagDetector::detect(const GrayImage& image) {
  check_geometry(image);
  detector_->quad_decimate = static_cast<float>(settings_.decimate);
  return run(image, 0, 0);
}

std::vector<TagObservation> TagDetector::detect_region(const GrayImage& image, int x, int y, int w,
                                                       int h, double decimate) {
  check_geometry(image);
  const int x0 = std::clamp(x, 0, image.width), y0 = std::clamp(y, 0, image.height);
  const int x1 = std::clamp(x + w, x0, image.width), y1 = std::clamp(y + h, y0, image.height);
  if (x1 - x0 < 8 || y1 - y0 < 8) return {};  // no tag fits
  const GrayImage crop{image.data + static_cast<std::ptrdiff_t>(y0) * image.stride + x0, x1 - x0,
                       y1 - y0, image.stride};
  detector_->quad_decimate = static_cast<float>(std::clamp(decimate, 1.0, 8.0));
  return run(crop, x0, y0);
}

std::vector<TagObservation> TagDetector::run(const GrayImage& image, int x0, int y0) {
  // Zero-copy view: the detector only reads the input image (decimation,
  // blur and thresholding write into images of its own).
  image_u8_t view{image.width, image.height, image.stride, const_cast<std::uint8_t*>(image.data)};
  zarray_t* found = apriltag_detector_detect(detector_, &view);
  std::vector<TagObservation> out;
  out.reserve(static_cast<std::size_t>(zarray_size(found)));
  for (int i = 0; i < zarray_size(found); ++i) {
    apriltag_detection_t* d = nullptr;
    zarray_get(found, i, &d);
    if (d->hamming > settings_.max_hamming) continue;
    if (d->decision_margin < settings_.min_decision_margin) continue;
    TagObservation o;
    o.id = d->id;
    o.hamming = d->hamming;
    o.decision_margin = d->decision_margin;
    for (std::size_t k = 0; k < 4; ++k) {
      o.corners[k] = {d->p[k][0] - 0.5 + x0, d->p[k][1] - 0.5 + y0};
    }
    out.push_back(o);
  }
  apriltag_detections_destroy(found);
  return out;
}

}  // namespace wandrec::tracker
