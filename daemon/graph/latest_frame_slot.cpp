// SPDX-License-Identifier: MIT
#include "daemon/graph/latest_frame_slot.hpp"

#include <memory>
#include <vector>

namespace wandrec::daemon {
namespace {
// The frame with pixels it owns: itself when it has a keepalive, else a copy.
drivers::Frame held(const drivers::Frame& f) {
  if (f.keepalive) return f;
  auto copy = std::make_shared<std::vector<std::uint8_t>>(f.data.begin(), f.data.end());
  drivers::Frame h = f;
  h.data = *copy;
  h.keepalive = std::move(copy);
  return h;
}
}  // namespace

LatestFrameSlot::LatestFrameSlot(drivers::FrameSink& next, bool lossless)
    : next_(next), lossless_(lossless) {
  thread_ = std::thread([this] { run(); });
}

LatestFrameSlot::~LatestFrameSlot() {
  stop();
}

void LatestFrameSlot::stop() {
  {
    std::lock_guard lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

std::uint64_t LatestFrameSlot::skipped() const {
  std::lock_guard lock(mu_);
  return skipped_;
}

void LatestFrameSlot::push_frame(const drivers::Frame& frame) {
  drivers::Frame mine = held(frame);
  drivers::Frame overwritten;  // its buffer goes back to the source after the unlock
  std::unique_lock lock(mu_);
  if (lossless_) cv_.wait(lock, [&] { return !slot_ || stop_; });
  if (stop_) return;
  if (slot_) {
    ++skipped_;
    overwritten = std::move(*slot_);
  }
  slot_ = std::move(mine);
  const std::uint64_t n = ++submitted_;
  cv_.notify_all();
  if (lossless_) cv_.wait(lock, [&] { return completed_ >= n || stop_; });
}

void LatestFrameSlot::end_of_stream(const std::string& reason) {
  {
    std::lock_guard lock(mu_);
    end_reason_ = reason;
  }
  cv_.notify_all();
}

void LatestFrameSlot::run() {
  std::unique_lock lock(mu_);
  while (true) {
    cv_.wait(lock, [&] { return stop_ || slot_ || end_reason_; });
    if (stop_) return;
    if (!slot_) {  // the stream ended and its last frame went through
      const std::string reason = *end_reason_;
      end_reason_.reset();
      lock.unlock();
      next_.end_of_stream(reason);
      lock.lock();
      continue;
    }
    drivers::Frame frame = std::move(*slot_);
    slot_.reset();
    const std::uint64_t n = submitted_;
    cv_.notify_all();
    lock.unlock();
    next_.push_frame(frame);
    frame = {};  // let go of the buffer before waiting for the next one
    lock.lock();
    completed_ = n;
    cv_.notify_all();
  }
}

}  // namespace wandrec::daemon
