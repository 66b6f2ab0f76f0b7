// SPDX-License-Identifier: MIT
#pragma once
// Options of the V4L2 capture back end ([camera.v4l2] in the daemon's TOML,
// docs/config-drivers.md), their validation and TOML reading, and what the
// device actually agreed to (V4l2Negotiated). No device access here.
#include <cstdint>
#include <optional>
#include <string>

#include "drivers/frame.hpp"

namespace wandrec {
class TomlReader;
}

namespace wandrec::drivers {

struct V4l2Options {
  // A path (/dev/video0, /dev/v4l/by-id/usb-...-video-index0) or a bare
  // by-id name, which is looked up in /dev/v4l/by-id/.
  std::string device = "/dev/video0";
  PixelFormat format = PixelFormat::Yuyv;  // Gray8 | Yuyv | Nv12 | Mjpeg
  int width = 640;
  int height = 480;
  int fps = 30;                    // 0: leave the driver's frame interval
  int buffers = 0;                 // mmap buffers; 0: number of cores + 1
  std::optional<int> exposure_us;  // manual exposure (V4L2_CID_EXPOSURE_ABSOLUTE, 100 us units)
  std::optional<int> gain;         // V4L2_CID_GAIN in the driver's units
  int reopen_min_ms = 100;         // first delay after the device was lost
  int reopen_max_ms = 5000;        // backoff doubles up to this
  int stall_ms = 5000;             // no frame this long while streaming: reopen (0: never)

  // Throws std::invalid_argument naming the field.
  void validate() const;
  // The path open() is given (bare by-id names resolved).
  std::string device_path() const;
  // buffers, with 0 replaced by cores + 1.
  int buffer_count() const;
};

// Reads a [camera.v4l2] table; unknown keys and bad values are InputErrors
// with file:line:col. Calls r.finish().
V4l2Options v4l2_options_from_toml(TomlReader& r);

// "GREY" | "YUYV" | "NV12" | "MJPG" (also "MJPEG") -> PixelFormat; throws
// std::invalid_argument for anything else (RGB3 is not a capture format here).
PixelFormat v4l2_format_from_string(const std::string& name);
// The V4L2 fourcc of a capture format.
std::uint32_t fourcc_of(PixelFormat f);
// Printable fourcc ("YUYV").
std::string fourcc_to_string(std::uint32_t fourcc);

// What the device agreed to, logged at every (re)open and available to probes.
struct V4l2Negotiated {
  std::string path;    // device path opened
  std::string driver;  // VIDIOC_QUERYCAP driver ("uvcvideo", "vivid")
  std::string card;
  PixelFormat format = PixelFormat::Gray8;  // capture format
  int width = 0;
  int height = 0;
  int bytesperline = 0;
  std::uint32_t sizeimage = 0;
  double fps = 0;                     // from the frame interval read back; 0 when unknown
  int buffers = 0;                    // mmap buffers granted
  bool monotonic_timestamps = false;  // buffer stamps are CLOCK_MONOTONIC
  std::string describe() const;
};

}  // namespace wandrec::drivers
