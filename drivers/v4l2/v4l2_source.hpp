// SPDX-License-Identifier: MIT
#pragma once
// V4l2FrameSource: captures from a V4L2 device (single-planar capture,
// mmap streaming) and pushes 8-bit luma frames to a FrameSink.
//
// Formats: GREY and NV12 frames point into the mmap buffer itself (no
// copy); the buffer goes back to the driver when the last holder of the
// frame's keepalive lets go. YUYV is copied to luma, MJPG decoded to luma
// (drivers/luma.hpp, into the source's BufferPool); their mmap buffer is
// requeued at once, a frame that does not convert is counted as an error
// and dropped. Every Frame is
// PixelFormat::Gray8 with the device's buffer timestamp (CLOCK_MONOTONIC;
// dequeue time when the driver's stamps are not monotonic) and a sequence
// number continuous across reopens; gaps in the driver's sequence numbers
// are counted as drops.
//
// Errors never end the process: a lost device (ENODEV, EIO, unplug), a
// failing ioctl or a stall of stall_ms is logged, counted in
// SourceStats::errors, and the device is reopened with exponential backoff
// until stop(). Only start() throws: when the options are invalid or the
// first open/negotiation fails (V4l2Error, naming device and cause; a
// driver that offers another size than the one asked is such a failure).
//
// Threads: start() negotiates on the caller's thread, then one capture
// thread runs the poll loop and calls the sink. stats(), negotiated() and
// describe() may be called from any thread. stop() joins (two-phase
// lifetime of FrameSource); the destructor frees what no frame holds.
#include <atomic>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>

#include "drivers/buffer_pool.hpp"
#include "drivers/frame.hpp"
#include "drivers/stop_signal.hpp"
#include "drivers/v4l2/v4l2_options.hpp"

struct v4l2_buffer;  // <linux/videodev2.h>

namespace wandrec::drivers {

class V4l2Error : public std::runtime_error {
 public:
  V4l2Error(const std::string& message, int errnum)
      : std::runtime_error(message), errnum_(errnum) {}
  int errnum() const { return errnum_; }  // errno of the failed call, 0 if none

 private:
  int errnum_;
};

class V4l2FrameSource final : public FrameSource {
 public:
  explicit V4l2FrameSource(V4l2Options options);  // validates (std::invalid_argument)
  ~V4l2FrameSource() override;
  V4l2FrameSource(const V4l2FrameSource&) = delete;
  V4l2FrameSource& operator=(const V4l2FrameSource&) = delete;

  void start(FrameSink& sink) override;
  void stop() override;
  SourceStats stats() const override;
  std::string describe() const override;

  // What the device agreed to at the last (re)open; nullopt before start.
  std::optional<V4l2Negotiated> negotiated() const;
  // Opens the device, negotiates like start() and closes it again: for
  // probes and `--check` style commands. Throws V4l2Error.
  static V4l2Negotiated probe(const V4l2Options& options);

  struct Device;  // an open, streaming device (v4l2_source.cpp)

 private:
  void run();
  // Streams from `dev` until it fails (returns the reason) or stop.
  std::string stream(const std::shared_ptr<Device>& dev);
  // The steps of one loop of stream().
  struct Stream;
  // Waits for and dequeues a buffer: false with `why` empty to try again,
  // false with `why` set when the device failed or stop was asked.
  bool next_buffer(Stream& st, v4l2_buffer& b, std::string& why);
  void count_sequence(Stream& st, std::uint32_t device_sequence);
  // The dequeued buffer as a luma frame, or nullopt (counted) when it is
  // damaged or does not convert.
  std::optional<Frame> luma_frame(Stream& st, const v4l2_buffer& b);
  std::int64_t capture_time(Stream& st, const v4l2_buffer& b);

  V4l2Options options_;
  FrameSink* sink_ = nullptr;
  std::shared_ptr<Device> first_;  // opened by start(), streamed by run()
  std::thread thread_;
  StopSignal stop_;
  mutable std::mutex mutex_;  // guards negotiated_
  std::optional<V4l2Negotiated> negotiated_;
  std::atomic<std::uint64_t> frames_{0}, dropped_{0}, errors_{0};
  std::uint64_t next_sequence_ = 0;  // capture thread
  BufferPool pool_;                  // luma of converted formats
};

}  // namespace wandrec::drivers
