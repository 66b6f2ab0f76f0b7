// SPDX-License-Identifier: MIT
#pragma once
// The clock of every Frame and ButtonEvent: CLOCK_MONOTONIC in nanoseconds.
#include <cstdint>

namespace wandrec::drivers {

std::int64_t monotonic_ns();

}  // namespace wandrec::drivers
