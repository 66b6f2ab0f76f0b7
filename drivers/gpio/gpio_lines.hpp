// SPDX-License-Identifier: MIT
#pragma once
// The one place that turns option fields into requested libgpiod 1.6 lines
// (chip lookup, offset or name, flags), shared by buttons and LED.
#include <gpiod.hpp>
#include <string>

#include "drivers/gpio/gpio_options.hpp"

namespace wandrec::drivers::gpio_detail {

// Opens `chip` (name, path, label or number) and finds the line by offset or
// name. Throws std::runtime_error "<who>: <chip> line <x>: <cause>".
gpiod::line find_gpio_line(const std::string& who, const std::string& chip, int line,
                           const std::string& line_name);

std::bitset<32> gpio_flags(bool active_low, GpioBias bias);

}  // namespace wandrec::drivers::gpio_detail
