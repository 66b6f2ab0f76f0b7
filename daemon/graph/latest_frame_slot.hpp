// SPDX-License-Identifier: MIT
#pragma once
// LatestFrameSlot: the hand-off from the capture thread to the detection
// thread. push_frame keeps the frame itself (its keepalive holds the
// pixels: the capture buffer, no copy) in a one-frame slot; the slot's own
// thread pushes it on to `next` (the tracker). When detection is slower
// than the camera the newest frame wins and the overwritten ones are
// counted as skipped (live cameras). In lossless mode (fast replay)
// push_frame instead waits until its frame went through `next`, so every
// frame is tracked, in order, and poses keep their place among the button
// events.
//
// A frame without a keepalive borrows its pixels only for the push: the
// slot copies those (no source in drivers/ sends such frames).
//
// end_of_stream is passed on after the frame in the slot. Threads:
// push_frame/end_of_stream on the capture thread, `next` on the slot's
// thread, stop() joins it.
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "daemon/graph/node.hpp"
#include "drivers/frame.hpp"

namespace wandrec::daemon {

class LatestFrameSlot final : public Node, public drivers::FrameSink {
 public:
  LatestFrameSlot(drivers::FrameSink& next, bool lossless);
  ~LatestFrameSlot() override;
  LatestFrameSlot(const LatestFrameSlot&) = delete;
  LatestFrameSlot& operator=(const LatestFrameSlot&) = delete;

  std::string_view name() const override { return "latest-frame slot"; }
  void stop() override;
  void push_frame(const drivers::Frame& frame) override;
  void end_of_stream(const std::string& reason) override;
  // Frames overwritten before the tracker took them.
  std::uint64_t skipped() const;

 private:
  void run();

  drivers::FrameSink& next_;
  const bool lossless_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::optional<drivers::Frame> slot_;
  std::uint64_t submitted_ = 0;
  std::uint64_t completed_ = 0;
  std::uint64_t skipped_ = 0;
  std::optional<std::string> end_reason_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace wandrec::daemon
