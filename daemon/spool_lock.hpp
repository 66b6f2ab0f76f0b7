// SPDX-License-Identifier: MIT
#pragma once
// One daemon per spool: an exclusive flock(2) on <spool>/wandrecd.lock,
// held for the daemon's lifetime (the kernel drops it when the process
// dies, so a crash never leaves a stale lock). The file holds the owner's
// pid for the error message.
//
// Also the spool checks start-up and `--check-config` share: the spool is
// (or can be made) a writable directory.
#include <filesystem>

namespace wandrec::daemon {

class SpoolLock {
 public:
  // Creates the spool directory if missing and takes the lock; throws
  // std::runtime_error naming the spool (and the holder's pid) when another
  // process holds it.
  explicit SpoolLock(const std::filesystem::path& spool);
  ~SpoolLock();
  SpoolLock(const SpoolLock&) = delete;
  SpoolLock& operator=(const SpoolLock&) = delete;

 private:
  int fd_ = -1;
};

// Throws std::runtime_error naming the spool when it is not a directory,
// is not writable, cannot be created, or another daemon holds its lock.
// Creates nothing.
void check_spool(const std::filesystem::path& spool);

}  // namespace wandrec::daemon
