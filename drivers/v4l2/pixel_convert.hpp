#pragma once
// Pixel conversions of the V4L2 back end: every capture format to 8-bit
// luma (the tracker's input). Pure functions on borrowed buffers, no device.
//   GREY  is luma already; NV12's first plane is luma (both: no copy, the
//         source hands out the mmap buffer itself).
//   YUYV  luma is every other byte: copied out.
//   MJPG  decoded by libjpeg(-turbo) straight to grayscale (only the Y
//         component is decoded); tables a UVC camera leaves out are the
//         standard ones.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace wandrec::drivers {

// Copies the Y bytes of packed YUYV (Y0 U Y1 V) rows to `dst` (width bytes per
// row, dst_stride apart). src must hold height rows of src_stride >= 2*width.
void yuyv_to_gray(std::span<const std::uint8_t> src, int width, int height, int src_stride,
                  std::uint8_t* dst, int dst_stride);

struct DecodedGray {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;  // width * height, stride = width
};

// Decodes a JPEG to 8-bit grayscale into `out` (its buffer is reused).
// Returns false with `error` set on a corrupt, truncated or oversized image
// (libjpeg warnings count as errors: a damaged frame is not tracked).
bool mjpeg_to_gray(std::span<const std::uint8_t> jpeg, DecodedGray& out, std::string& error);

// Largest accepted JPEG side, against garbage headers claiming huge images.
inline constexpr int kMaxJpegSide = 8192;

}  // namespace wandrec::drivers
