// SPDX-License-Identifier: MIT
#include "daemon/service_notify.hpp"

#include <sys/stat.h>
#include <systemd/sd-daemon.h>

#include <cstdio>
#include <cstdlib>

namespace wandrec::daemon {

ServiceNotify::ServiceNotify(asio::io_context& io) : timer_(io) {
  std::uint64_t usec = 0;
  if (sd_watchdog_enabled(0, &usec) > 0 && usec > 0) {
    interval_ = std::chrono::microseconds(usec / 2);
    arm();
  }
}

void ServiceNotify::arm() {
  timer_.expires_after(interval_);
  timer_.async_wait([this](const std::error_code& ec) {
    if (ec) return;
    sd_notify(0, "WATCHDOG=1");
    arm();
  });
}

void ServiceNotify::ready() {
  sd_notify(0, "READY=1");
}

void ServiceNotify::status(const std::string& line) {
  if (line == last_status_) return;
  last_status_ = line;
  sd_notify(0, ("STATUS=" + line).c_str());
}

void ServiceNotify::stopping() {
  timer_.cancel();
  sd_notify(0, "STOPPING=1");
}

bool stderr_is_journal() {
  const char* js = std::getenv("JOURNAL_STREAM");
  if (!js) return false;
  unsigned long long dev = 0, ino = 0;
  if (std::sscanf(js, "%llu:%llu", &dev, &ino) != 2) return false;
  struct stat st {};
  if (fstat(2, &st) != 0) return false;
  return static_cast<unsigned long long>(st.st_dev) == dev &&
         static_cast<unsigned long long>(st.st_ino) == ino;
}

}  // namespace wandrec::daemon
