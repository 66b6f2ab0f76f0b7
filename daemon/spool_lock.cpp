// SPDX-License-Identifier: MIT
#include "daemon/spool_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>

namespace wandrec::daemon {
namespace fs = std::filesystem;

namespace {
constexpr const char* kLockName = "wandrecd.lock";

std::string where(const fs::path& spool) {
  return "daemon.spool_dir " + spool.string();
}

std::string holder(int fd) {
  char buf[32] = {};
  const ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
  const long pid = n > 0 ? std::strtol(buf, nullptr, 10) : 0;
  return pid > 0 ? " (pid " + std::to_string(pid) + ")" : "";
}

// Locks `fd` without waiting; throws naming the holder when it is taken.
void lock_or_throw(int fd, const fs::path& spool) {
  if (::flock(fd, LOCK_EX | LOCK_NB) == 0) return;
  const int err = errno;
  const std::string who = holder(fd);
  ::close(fd);
  if (err == EWOULDBLOCK) {
    throw std::runtime_error(where(spool) + ": in use by another wandrecd" + who);
  }
  throw std::runtime_error(where(spool) + ": cannot lock: " + std::strerror(err));
}
}  // namespace

SpoolLock::SpoolLock(const fs::path& spool) {
  check_spool(spool);
  std::error_code ec;
  fs::create_directories(spool, ec);
  if (ec) throw std::runtime_error(where(spool) + ": cannot create: " + ec.message());
  const fs::path file = spool / kLockName;
  fd_ = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0640);
  if (fd_ < 0) throw std::runtime_error(file.string() + ": " + std::strerror(errno));
  lock_or_throw(fd_, spool);
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, pid.data(), pid.size(), 0) < 0) {
    // The lock holds without the pid; only the message loses it.
  }
}

SpoolLock::~SpoolLock() {
  if (fd_ >= 0) ::close(fd_);
}

void check_spool(const fs::path& spool) {
  std::error_code ec;
  const fs::file_status st = fs::status(spool, ec);
  if (fs::exists(st)) {
    if (!fs::is_directory(st)) throw std::runtime_error(where(spool) + ": not a directory");
    if (::access(spool.c_str(), W_OK | X_OK) != 0) {
      throw std::runtime_error(where(spool) + ": not writable: " + std::strerror(errno));
    }
    for (const char* sub : {"sessions", "outbox"}) {
      const fs::path p = spool / sub;
      if (fs::exists(p, ec) && !fs::is_directory(p, ec)) {
        throw std::runtime_error(where(spool) + ": " + sub + " is not a directory");
      }
    }
    const int fd = ::open((spool / kLockName).c_str(), O_RDWR | O_CLOEXEC | O_NOFOLLOW);
    if (fd >= 0) {
      lock_or_throw(fd, spool);
      ::close(fd);
    }
    return;
  }
  // Missing: the nearest existing ancestor must let it be created.
  fs::path up = spool.parent_path();
  while (!up.empty() && !fs::exists(up, ec)) up = up.parent_path();
  if (up.empty()) up = ".";
  if (!fs::is_directory(up, ec)) {
    throw std::runtime_error(where(spool) + ": cannot be created: " + up.string() +
                             " is not a directory");
  }
  if (::access(up.c_str(), W_OK | X_OK) != 0) {
    throw std::runtime_error(where(spool) + ": cannot be created in " + up.string() + ": " +
                             std::strerror(errno));
  }
}

}  // namespace wandrec::daemon
