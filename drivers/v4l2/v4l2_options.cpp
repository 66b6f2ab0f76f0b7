// SPDX-License-Identifier: MIT
#include "drivers/v4l2/v4l2_options.hpp"

#include <linux/videodev2.h>

#include <cstdio>
#include <stdexcept>
#include <thread>

#include "common/toml_reader.hpp"

namespace wandrec::drivers {

PixelFormat v4l2_format_from_string(const std::string& name) {
  if (name == "GREY") return PixelFormat::Gray8;
  if (name == "YUYV") return PixelFormat::Yuyv;
  if (name == "NV12") return PixelFormat::Nv12;
  if (name == "MJPG" || name == "MJPEG") return PixelFormat::Mjpeg;
  throw std::invalid_argument("unknown pixel format '" + name + "' (GREY, YUYV, NV12, MJPG)");
}

std::uint32_t fourcc_of(PixelFormat f) {
  switch (f) {
    case PixelFormat::Gray8: return V4L2_PIX_FMT_GREY;
    case PixelFormat::Yuyv: return V4L2_PIX_FMT_YUYV;
    case PixelFormat::Nv12: return V4L2_PIX_FMT_NV12;
    case PixelFormat::Mjpeg: return V4L2_PIX_FMT_MJPEG;
    case PixelFormat::Rgb24: return V4L2_PIX_FMT_RGB24;
    case PixelFormat::Bgr24: return V4L2_PIX_FMT_BGR24;
  }
  return 0;
}

std::string fourcc_to_string(std::uint32_t f) {
  std::string s;
  for (int i = 0; i < 4; ++i) {
    const char c = static_cast<char>((f >> (8 * i)) & 0xff);
    s.push_back(c >= 0x20 && c < 0x7f ? c : '?');
  }
  return s;
}

void V4l2Options::validate() const {
  if (device.empty()) throw std::invalid_argument("camera.v4l2.device: must not be empty");
  if (format == PixelFormat::Rgb24 || format == PixelFormat::Bgr24) {
    throw std::invalid_argument("camera.v4l2.format: must be GREY, YUYV, NV12 or MJPG");
  }
  if (width < 16 || width > 8192 || height < 16 || height > 8192) {
    throw std::invalid_argument("camera.v4l2.width/height: must be 16..8192");
  }
  if (fps < 0 || fps > 1000) throw std::invalid_argument("camera.v4l2.fps: must be 0..1000");
  if (buffers < 0 || buffers > 32)
    throw std::invalid_argument("camera.v4l2.buffers: must be 0..32");
  if (exposure_us && *exposure_us <= 0) {
    throw std::invalid_argument("camera.v4l2.exposure_us: must be > 0");
  }
  if (reopen_min_ms < 1 || reopen_max_ms < reopen_min_ms) {
    throw std::invalid_argument("camera.v4l2.reopen_min_ms/reopen_max_ms: need 1 <= min <= max");
  }
  if (stall_ms < 0) throw std::invalid_argument("camera.v4l2.stall_ms: must be >= 0");
}

std::string V4l2Options::device_path() const {
  if (device.find('/') != std::string::npos) return device;
  return "/dev/v4l/by-id/" + device;
}

int V4l2Options::buffer_count() const {
  if (buffers > 0) return buffers;
  const unsigned cores = std::thread::hardware_concurrency();
  return static_cast<int>(cores == 0 ? 4 : cores + 1);
}

std::string V4l2Negotiated::describe() const {
  char fps_text[32];
  std::snprintf(fps_text, sizeof fps_text, "%.3g", fps);
  return path + " (" + driver + ", " + card + "): " + to_string(format) + " " +
         std::to_string(width) + "x" + std::to_string(height) + " stride " +
         std::to_string(bytesperline) + ", " + (fps > 0 ? std::string(fps_text) : "?") + " fps, " +
         std::to_string(buffers) + " buffers, " + (monotonic_timestamps ? "monotonic" : "host") +
         " timestamps";
}

V4l2Options v4l2_options_from_toml(TomlReader& r) {
  V4l2Options o;
  o.device = r.get("device", o.device);
  if (o.device.empty()) r.fail("device", "must not be empty");
  if (auto f = r.get_string("format")) {
    try {
      o.format = v4l2_format_from_string(*f);
    } catch (const std::invalid_argument& e) {
      r.fail("format", e.what());
    }
  }
  auto range = [&r](const char* key, int v, int lo, int hi) {
    if (v < lo || v > hi) {
      r.fail(key, "must be " + std::to_string(lo) + ".." + std::to_string(hi) + " (got " +
                      std::to_string(v) + ")");
    }
    return v;
  };
  o.width = range("width", r.get("width", o.width), 16, 8192);
  o.height = range("height", r.get("height", o.height), 16, 8192);
  o.fps = range("fps", r.get("fps", o.fps), 0, 1000);
  o.buffers = range("buffers", r.get("buffers", o.buffers), 0, 32);
  if (r.has("exposure_us")) {
    o.exposure_us = range("exposure_us", r.get("exposure_us", 0), 1, 10'000'000);
  }
  if (r.has("gain")) o.gain = r.get("gain", 0);
  o.reopen_min_ms = range("reopen_min_ms", r.get("reopen_min_ms", o.reopen_min_ms), 1, 60000);
  o.reopen_max_ms =
      range("reopen_max_ms", r.get("reopen_max_ms", o.reopen_max_ms), o.reopen_min_ms, 600000);
  o.stall_ms = range("stall_ms", r.get("stall_ms", o.stall_ms), 0, 600000);
  r.finish();
  return o;
}

}  // namespace wandrec::drivers
