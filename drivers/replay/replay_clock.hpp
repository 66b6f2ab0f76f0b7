// SPDX-License-Identifier: MIT
#pragma once
// The time base shared by a ReplayFrameSource and a ReplayEventSource.
//
// Both map a file time t (seconds) onto CLOCK_MONOTONIC as origin + t, with
// one origin fixed when the first of them starts, so frames and button events
// of one recording line up exactly as in the files.
//
// Pace::Realtime: each source sleeps until origin + t (like live hardware).
// Pace::Fast: no sleeping; instead the two streams are merged in time order:
// before the frame source pushes the frame at ts it waits until the event
// source has delivered every event with timestamp <= ts, and the event
// source waits until frames have reached an event's timestamp. A consumer
// that handles each frame before push_frame returns therefore sees frames
// and events in exactly the file's order, at any speed.
//
// Thread rules: all members are thread-safe; the frame thread and the event
// thread block in it; wake() releases waits so that stop() can join.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <limits>
#include <mutex>

namespace wandrec::drivers {

enum class ReplayPace { Realtime, Fast };

class ReplayClock {
 public:
  static constexpr std::int64_t kNever = std::numeric_limits<std::int64_t>::max();

  explicit ReplayClock(ReplayPace pace) : pace_(pace) {}
  ReplayPace pace() const { return pace_; }

  // CLOCK_MONOTONIC ns of file time 0; fixed by the first call.
  std::int64_t origin_ns();
  // origin + t, rounded to ns.
  std::int64_t to_ns(double t);
  // t in ns relative to the origin (the merge below works on these).
  static std::int64_t rel_ns(double t);
  // Realtime pace: sleeps until CLOCK_MONOTONIC reaches ts_ns, in steps of
  // at most 50 ms so that `stop` is honoured promptly.
  static void sleep_until(std::int64_t ts_ns, const std::atomic<bool>& stop);

  // --- fast-pace merge (no-ops at Realtime pace); times are rel_ns() ---
  // Called once at construction of each source taking part in the merge.
  void attach_frames();
  void attach_events(std::int64_t first_event_ns);  // kNever when there are none
  // Frame side: returns when every event with ts <= frame_ns was delivered,
  // or when `stop` is set.
  void frame_before(std::int64_t frame_ns, const std::atomic<bool>& stop);
  void frames_done();
  // Event side: returns when frames reached event_ns (or ended, or there are
  // no frames), or when `stop` is set.
  void event_wait(std::int64_t event_ns, const std::atomic<bool>& stop);
  // Event side: the next undelivered event (kNever when none are left).
  void event_next(std::int64_t next_event_ns);

  // Wakes every waiter (after a source set its stop flag).
  void wake();

 private:
  const ReplayPace pace_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool origin_set_ = false;
  std::int64_t origin_ = 0;
  bool frames_attached_ = false;
  bool frames_done_ = false;
  std::int64_t frames_at_ = std::numeric_limits<std::int64_t>::min();
  bool events_attached_ = false;
  std::int64_t next_event_ = kNever;
};

}  // namespace wandrec::drivers
