// SPDX-License-Identifier: MIT
#pragma once
// WandLinkEventSource: reads the wand-link protocol (wand_link.hpp) from a
// LinkPort on its own thread and reports button presses/releases to an
// EventSink, IMU orientations to an optional callback.
//
// Never fatal: garbage, partial lines and bad checksums are counted by the
// parser; a port that cannot be opened, or vanishes (EOF, hang-up, EIO,
// ENODEV), is closed and reopened with exponential backoff until stop(); a
// port that stays open but sends no valid line for `silence_ms` is counted
// as one silence (and logged) until a valid line arrives again. When the
// port vanishes while a button is held, a Release is reported for it so the
// recorder never waits for a release that cannot come.
//
// Threads: start() spawns the reader; sink and on_imu are called on it.
// stats() may be called from any thread. stop() joins the reader (after it
// returns no callback runs); the destructor calls stop() and closes the port.
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>

#include "drivers/event_source.hpp"
#include "drivers/serial/link_port.hpp"
#include "drivers/serial/wand_link.hpp"
#include "drivers/stop_signal.hpp"

namespace wandrec {
class TomlReader;
}

namespace wandrec::drivers {

// [serial] in the daemon's TOML (docs/config-drivers.md).
struct SerialOptions {
  std::string port = "/dev/serial0";  // path or /dev/serial/by-id/... link
  int baud = 115200;
  int silence_ms = 1500;     // no valid line for this long = silent (wand sends HB every 250 ms)
  int reopen_min_ms = 100;   // first reopen delay after the port vanished
  int reopen_max_ms = 5000;  // backoff doubles up to this
  // Not from TOML: receives IMU orientations on the reader thread.
  std::function<void(const ImuOrientation&)> on_imu;

  // Throws std::invalid_argument naming the field when a value is out of range.
  void validate() const;
};

// Reads the keys of a [serial] table into SerialOptions; unknown keys and
// bad values are InputErrors with file:line:col. Calls r.finish().
SerialOptions serial_options_from_toml(TomlReader& r);

struct WandLinkStats {
  WandLinkCounters parser;
  std::uint64_t heartbeats = 0;
  std::uint64_t imu_samples = 0;
  std::uint64_t button_events = 0;
  std::uint64_t silences = 0;       // times the port went silent
  std::uint64_t disconnects = 0;    // times an open port vanished
  std::uint64_t open_failures = 0;  // failed open() attempts
  bool connected = false;
  bool silent = false;
  std::string last_error;  // last port or protocol problem
};

class WandLinkEventSource final : public EventSource {
 public:
  WandLinkEventSource(std::unique_ptr<LinkPort> port, SerialOptions options);
  ~WandLinkEventSource() override;
  WandLinkEventSource(const WandLinkEventSource&) = delete;
  WandLinkEventSource& operator=(const WandLinkEventSource&) = delete;

  void start(EventSink& sink) override;
  void stop() override;
  std::string describe() const override;
  WandLinkStats stats() const;

 private:
  void run();
  void pump(int fd);  // returns when the port vanished or on stop
  void dispatch(std::vector<WandLinkMessage>& msgs);
  void release_held(std::int64_t now_ns);
  void set_error(std::string message);

  std::unique_ptr<LinkPort> port_;
  SerialOptions options_;
  EventSink* sink_ = nullptr;
  std::thread thread_;
  StopSignal stop_;
  WandLinkParser parser_;       // reader thread only
  std::set<std::string> held_;  // buttons pressed and not released (reader thread)
  mutable std::mutex mutex_;    // guards stats_
  WandLinkStats stats_;
};

// A WandLinkEventSource on an FdPort (ttys, ptys, FIFOs): what tests use.
std::unique_ptr<WandLinkEventSource> make_fd_wand_link_source(SerialOptions options);

}  // namespace wandrec::drivers
