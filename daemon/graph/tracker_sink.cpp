// SPDX-License-Identifier: MIT
#include "daemon/graph/tracker_sink.hpp"

#include <stdexcept>

#include "drivers/clock.hpp"

namespace wandrec::daemon {

TrackerSink::TrackerSink(std::unique_ptr<tracker::CubeTracker> tracker, PoseSink& next)
    : tracker_(std::move(tracker)), next_(next) {}

void TrackerSink::stop() {
  std::lock_guard lock(mu_);
  stopped_ = true;
}

void TrackerSink::push_frame(const drivers::Frame& frame) {
  {
    std::lock_guard lock(mu_);
    if (stopped_) return;
  }
  std::optional<tracker::TrackedPose> pose;
  std::string error;
  try {
    if (frame.format != drivers::PixelFormat::Gray8) {
      throw std::invalid_argument("tracker got a " + drivers::to_string(frame.format) +
                                  " frame, not Gray8");
    }
    const tracker::GrayImage img{frame.data.data(), frame.width, frame.height, frame.stride};
    pose = tracker_->track(img, static_cast<double>(frame.timestamp_ns) * 1e-9);
    if (pose) next_.push_pose(frame.timestamp_ns, *pose);
  } catch (const std::exception& e) {
    error = e.what();
  }
  const std::int64_t done_ns = drivers::monotonic_ns();
  bool late = false;
  if (have_last_ && frame.sequence > last_sequence_ && frame.timestamp_ns > last_ts_) {
    const std::int64_t period = (frame.timestamp_ns - last_ts_) /
                                static_cast<std::int64_t>(frame.sequence - last_sequence_);
    late = done_ns > frame.timestamp_ns + period;
  }
  have_last_ = true;
  last_ts_ = frame.timestamp_ns;
  last_sequence_ = frame.sequence;
  std::lock_guard lock(mu_);
  ++stats_.frames;
  if (late) ++stats_.late;
  if (pose) ++stats_.tracked;
  if (!error.empty()) {
    ++stats_.bad_frames;
    stats_.last_error = error;
  }
}

void TrackerSink::end_of_stream(const std::string& reason) {
  next_.end_of_poses(reason);
}

TrackerStats TrackerSink::stats() const {
  std::lock_guard lock(mu_);
  return stats_;
}

}  // namespace wandrec::daemon
