// SPDX-License-Identifier: MIT
#pragma once
// RecorderInbox: the graph's hop onto the recorder's io_context. Poses
// (from the tracker, detection thread) and button events (from the button
// source's thread) are posted there and handed to the Recorder in the
// order they were posted, so the recorder has a single writer.
//
// The end of the camera stream ends an open take ("end-of-stream") and
// makes later button events meaningless (ignored, logged). After stop()
// button events are ignored too, while poses already posted still reach
// the recorder (the shutdown closes the take behind them).
//
// A pose observer (set_pose_observer, before the sources start) sees each
// pose on the io thread right after the recorder, with the take's state
// then: the daemon's live stream. It must return at once.
//
// Threads: poses()/buttons() are pushed from any thread; frames_ended(),
// events_ended() on the io thread.
#include <asio/io_context.hpp>
#include <atomic>
#include <cstdint>
#include <functional>
#include <string>

#include "daemon/graph/node.hpp"
#include "drivers/event_source.hpp"
#include "pipeline/sample.hpp"

namespace wandrec::daemon {

class Recorder;

class RecorderInbox final : public Node {
 public:
  RecorderInbox(asio::io_context& io, Recorder& recorder);

  std::string_view name() const override { return "recorder inbox"; }
  void stop() override { closed_ = true; }
  PoseSink& poses() { return poses_; }
  drivers::EventSink& buttons() { return buttons_; }
  bool frames_ended() const { return frames_ended_; }
  bool events_ended() const { return events_ended_; }
  // (ts_ns, pose, session id of the open take or "")
  using PoseObserver =
      std::function<void(std::int64_t, const pipeline::Sample&, const std::string&)>;
  void set_pose_observer(PoseObserver fn) { observer_ = std::move(fn); }

 private:
  struct Poses final : PoseSink {
    RecorderInbox& in;
    explicit Poses(RecorderInbox& i) : in(i) {}
    void push_pose(std::int64_t ts_ns, const tracker::TrackedPose& pose) override;
    void end_of_poses(const std::string& reason) override;
  };
  struct Buttons final : drivers::EventSink {
    RecorderInbox& in;
    explicit Buttons(RecorderInbox& i) : in(i) {}
    void push_event(const drivers::ButtonEvent& e) override;
    void end_of_stream(const std::string& reason) override;
  };

  asio::io_context& io_;
  Recorder& recorder_;
  Poses poses_{*this};
  Buttons buttons_{*this};
  PoseObserver observer_;
  std::atomic<bool> closed_{false};
  bool frames_ended_ = false;  // io thread
  bool events_ended_ = false;  // io thread
};

}  // namespace wandrec::daemon
