// SPDX-License-Identifier: MIT
#pragma once
// Node: one stage of wandrecd's graph (graph.hpp). What a stage receives
// is its sink side (drivers::FrameSink::push_frame, PoseSink::push_pose,
// drivers::EventSink::push_event); Node is the side the Graph drives, as
// Monado splits xrt_frame_sink from xrt_frame_node.
//
// stop() ends the node's work for good: a thread it owns is joined, a wait
// inside one of its pushes returns, and after stop() returns the node
// pushes nothing further downstream. Idempotent; called once by the Graph
// (on the thread that stops the graph), never concurrently with itself.
#include <cstdint>
#include <string>
#include <string_view>

namespace wandrec::tracker {
struct TrackedPose;
}

namespace wandrec::daemon {

class Node {
 public:
  virtual ~Node() = default;
  virtual std::string_view name() const = 0;
  virtual void stop() = 0;
};

// Receives tracked poses (on the detection thread).
class PoseSink {
 public:
  virtual ~PoseSink() = default;
  // `ts_ns`: the frame's CLOCK_MONOTONIC capture time.
  virtual void push_pose(std::int64_t ts_ns, const tracker::TrackedPose& pose) = 0;
  // No pose follows (the camera's stream ended).
  virtual void end_of_poses(const std::string& reason) = 0;
};

}  // namespace wandrec::daemon
