// SPDX-License-Identifier: MIT
#pragma once
// LibcameraFrameSource: captures one stream from a libcamera camera and
// pushes 8-bit luma frames (PixelFormat::Gray8) to a FrameSink.
//
// One stream (role VideoRecording) of the configured size and pixel format;
// requests with mapped buffers are recycled. YUV420, NV12 and R8 frames
// point into the mapped buffer (no copy): the request is requeued when the
// last holder of the frame's keepalive lets go. YUYV/RGB888/BGR888 are
// converted to luma (drivers/luma.hpp) and requeued at once. Timestamps are the request's
// SensorTimestamp (CLOCK_MONOTONIC), or the buffer's when absent; gaps in
// the buffers' sequence numbers count as drops.
//
// Threads: start() configures on the caller's thread and throws
// std::runtime_error naming camera and cause (no camera, format refused,
// a size other than the one asked — the camera model is calibrated for
// one size —, allocation failed). Other adjustments (buffer count, stride)
// are logged. The sink is called on libcamera's completion thread.
// stop() stops the camera; after it returns no callback runs. Frames still
// held keep the camera's buffers alive until released.
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "drivers/frame.hpp"
#include "drivers/libcamera/libcamera_options.hpp"

namespace wandrec::drivers {

// What the camera agreed to, logged at start.
struct LibcameraNegotiated {
  std::string camera_id;
  std::string pixel_format;  // libcamera's name, "YUV420"
  int width = 0;
  int height = 0;
  int stride = 0;
  int buffers = 0;
  std::string describe() const;
};

class LibcameraFrameSource final : public FrameSource {
 public:
  explicit LibcameraFrameSource(LibcameraOptions options);  // validates
  ~LibcameraFrameSource() override;
  LibcameraFrameSource(const LibcameraFrameSource&) = delete;
  LibcameraFrameSource& operator=(const LibcameraFrameSource&) = delete;

  void start(FrameSink& sink) override;
  void stop() override;
  SourceStats stats() const override;
  std::string describe() const override;
  std::optional<LibcameraNegotiated> negotiated() const;

  struct State;  // camera, allocator, mappings, requests (libcamera_source.cpp)

 private:
  LibcameraOptions options_;
  std::shared_ptr<State> state_;
};

}  // namespace wandrec::drivers
