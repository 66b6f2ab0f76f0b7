// SPDX-License-Identifier: MIT
#include "drivers/replay/frame_image.hpp"

#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "common/input_error.hpp"

namespace wandrec::drivers {

Frame read_frame_image(const std::filesystem::path& file) {
  // ANYCOLOR keeps grey files grey and gives colour ones as B,G,R without
  // alpha; ANYDEPTH keeps 16-bit samples so that they are refused, not
  // scaled.
  auto image = std::make_shared<cv::Mat>(
      cv::imread(file.string(), cv::IMREAD_ANYCOLOR | cv::IMREAD_ANYDEPTH));
  if (image->empty()) throw InputError(file.string(), "cannot read or decode the image");
  if (image->depth() != CV_8U) throw InputError(file.string(), "not an 8-bit image");
  if (image->channels() != 1 && image->channels() != 3) {
    throw InputError(file.string(), std::to_string(image->channels()) + " channels (1 or 3 read)");
  }
  Frame f;
  f.width = image->cols;
  f.height = image->rows;
  f.stride = static_cast<int>(image->step[0]);
  f.format = image->channels() == 1 ? PixelFormat::Gray8 : PixelFormat::Bgr24;
  f.data = std::span<const std::uint8_t>(image->data, image->step[0] * image->rows);
  f.keepalive = image;
  return f;
}

}  // namespace wandrec::drivers
