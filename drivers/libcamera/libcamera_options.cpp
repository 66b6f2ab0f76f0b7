// SPDX-License-Identifier: MIT
#include "drivers/libcamera/libcamera_options.hpp"

#include <array>
#include <stdexcept>
#include <string_view>

#include "common/toml_reader.hpp"

namespace wandrec::drivers {
namespace {
constexpr std::array<std::string_view, 6> kFormats{"YUV420", "NV12",   "R8",
                                                   "YUYV",   "RGB888", "BGR888"};
const char* kFormatList = "YUV420, NV12, R8, YUYV, RGB888, BGR888";
}  // namespace

bool libcamera_format_supported(const std::string& name) {
  for (auto f : kFormats) {
    if (name == f) return true;
  }
  return false;
}

void LibcameraOptions::validate() const {
  if (camera_id.empty() && index < 0)
    throw std::invalid_argument("camera.libcamera.index: must be >= 0");
  if (width < 16 || width > 8192 || height < 16 || height > 8192) {
    throw std::invalid_argument("camera.libcamera.width/height: must be 16..8192");
  }
  if (!libcamera_format_supported(pixel_format)) {
    throw std::invalid_argument("camera.libcamera.pixel_format: '" + pixel_format +
                                "' is not one of " + kFormatList);
  }
  if (buffers < 0 || buffers > 32)
    throw std::invalid_argument("camera.libcamera.buffers: must be 0..32");
  if (exposure_us && *exposure_us <= 0)
    throw std::invalid_argument("camera.libcamera.exposure_us: must be > 0");
  if (analogue_gain && !(*analogue_gain >= 1.0 && *analogue_gain <= 64.0)) {
    throw std::invalid_argument("camera.libcamera.analogue_gain: must be 1..64");
  }
  if (frame_duration_us &&
      (frame_duration_us->first <= 0 || frame_duration_us->second < frame_duration_us->first)) {
    throw std::invalid_argument("camera.libcamera.frame_duration_us: need 0 < min <= max");
  }
}

LibcameraOptions libcamera_options_from_toml(TomlReader& r) {
  LibcameraOptions o;
  o.camera_id = r.get("camera_id", o.camera_id);
  o.index = r.get("index", o.index);
  if (o.index < 0) r.fail("index", "must be >= 0");
  if (r.has("camera_id") && r.has("index")) r.fail("index", "give camera_id or index, not both");
  o.width = r.get("width", o.width);
  if (o.width < 16 || o.width > 8192) r.fail("width", "must be 16..8192");
  o.height = r.get("height", o.height);
  if (o.height < 16 || o.height > 8192) r.fail("height", "must be 16..8192");
  o.pixel_format = r.get("pixel_format", o.pixel_format);
  if (!libcamera_format_supported(o.pixel_format)) {
    r.fail("pixel_format", "'" + o.pixel_format + "' is not one of " + kFormatList);
  }
  o.buffers = r.get("buffers", o.buffers);
  if (o.buffers < 0 || o.buffers > 32) r.fail("buffers", "must be 0..32");
  if (r.has("exposure_us")) {
    o.exposure_us = r.get("exposure_us", 0);
    if (*o.exposure_us <= 0) r.fail("exposure_us", "must be > 0");
  }
  if (auto g = r.get_double("analogue_gain")) {
    if (!(*g >= 1.0 && *g <= 64.0)) r.fail("analogue_gain", "must be 1..64");
    o.analogue_gain = *g;
  }
  if (auto d = r.numbers("frame_duration_us", 2)) {
    const auto lo = static_cast<std::int64_t>((*d)[0]);
    const auto hi = static_cast<std::int64_t>((*d)[1]);
    if (lo <= 0 || hi < lo) r.fail("frame_duration_us", "need [min, max] with 0 < min <= max");
    o.frame_duration_us = std::make_pair(lo, hi);
  }
  r.finish();
  return o;
}

}  // namespace wandrec::drivers
