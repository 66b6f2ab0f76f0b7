// SPDX-License-Identifier: MIT
#pragma once
// The GPIO back ends (libgpiod): buttons.source = "gpio" with one line per
// button in [buttons.gpio], and the status LED on one output line in [led].
// Without WANDREC_WITH_GPIOD the options still parse but neither has a
// factory.
#include "drivers/backend.hpp"

namespace wandrec::drivers {

ButtonBackend gpio_button_backend();
StatusLedBackend gpio_led_backend();

}  // namespace wandrec::drivers
