#include "daemon/gray_convert.hpp"

#include <cstring>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>
#include <string>

namespace wandrec::daemon {

using drivers::PixelFormat;

void to_gray(const drivers::Frame& f, GrayBuffer& out) {
  if (f.format == PixelFormat::Mjpeg) {
    const cv::Mat raw(1, static_cast<int>(f.data.size()), CV_8UC1,
                      const_cast<std::uint8_t*>(f.data.data()));
    const cv::Mat img = cv::imdecode(raw, cv::IMREAD_GRAYSCALE);
    if (img.empty()) throw std::invalid_argument("MJPEG frame does not decode");
    out.width = img.cols;
    out.height = img.rows;
    out.pixels.resize(static_cast<std::size_t>(img.cols) * img.rows);
    for (int y = 0; y < img.rows; ++y) {
      std::memcpy(out.pixels.data() + static_cast<std::size_t>(y) * img.cols, img.ptr(y),
                  static_cast<std::size_t>(img.cols));
    }
    return;
  }
  const int bpp = f.format == PixelFormat::Yuyv ? 2 : f.format == PixelFormat::Rgb24 ? 3 : 1;
  if (f.width <= 0 || f.height <= 0 || f.stride < f.width * bpp) {
    throw std::invalid_argument("frame geometry " + std::to_string(f.width) + "x" +
                                std::to_string(f.height) + " stride " + std::to_string(f.stride) +
                                " is not valid for " + drivers::to_string(f.format));
  }
  const std::size_t need =
      static_cast<std::size_t>(f.stride) * (f.height - 1) + static_cast<std::size_t>(f.width) * bpp;
  if (f.data.size() < need) {
    throw std::invalid_argument("frame holds " + std::to_string(f.data.size()) + " bytes, " +
                                std::to_string(need) + " needed");
  }
  out.width = f.width;
  out.height = f.height;
  out.pixels.resize(static_cast<std::size_t>(f.width) * f.height);
  for (int y = 0; y < f.height; ++y) {
    const std::uint8_t* src = f.data.data() + static_cast<std::size_t>(y) * f.stride;
    std::uint8_t* dst = out.pixels.data() + static_cast<std::size_t>(y) * f.width;
    switch (f.format) {
      case PixelFormat::Gray8:
      case PixelFormat::Nv12:  // the Y plane comes first
        std::memcpy(dst, src, static_cast<std::size_t>(f.width));
        break;
      case PixelFormat::Yuyv:
        for (int x = 0; x < f.width; ++x) dst[x] = src[2 * x];
        break;
      case PixelFormat::Rgb24:
        for (int x = 0; x < f.width; ++x) {
          const int r = src[3 * x], g = src[3 * x + 1], b = src[3 * x + 2];
          dst[x] = static_cast<std::uint8_t>((77 * r + 150 * g + 29 * b + 128) >> 8);
        }
        break;
      case PixelFormat::Mjpeg: break;  // handled above
    }
  }
}

}  // namespace wandrec::daemon
