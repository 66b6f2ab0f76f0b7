// SPDX-License-Identifier: MIT
#pragma once
// ReplayFrameSource: plays a frame directory as a camera. The directory
// holds frames.csv (frame_list.hpp) and the images (PNG, JPEG or PGM/PPM,
// frame_image.hpp), as written by `wandrec render`. Frames are pushed in
// the file's own pixels (frame_image.hpp: Gray8 or Bgr24; the daemon's
// converter makes them luma) with timestamp clock.origin + t on
// CLOCK_MONOTONIC.
//
// Bad input: the constructor reads and checks frames.csv (every row, every
// image file exists) and throws InputError "frames.csv:line:column: ...".
// An image that fails to decode at play time is skipped and counted in
// stats().errors; last_error() tells which.
//
// Threads: start() launches the capture thread, which calls the sink;
// stop() joins it (no callback after it returns). After the last frame the
// sink gets end_of_stream("end of replay").
#include <atomic>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "drivers/frame.hpp"
#include "drivers/replay/frame_list.hpp"
#include "drivers/replay/replay_clock.hpp"

namespace wandrec::drivers {

struct ReplayFrameOptions {
  std::filesystem::path dir;  // holds frames.csv
};

class ReplayFrameSource final : public FrameSource {
 public:
  ReplayFrameSource(ReplayFrameOptions options, std::shared_ptr<ReplayClock> clock);
  ~ReplayFrameSource() override;
  ReplayFrameSource(const ReplayFrameSource&) = delete;
  ReplayFrameSource& operator=(const ReplayFrameSource&) = delete;

  void start(FrameSink& sink) override;
  void stop() override;
  SourceStats stats() const override;
  std::string describe() const override;

  std::size_t frame_count() const { return entries_.size(); }
  double duration() const { return entries_.empty() ? 0.0 : entries_.back().t; }
  std::string last_error() const;

 private:
  void run(FrameSink& sink);

  ReplayFrameOptions options_;
  std::shared_ptr<ReplayClock> clock_;
  std::vector<FrameEntry> entries_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> frames_{0};
  std::atomic<std::uint64_t> errors_{0};
  mutable std::mutex error_mu_;
  std::string last_error_;
};

}  // namespace wandrec::drivers
