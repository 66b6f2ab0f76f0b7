// SPDX-License-Identifier: MIT
#pragma once
// TakeMachine: what button events mean for the take being recorded. Pure
// logic, no I/O and no clock of its own: events and samples carry their
// CLOCK_MONOTONIC timestamps, so replayed and live input behave the same.
//
//   record press, no take open     -> StartTake at the press time
//   record press, take open        -> the take ends at the press time; on
//                                     release (held < long_press) StopTake,
//                                     held >= long_press (release, or a later
//                                     sample/tick while still held) CancelTake
//                                     (one-button wands: hold to discard)
//   cancel press, take open        -> CancelTake
//   mark press, take open          -> MarkOpen / MarkClose alternately
//                                     (user-chosen smoothing sections)
//   anything else                  -> ignored (Action::None)
// With long_press_ns == 0 the record press stops at once (for sources that
// report no releases).
//
// The daemon's displayed state (idle/recording/processing/uploading) adds
// the background work to this: see recorder_state().
//
// Threads: one owner (the recorder's io_context thread).
#include <cstdint>
#include <string>
#include <vector>

#include "drivers/event_source.hpp"

namespace wandrec::daemon {

struct ButtonMap {
  std::string record = "record";
  std::string cancel = "cancel";
  std::string mark = "mark";
  std::int64_t long_press_ns = 800'000'000;
};

struct TakeAction {
  enum Kind { None, StartTake, StopTake, CancelTake, MarkOpen, MarkClose };
  Kind kind = None;
  std::int64_t ts_ns = 0;  // when it takes effect (a stop: the press time)
};

class TakeMachine {
 public:
  explicit TakeMachine(ButtonMap map = {}) : map_(std::move(map)) {}

  std::vector<TakeAction> on_event(const drivers::ButtonEvent& e);
  // Time passing (a sample's timestamp or a timer): resolves a held record
  // press into CancelTake once it was held for long_press_ns.
  std::vector<TakeAction> on_time(std::int64_t now_ns);
  // Ends an open take from outside (end of stream, shutdown, `wandrec stop`).
  std::vector<TakeAction> force_stop(std::int64_t ts_ns);
  // Starts a take from outside (`wandrec start`) when none is open.
  std::vector<TakeAction> force_start(std::int64_t ts_ns);

  bool take_open() const { return open_; }
  // A sample at ts belongs to the open take (after its start, before a
  // pending stop).
  bool accepts(std::int64_t ts_ns) const;
  bool section_open() const { return section_open_; }

 private:
  std::vector<TakeAction> finish(TakeAction::Kind kind, std::int64_t ts);

  ButtonMap map_;
  bool open_ = false;
  std::int64_t start_ns_ = 0;
  bool stop_pending_ = false;
  std::int64_t stop_press_ns_ = 0;
  bool section_open_ = false;
};

enum class RecorderState { Idle, Recording, Processing, Uploading };
const char* to_string(RecorderState s);
// The foreground state: recording while a take is open, else processing
// while a finished take is processed, else uploading while the outbox holds
// files, else idle.
RecorderState recorder_state(bool take_open, std::size_t processing, std::size_t uploading);

}  // namespace wandrec::daemon
