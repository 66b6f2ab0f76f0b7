// SPDX-License-Identifier: MIT
#pragma once
// What the status LED shows for the daemon's state: the foreground state's
// pattern, or the error pattern while the recorder reports an error (a
// journal that cannot be written, a take that cannot start). Pure.
#include "daemon/take_machine.hpp"
#include "drivers/gpio/led_pattern.hpp"

namespace wandrec::daemon {

drivers::LedState led_state(RecorderState state, bool recorder_error);

}  // namespace wandrec::daemon
