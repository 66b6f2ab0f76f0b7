// SPDX-License-Identifier: MIT
#pragma once
// Button events and the interface of every source of them (replayed file,
// GPIO lines, serial wand link). Sources report raw presses and releases of
// named buttons; what a press means (toggle, cancel, long press, section
// mark) is decided by the recorder, so all sources behave the same.
#include <cstdint>
#include <string>

namespace wandrec::drivers {

enum class ButtonAction { Press, Release };

struct ButtonEvent {
  std::int64_t timestamp_ns = 0;  // CLOCK_MONOTONIC, same clock as frames
  std::string button;             // "record", "cancel", "mark", ...
  ButtonAction action = ButtonAction::Press;
};

class EventSink {
 public:
  virtual ~EventSink() = default;
  virtual void push_event(const ButtonEvent& event) = 0;
  virtual void end_of_stream(const std::string& reason) { (void)reason; }
};

// Same two-phase lifetime as FrameSource: stop() joins, then destroy.
class EventSource {
 public:
  virtual ~EventSource() = default;
  virtual void start(EventSink& sink) = 0;
  virtual void stop() = 0;
  virtual std::string describe() const = 0;
};

}  // namespace wandrec::drivers
