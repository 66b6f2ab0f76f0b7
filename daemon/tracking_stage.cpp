#include "daemon/tracking_stage.hpp"

namespace wandrec::daemon {

TrackingStage::TrackingStage(std::unique_ptr<tracker::CubeTracker> tracker, bool lossless,
                             PoseFn on_pose, EndFn on_end)
    : tracker_(std::move(tracker)),
      lossless_(lossless),
      on_pose_(std::move(on_pose)),
      on_end_(std::move(on_end)) {
  thread_ = std::thread([this] { run(); });
}

TrackingStage::~TrackingStage() {
  stop();
}

void TrackingStage::stop() {
  {
    std::lock_guard lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

TrackingStats TrackingStage::stats() const {
  std::lock_guard lock(mu_);
  return stats_;
}

void TrackingStage::push_frame(const drivers::Frame& frame) {
  std::unique_lock lock(mu_);
  if (stop_) return;
  ++stats_.frames;
  if (lossless_) cv_.wait(lock, [&] { return !slot_full_ || stop_; });
  if (stop_) return;
  try {
    to_gray(frame, slot_);
  } catch (const std::exception& e) {
    ++stats_.bad_frames;
    stats_.last_error = e.what();
    return;
  }
  if (slot_full_) ++stats_.skipped;
  slot_full_ = true;
  slot_ts_ = frame.timestamp_ns;
  const std::uint64_t mine = ++submitted_;
  cv_.notify_all();
  if (lossless_) cv_.wait(lock, [&] { return completed_ >= mine || stop_; });
}

void TrackingStage::end_of_stream(const std::string& reason) {
  std::unique_lock lock(mu_);
  end_ = true;
  end_reason_ = reason;
  cv_.notify_all();
}

void TrackingStage::run() {
  GrayBuffer work;
  std::unique_lock lock(mu_);
  while (true) {
    cv_.wait(lock, [&] { return stop_ || slot_full_ || end_; });
    if (stop_) return;
    if (!slot_full_) {  // end of stream and nothing left
      end_ = false;
      const std::string reason = end_reason_;
      lock.unlock();
      on_end_(reason);
      lock.lock();
      continue;
    }
    std::swap(work, slot_);
    const std::int64_t ts = slot_ts_;
    const std::uint64_t n = submitted_;
    slot_full_ = false;
    cv_.notify_all();
    lock.unlock();
    std::optional<tracker::TrackedPose> pose;
    std::string error;
    try {
      const tracker::GrayImage img{work.pixels.data(), work.width, work.height, work.width};
      pose = tracker_->track(img, static_cast<double>(ts) * 1e-9);
      if (pose) on_pose_(ts, *pose);
    } catch (const std::exception& e) {
      error = e.what();
    }
    lock.lock();
    if (pose) ++stats_.tracked;
    if (!error.empty()) {
      ++stats_.bad_frames;
      stats_.last_error = error;
    }
    completed_ = n;
    cv_.notify_all();
  }
}

}  // namespace wandrec::daemon
