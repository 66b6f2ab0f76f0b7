// SPDX-License-Identifier: MIT
#include "drivers/replay/replay_clock.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>

#include "drivers/clock.hpp"

namespace wandrec::drivers {

std::int64_t ReplayClock::origin_ns() {
  std::lock_guard lock(mu_);
  if (!origin_set_) {
    origin_ = monotonic_ns();
    origin_set_ = true;
  }
  return origin_;
}

void ReplayClock::sleep_until(std::int64_t ts_ns, const std::atomic<bool>& stop) {
  for (std::int64_t now = monotonic_ns(); !stop && now < ts_ns; now = monotonic_ns()) {
    std::this_thread::sleep_for(
        std::chrono::nanoseconds(std::min<std::int64_t>(ts_ns - now, 50'000'000)));
  }
}

std::int64_t ReplayClock::rel_ns(double t) {
  return static_cast<std::int64_t>(std::llround(t * 1e9));
}

std::int64_t ReplayClock::to_ns(double t) {
  return origin_ns() + rel_ns(t);
}

void ReplayClock::attach_frames() {
  std::lock_guard lock(mu_);
  frames_attached_ = true;
}

void ReplayClock::attach_events(std::int64_t first_event_ns) {
  std::lock_guard lock(mu_);
  events_attached_ = true;
  next_event_ = first_event_ns;
}

void ReplayClock::frame_before(std::int64_t frame_ns, const std::atomic<bool>& stop) {
  if (pace_ != ReplayPace::Fast) return;
  std::unique_lock lock(mu_);
  frames_at_ = frame_ns;
  cv_.notify_all();
  cv_.wait(lock, [&] { return !events_attached_ || next_event_ > frame_ns || stop.load(); });
}

void ReplayClock::frames_done() {
  std::lock_guard lock(mu_);
  frames_done_ = true;
  cv_.notify_all();
}

void ReplayClock::event_wait(std::int64_t event_ns, const std::atomic<bool>& stop) {
  if (pace_ != ReplayPace::Fast) return;
  std::unique_lock lock(mu_);
  cv_.wait(lock, [&] {
    return !frames_attached_ || frames_done_ || frames_at_ >= event_ns || stop.load();
  });
}

void ReplayClock::event_next(std::int64_t next_event_ns) {
  std::lock_guard lock(mu_);
  next_event_ = next_event_ns;
  cv_.notify_all();
}

void ReplayClock::wake() {
  std::lock_guard lock(mu_);
  cv_.notify_all();
}

}  // namespace wandrec::drivers
