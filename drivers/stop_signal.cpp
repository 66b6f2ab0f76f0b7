// SPDX-License-Identifier: MIT
#include "drivers/stop_signal.hpp"

#include <poll.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>

namespace wandrec::drivers {

StopSignal::StopSignal() : fd_(::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK)) {
  if (fd_ < 0) throw std::runtime_error(std::string("eventfd: ") + std::strerror(errno));
}

StopSignal::~StopSignal() {
  ::close(fd_);
}

void StopSignal::request() {
  requested_ = true;
  const std::uint64_t one = 1;
  [[maybe_unused]] auto n = ::write(fd_, &one, sizeof one);
}

bool StopSignal::sleep(int ms) {
  pollfd p{fd_, POLLIN, 0};
  ::poll(&p, 1, ms);
  return !requested_;
}

void StopSignal::reset() {
  std::uint64_t count = 0;
  [[maybe_unused]] auto n = ::read(fd_, &count, sizeof count);
  requested_ = false;
}

}  // namespace wandrec::drivers
