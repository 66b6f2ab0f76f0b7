// SPDX-License-Identifier: MIT
#pragma once
// How stop() ends a capture/reader thread that blocks in poll(): the thread
// polls fd() beside its device (readable once a stop is requested), checks
// requested() and sleeps its retry backoffs with sleep(); stop() calls
// request(), joins, then reset() for a later start(). Owns an eventfd.
#include <atomic>

namespace wandrec::drivers {

class StopSignal {
 public:
  StopSignal();  // throws std::runtime_error when no eventfd can be made
  ~StopSignal();
  StopSignal(const StopSignal&) = delete;
  StopSignal& operator=(const StopSignal&) = delete;

  int fd() const { return fd_; }
  void request();
  bool requested() const { return requested_; }
  // Waits `ms` or until a stop is requested; false when one was.
  bool sleep(int ms);
  void reset();

 private:
  int fd_;
  std::atomic<bool> requested_{false};
};

}  // namespace wandrec::drivers
