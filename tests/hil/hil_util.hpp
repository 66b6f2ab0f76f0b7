// SPDX-License-Identifier: MIT
#pragma once
// Small helpers shared by the HIL probes (programs that run inside the QEMU
// guest, see docs/hil.md): settings from the environment the group script
// exports, the guest's monotonic clock, files in the shared results dir,
// and a thread-safe EventSink that test threads can wait on.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "drivers/event_source.hpp"
#include "drivers/frame.hpp"

namespace wandrec::hil {

// The value of an environment variable the group script sets, or nullopt.
std::optional<std::string> env(const char* name);
// CLOCK_MONOTONIC in nanoseconds (the clock frames and events use).
std::int64_t now_ns();
// The results dir shared with the host (WANDREC_HIL_RESULTS); "" if unset.
std::string results_dir();
// Creates (or truncates) `name` in the results dir: a signal to the host side.
void touch_result(const std::string& name);
bool result_exists(const std::string& name);
std::string read_file(const std::string& path);
// Writes `value` to a sysfs attribute; throws std::runtime_error on failure.
void write_sysfs(const std::string& path, const std::string& value);
// Polls `ready` every 5 ms until it returns true or `timeout` passes.
bool wait_until(const std::function<bool()>& ready, std::chrono::milliseconds timeout);

// Collects button events from any EventSource, on the source's thread.
class EventCollector final : public drivers::EventSink {
 public:
  void push_event(const drivers::ButtonEvent& event) override;
  void end_of_stream(const std::string& reason) override;
  std::vector<drivers::ButtonEvent> events() const;
  // Waits until at least `n` events arrived; false on timeout.
  bool wait_for(std::size_t n, std::chrono::milliseconds timeout) const;
  // Waits until an event for `button` with `action` arrived; false on timeout.
  bool wait_for(const std::string& button, drivers::ButtonAction action,
                std::chrono::milliseconds timeout) const;

 private:
  mutable std::mutex mutex_;
  mutable std::condition_variable cv_;
  std::vector<drivers::ButtonEvent> events_;
  std::string end_reason_;
};

// A frame as FrameCollector keeps it: the luma copied row by row (width
// bytes a row, no padding) when the data covers the frame (size_ok).
struct CapturedFrame {
  int width = 0, height = 0, stride = 0;
  drivers::PixelFormat format{};
  std::int64_t timestamp_ns = 0;
  std::uint64_t sequence = 0;
  std::vector<std::uint8_t> luma;
  bool size_ok = false;  // data covers height rows of stride
};

// Collects frames from any FrameSource, on the source's thread.
class FrameCollector final : public drivers::FrameSink {
 public:
  // Every `slow_every`-th frame the sink blocks for `slow` (0: never): the
  // driver runs out of buffers and has to drop.
  explicit FrameCollector(int slow_every = 0, std::chrono::milliseconds slow = {})
      : slow_every_(slow_every), slow_(slow) {}
  void push_frame(const drivers::Frame& f) override;
  // Waits until at least `n` frames arrived; false on timeout.
  bool wait_for(std::size_t n, std::chrono::milliseconds timeout);
  std::vector<CapturedFrame> take();

 private:
  int slow_every_;
  std::chrono::milliseconds slow_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<CapturedFrame> frames_;
};

}  // namespace wandrec::hil
