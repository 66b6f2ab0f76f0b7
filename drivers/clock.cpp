// SPDX-License-Identifier: MIT
#include "drivers/clock.hpp"

#include <time.h>

namespace wandrec::drivers {

std::int64_t monotonic_ns() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace wandrec::drivers
