// SPDX-License-Identifier: MIT
#include "drivers/frame.hpp"

namespace wandrec::drivers {

std::string to_string(PixelFormat f) {
  switch (f) {
    case PixelFormat::Gray8: return "GREY";
    case PixelFormat::Yuyv: return "YUYV";
    case PixelFormat::Nv12: return "NV12";
    case PixelFormat::Mjpeg: return "MJPG";
    case PixelFormat::Rgb24: return "RGB3";
    case PixelFormat::Bgr24: return "BGR3";
  }
  return "unknown";
}

}  // namespace wandrec::drivers
