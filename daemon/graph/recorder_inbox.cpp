// SPDX-License-Identifier: MIT
#include "daemon/graph/recorder_inbox.hpp"

#include <spdlog/spdlog.h>

#include <asio/post.hpp>

#include "daemon/recorder.hpp"
#include "tracker/cube_tracker.hpp"

namespace wandrec::daemon {

RecorderInbox::RecorderInbox(asio::io_context& io, Recorder& recorder)
    : io_(io), recorder_(recorder) {}

void RecorderInbox::Poses::push_pose(std::int64_t ts_ns, const tracker::TrackedPose& pose) {
  const pipeline::Sample s = pose.sample;
  asio::post(in.io_, [&in = in, ts_ns, s] {
    in.recorder_.on_pose(ts_ns, s);
    if (in.observer_) {
      static const std::string none;
      in.observer_(ts_ns, s, in.recorder_.take_open() ? in.recorder_.session() : none);
    }
  });
}

void RecorderInbox::Poses::end_of_poses(const std::string& reason) {
  asio::post(in.io_, [&in = in, reason] {
    spdlog::info("camera: {}", reason);
    in.frames_ended_ = true;
    if (in.recorder_.take_open()) in.recorder_.stop_now("end-of-stream");
  });
}

void RecorderInbox::Buttons::push_event(const drivers::ButtonEvent& e) {
  asio::post(in.io_, [&in = in, e] {
    if (in.frames_ended_ || in.closed_) {
      spdlog::debug("button {} after the end of the camera stream: ignored", e.button);
      return;
    }
    in.recorder_.on_event(e);
  });
}

void RecorderInbox::Buttons::end_of_stream(const std::string& reason) {
  asio::post(in.io_, [&in = in, reason] {
    spdlog::info("buttons: {}", reason);
    in.events_ended_ = true;
  });
}

}  // namespace wandrec::daemon
