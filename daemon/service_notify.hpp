// SPDX-License-Identifier: MIT
#pragma once
// systemd integration through libsystemd's sd_notify: READY=1 once the
// daemon serves, STATUS=<line> whenever the recorder state changes, and
// WATCHDOG=1 pings at half of WATCHDOG_USEC (sd_watchdog_enabled) from a
// timer on the recorder's io_context, so a wedged recorder thread stops the
// pings and systemd restarts the service. Without NOTIFY_SOCKET every call
// is a cheap no-op. Threads: use from the io_context thread.
#include <asio/io_context.hpp>
#include <asio/steady_timer.hpp>
#include <chrono>
#include <string>

namespace wandrec::daemon {

class ServiceNotify {
 public:
  explicit ServiceNotify(asio::io_context& io);
  void ready();
  void status(const std::string& line);  // sent only when it changed
  void stopping();
  bool watchdog_enabled() const { return interval_.count() > 0; }
  std::chrono::microseconds watchdog_interval() const { return interval_; }

 private:
  void arm();
  asio::steady_timer timer_;
  std::chrono::microseconds interval_{0};
  std::string last_status_;
};

// True when stderr is connected to the journal ($JOURNAL_STREAM names it).
bool stderr_is_journal();

}  // namespace wandrec::daemon
