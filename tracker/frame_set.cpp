// SPDX-License-Identifier: MIT
#include "tracker/frame_set.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "common/atomic_file.hpp"

namespace wandrec::tracker {

cv::Mat load_gray(const std::filesystem::path& file) {
  cv::Mat im = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
  if (im.empty()) throw std::runtime_error(file.string() + ": cannot read image");
  if (im.depth() != CV_8U) throw std::runtime_error(file.string() + ": not an 8-bit image");
  if (im.channels() == 3)
    cv::cvtColor(im, im, cv::COLOR_BGR2GRAY);
  else if (im.channels() == 4)
    cv::cvtColor(im, im, cv::COLOR_BGRA2GRAY);
  else if (im.channels() != 1)
    throw std::runtime_error(file.string() + ": unsupported channel count");
  return im;
}

void write_png(const std::filesystem::path& file, const cv::Mat& image) {
  std::vector<unsigned char> buf;
  if (!cv::imencode(".png", image, buf, {cv::IMWRITE_PNG_COMPRESSION, 9})) {
    throw std::runtime_error(file.string() + ": PNG encoding failed");
  }
  write_file_atomic(file, std::string_view(reinterpret_cast<const char*>(buf.data()), buf.size()));
}

}  // namespace wandrec::tracker
