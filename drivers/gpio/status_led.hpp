#pragma once
// StatusLed: the status light as the daemon sees it, one pattern per state
// (led_pattern.hpp). open_status_led() gives the LED on a GPIO output line
// (GpioLed); in a build without libgpiod it throws std::runtime_error
// saying so, so no caller needs to know how wandrec was built.
#include <memory>
#include <string>

#include "drivers/gpio/gpio_options.hpp"
#include "drivers/gpio/led_pattern.hpp"

namespace wandrec::drivers {

class StatusLed {
 public:
  virtual ~StatusLed() = default;
  // Any thread; returns at once.
  virtual void set_state(LedState state) = 0;
  virtual std::string describe() const = 0;
};

std::unique_ptr<StatusLed> open_status_led(const GpioLedOptions& options);

}  // namespace wandrec::drivers
