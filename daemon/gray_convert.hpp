#pragma once
// Luma of a camera frame as a contiguous 8-bit grey buffer, whatever the
// source's pixel format (Gray8, YUYV, NV12, RGB24, MJPEG). Pure function,
// thread-safe. Throws std::invalid_argument naming the problem (sizes that
// do not fit the data, an undecodable JPEG).
#include <cstdint>
#include <vector>

#include "drivers/frame.hpp"

namespace wandrec::daemon {

struct GrayBuffer {
  std::vector<std::uint8_t> pixels;  // width * height, rows packed
  int width = 0;
  int height = 0;
};

void to_gray(const drivers::Frame& frame, GrayBuffer& out);

}  // namespace wandrec::daemon
