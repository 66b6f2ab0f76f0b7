// SPDX-License-Identifier: MIT
#pragma once
// VividOutput: the writing end of the vivid loopback in the HIL guest. Streams
// a fixed list of frames (cycled) to a V4L2 video-output device with mmap
// buffers on its own thread, so that vivid's capture device (loop_video=1)
// shows them. Test code, independent of wandrec_v4l2 on purpose: it is the
// ground truth the capture driver is compared against.
// Owns the fd, the buffers and the thread; stop() (or the destructor) ends
// streaming. frames_written() may be called from any thread.
#include <atomic>
#include <cstdint>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace wandrec::hil {

class VividOutput {
 public:
  // Opens `device`, sets width x height in `fourcc`; throws std::runtime_error.
  VividOutput(const std::string& device, int width, int height, std::uint32_t fourcc);
  ~VividOutput();
  VividOutput(const VividOutput&) = delete;
  VividOutput& operator=(const VividOutput&) = delete;

  // Starts streaming `frames` (each exactly sizeimage() bytes) in a cycle.
  void start(std::vector<std::vector<std::uint8_t>> frames);
  void stop();
  std::uint64_t frames_written() const { return written_; }
  std::size_t sizeimage() const { return sizeimage_; }
  int bytesperline() const { return bytesperline_; }
  const std::string& error() const { return error_; }

 private:
  void run();
  void fill(unsigned index);

  int fd_ = -1;
  std::size_t sizeimage_ = 0;
  int bytesperline_ = 0;
  struct Buffer {
    void* start = nullptr;
    std::size_t length = 0;
  };
  std::vector<Buffer> buffers_;
  std::vector<std::vector<std::uint8_t>> frames_;
  std::size_t next_ = 0;
  std::thread thread_;
  std::atomic<bool> stopping_{false};
  std::atomic<std::uint64_t> written_{0};
  std::string error_;  // set by the thread before it ends early
};

// Sets a control of a V4L2 device found by its name ("Loop Video"); throws
// std::runtime_error when there is no such control or setting fails.
void set_control_by_name(const std::string& device, const std::string& name, int value);

// The current value of control `id` (V4L2_CID_GAIN) of a V4L2 device;
// throws std::runtime_error.
int get_control(const std::string& device, std::uint32_t id);

// The size a capture device would give for `width`x`height` in `fourcc`
// (VIDIOC_TRY_FMT: nothing is changed); throws std::runtime_error.
std::pair<int, int> try_capture_size(const std::string& device, std::uint32_t fourcc, int width,
                                     int height);

}  // namespace wandrec::hil
