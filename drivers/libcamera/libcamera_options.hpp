// SPDX-License-Identifier: MIT
#pragma once
// Options of the libcamera capture back end ([camera.libcamera] in the
// daemon's TOML, docs/config-drivers.md), validation and TOML reading. No
// libcamera here, so a config parses on builds without WANDREC_WITH_LIBCAMERA.
#include <cstdint>
#include <optional>
#include <string>
#include <utility>

namespace wandrec {
class TomlReader;
}

namespace wandrec::drivers {

struct LibcameraOptions {
  std::string camera_id;  // libcamera camera id; empty: use `index`
  int index = 0;          // position in CameraManager::cameras() (sorted by id)
  int width = 640;
  int height = 480;
  // libcamera pixel format name: "YUV420" | "NV12" | "R8" (luma without copy),
  // "YUYV", "RGB888", "BGR888" (converted to luma; vimc offers only RGB).
  std::string pixel_format = "YUV420";
  int buffers = 0;                      // 0: libcamera's default for the role
  std::optional<int> exposure_us;       // controls::ExposureTime (AE off)
  std::optional<double> analogue_gain;  // controls::AnalogueGain
  // controls::FrameDurationLimits {min, max} in us; e.g. {33333, 33333} = 30 fps.
  std::optional<std::pair<std::int64_t, std::int64_t>> frame_duration_us;

  void validate() const;  // std::invalid_argument naming the field
};

// Reads a [camera.libcamera] table; calls r.finish().
LibcameraOptions libcamera_options_from_toml(TomlReader& r);

// Whether `name` is one of the pixel formats above.
bool libcamera_format_supported(const std::string& name);

}  // namespace wandrec::drivers
