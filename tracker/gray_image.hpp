// SPDX-License-Identifier: MIT
#pragma once
// A borrowed 8-bit grey image: a view of memory owned by someone else (a
// camera buffer's luma plane, a cv::Mat, a test array). Nothing is copied;
// the owner keeps the memory alive and unchanged while the view is used.
// Rows are `stride` bytes apart (stride >= width).
#include <cstdint>

namespace wandrec::tracker {

struct GrayImage {
  const std::uint8_t* data = nullptr;
  int width = 0;
  int height = 0;
  int stride = 0;
};

}  // namespace wandrec::tracker
