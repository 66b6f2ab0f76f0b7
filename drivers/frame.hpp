// SPDX-License-Identifier: MIT
#pragma once
// A camera frame and the two small interfaces every capture back end and
// every consumer speaks: FrameSource (pushes) and FrameSink (receives).
//
// Ownership: a Frame borrows its pixels. They stay valid while push_frame()
// runs; a sink that wants them longer keeps `keepalive` (a reference to the
// buffer's owner: an mmap slot, a libcamera request, a decoded image).
// Timestamps are the capture time on CLOCK_MONOTONIC in nanoseconds, taken
// from the device (V4L2 buffer, libcamera SensorTimestamp) or, for replay,
// from the file's time column mapped onto the replay's start instant.
#include <cstdint>
#include <memory>
#include <span>
#include <string>

namespace wandrec::drivers {

// Rgb24 and Bgr24 are 3 bytes a pixel, stored R,G,B and B,G,R.
enum class PixelFormat { Gray8, Yuyv, Nv12, Mjpeg, Rgb24, Bgr24 };

std::string to_string(PixelFormat f);

struct Frame {
  int width = 0;
  int height = 0;
  int stride = 0;  // bytes per row of the first plane
  PixelFormat format = PixelFormat::Gray8;
  std::span<const std::uint8_t> data;  // all planes, borrowed
  std::int64_t timestamp_ns = 0;       // CLOCK_MONOTONIC capture time
  std::uint64_t sequence = 0;          // source's own counter; gaps are drops
  std::shared_ptr<const void> keepalive;
};

// Receives frames on the source's capture thread. Must not block for long.
class FrameSink {
 public:
  virtual ~FrameSink() = default;
  virtual void push_frame(const Frame& frame) = 0;
  // The source has stopped for good (end of a replay file, device gone for
  // good); `reason` is for the log. Default: ignore.
  virtual void end_of_stream(const std::string& reason) { (void)reason; }
};

struct SourceStats {
  std::uint64_t frames = 0;
  std::uint64_t dropped = 0;  // from sequence-number gaps
  std::uint64_t errors = 0;   // recovered device errors (reopen, bad buffer)
};

// A capture back end. Lifetime in two phases: stop() joins the capture
// thread and drops every reference to the sink (after it returns no callback
// runs), then the destructor frees device resources.
class FrameSource {
 public:
  virtual ~FrameSource() = default;
  virtual void start(FrameSink& sink) = 0;
  virtual void stop() = 0;
  virtual SourceStats stats() const = 0;
  virtual std::string describe() const = 0;
};

}  // namespace wandrec::drivers
