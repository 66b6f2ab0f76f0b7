// SPDX-License-Identifier: MIT
#pragma once
// WorkProgress: the one-line progress of the take being processed and of
// the file being uploaded, written by the worker and uploader threads and
// read for the status reply. Thread-safe.
#include <mutex>
#include <string>

namespace wandrec::daemon {

class WorkProgress {
 public:
  struct Lines {
    std::string processing;  // "<session> <step>/<steps> <what>", "" when idle
    std::string upload;      // "<session>/<file> <sent>/<total> bytes (<pct>%)"
  };
  void set_processing(std::string line) {
    std::lock_guard lock(mu_);
    lines_.processing = std::move(line);
  }
  void set_upload(std::string line) {
    std::lock_guard lock(mu_);
    lines_.upload = std::move(line);
  }
  Lines lines() const {
    std::lock_guard lock(mu_);
    return lines_;
  }

 private:
  mutable std::mutex mu_;
  Lines lines_;
};

}  // namespace wandrec::daemon
