// SPDX-License-Identifier: MIT
#include "drivers/luma.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "drivers/jpeg.hpp"

namespace wandrec::drivers {
namespace {

[[noreturn]] void reject(PixelFormat format, const std::string& problem) {
  throw std::invalid_argument(to_string(format) + " frame: " + problem);
}

// Bytes the first plane needs: height rows of `stride`, the last one only
// as long as its pixels.
void check_geometry(const Frame& f, int bytes_per_pixel) {
  if (f.width <= 0 || f.height <= 0 || f.stride < f.width * bytes_per_pixel) {
    reject(f.format, "size " + std::to_string(f.width) + "x" + std::to_string(f.height) +
                         " stride " + std::to_string(f.stride) + " is not valid");
  }
  const std::size_t need = static_cast<std::size_t>(f.stride) * (f.height - 1) +
                           static_cast<std::size_t>(f.width) * bytes_per_pixel;
  if (f.data.size() < need) {
    reject(f.format, "holds " + std::to_string(f.data.size()) + " bytes, " +
                         std::to_string(f.width) + "x" + std::to_string(f.height) + " stride " +
                         std::to_string(f.stride) + " needs " + std::to_string(need));
  }
}

// The frame's metadata over a pooled buffer of width*height bytes.
Frame pooled_frame(const Frame& f, int width, int height,
                   std::shared_ptr<std::vector<std::uint8_t>> buffer) {
  Frame out;
  out.width = width;
  out.height = height;
  out.stride = width;
  out.format = PixelFormat::Gray8;
  out.data = std::span<const std::uint8_t>(*buffer);
  out.timestamp_ns = f.timestamp_ns;
  out.sequence = f.sequence;
  out.keepalive = std::move(buffer);
  return out;
}

Frame yuyv_luma(const Frame& f, BufferPool& pool) {
  check_geometry(f, 2);
  auto buffer = pool.take(static_cast<std::size_t>(f.width) * f.height);
  for (int y = 0; y < f.height; ++y) {
    const std::uint8_t* s = f.data.data() + static_cast<std::size_t>(y) * f.stride;
    std::uint8_t* d = buffer->data() + static_cast<std::size_t>(y) * f.width;
    for (std::size_t x = 0; x < static_cast<std::size_t>(f.width); ++x) d[x] = s[2 * x];
  }
  return pooled_frame(f, f.width, f.height, std::move(buffer));
}

// `red` and `blue` are the byte offsets of those channels in a pixel.
Frame rgb_luma(const Frame& f, BufferPool& pool, int red, int blue) {
  check_geometry(f, 3);
  auto buffer = pool.take(static_cast<std::size_t>(f.width) * f.height);
  for (int y = 0; y < f.height; ++y) {
    const std::uint8_t* s = f.data.data() + static_cast<std::size_t>(y) * f.stride;
    std::uint8_t* d = buffer->data() + static_cast<std::size_t>(y) * f.width;
    for (int x = 0; x < f.width; ++x) {
      const std::uint8_t* p = s + static_cast<std::ptrdiff_t>(3) * x;
      d[x] = static_cast<std::uint8_t>((77 * p[red] + 150 * p[1] + 29 * p[blue] + 128) >> 8);
    }
  }
  return pooled_frame(f, f.width, f.height, std::move(buffer));
}

Frame mjpeg_luma(const Frame& f, BufferPool& pool) {
  auto buffer = pool.take(0);
  int width = 0;
  int height = 0;
  int channels = 0;
  const std::string problem =
      decode_jpeg(f.data, JpegPixels::Gray, *buffer, width, height, channels);
  if (!problem.empty()) reject(f.format, problem);
  return pooled_frame(f, width, height, std::move(buffer));
}

}  // namespace

Frame to_luma(const Frame& frame, BufferPool& pool) {
  switch (frame.format) {
    case PixelFormat::Gray8: check_geometry(frame, 1); return frame;
    case PixelFormat::Nv12: {
      check_geometry(frame, 1);
      Frame view = frame;
      view.format = PixelFormat::Gray8;
      view.data = frame.data.first(
          std::min(frame.data.size(), static_cast<std::size_t>(frame.stride) * frame.height));
      return view;
    }
    case PixelFormat::Yuyv: return yuyv_luma(frame, pool);
    case PixelFormat::Rgb24: return rgb_luma(frame, pool, 0, 2);
    case PixelFormat::Bgr24: return rgb_luma(frame, pool, 2, 0);
    case PixelFormat::Mjpeg: return mjpeg_luma(frame, pool);
  }
  reject(frame.format, "unknown pixel format");
}

}  // namespace wandrec::drivers
