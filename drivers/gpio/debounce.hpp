// SPDX-License-Identifier: MIT
#pragma once
// Debouncer: turns the raw edges of one mechanical contact (logical level
// after active-low inversion, with the kernel's event timestamps) into clean
// transitions. Pure: no clock, no fd; the caller passes event times and asks
// again at deadline() when no further edge came.
//
// Rule: a new level is accepted once it has been stable for `window_ns`
// (no edge for that long). The accepted transition carries the time of the
// first edge of the burst that led to it, so a press is stamped when the
// contact first closed, not when it stopped bouncing. A burst that ends at
// the level it started from produces nothing.
//
// Not thread-safe; GpioEventSource keeps one per line on its thread.
#include <cstdint>
#include <optional>

namespace wandrec::drivers {

class Debouncer {
 public:
  struct Transition {
    std::int64_t timestamp_ns;  // first edge of the burst
    bool level;                 // the new stable logical level (true = active)
  };

  Debouncer(std::int64_t window_ns, bool initial_level)
      : window_ns_(window_ns), stable_(initial_level), raw_(initial_level) {}

  // An edge to `level` at `t_ns` (events in time order). May first complete
  // a transition whose window ended before this edge.
  std::optional<Transition> on_edge(std::int64_t t_ns, bool level) {
    std::optional<Transition> done = settle(t_ns);
    if (!pending_) {
      if (level == raw_) return done;  // repeated edge of the same kind: nothing new
      burst_start_ = t_ns;
    }
    pending_ = true;
    raw_ = level;
    last_edge_ = t_ns;
    return done;
  }

  // No edge came until `now_ns`: completes the pending transition if its
  // window has passed.
  std::optional<Transition> on_time(std::int64_t now_ns) { return settle(now_ns); }

  // When on_time() should be called next (nullopt: nothing pending).
  std::optional<std::int64_t> deadline() const {
    if (!pending_) return std::nullopt;
    return last_edge_ + window_ns_;
  }

  bool level() const { return stable_; }

 private:
  std::optional<Transition> settle(std::int64_t now_ns) {
    if (!pending_ || now_ns - last_edge_ < window_ns_) return std::nullopt;
    pending_ = false;
    if (raw_ == stable_) return std::nullopt;  // bounced back: no change
    stable_ = raw_;
    return Transition{burst_start_, stable_};
  }

  std::int64_t window_ns_;
  bool stable_;
  bool raw_;
  bool pending_ = false;
  std::int64_t burst_start_ = 0;
  std::int64_t last_edge_ = 0;
};

}  // namespace wandrec::drivers
