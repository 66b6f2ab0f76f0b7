// SPDX-License-Identifier: MIT
#pragma once
// TrackerSink: runs the CubeTracker on each Gray8 frame it is pushed (on
// the slot's detection thread) and pushes every pose found, with the
// frame's capture time, to `next`. A frame the tracker throws on is
// counted with its error; a frame without a pose is simply not passed on.
// A frame is counted late when its tracking finished (CLOCK_MONOTONIC, the
// clock of Frame::timestamp_ns) after the next frame was due: its capture
// time plus the camera's frame period, taken from the last tracked frame
// (time difference over sequence difference, so skipped frames do not
// stretch it). The first frame, having no period yet, is never late.
//
// Threads: push_frame/end_of_stream on one thread (the slot's); stats()
// from anywhere.
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>

#include "daemon/graph/node.hpp"
#include "drivers/frame.hpp"
#include "tracker/cube_tracker.hpp"

namespace wandrec::daemon {

struct TrackerStats {
  std::uint64_t frames = 0;      // frames pushed (tracked or not)
  std::uint64_t tracked = 0;     // frames with a pose
  std::uint64_t late = 0;        // tracking finished after the next frame was due
  std::uint64_t bad_frames = 0;  // the tracker threw
  std::string last_error;
};

class TrackerSink final : public Node, public drivers::FrameSink {
 public:
  TrackerSink(std::unique_ptr<tracker::CubeTracker> tracker, PoseSink& next);

  std::string_view name() const override { return "tracker"; }
  void stop() override;
  void push_frame(const drivers::Frame& frame) override;
  void end_of_stream(const std::string& reason) override;
  TrackerStats stats() const;

 private:
  std::unique_ptr<tracker::CubeTracker> tracker_;
  PoseSink& next_;
  mutable std::mutex mu_;
  TrackerStats stats_;
  bool stopped_ = false;
  std::int64_t last_ts_ = 0;  // push_frame's thread only
  std::uint64_t last_sequence_ = 0;
  bool have_last_ = false;
};

}  // namespace wandrec::daemon
