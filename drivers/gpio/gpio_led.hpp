// SPDX-License-Identifier: MIT
#pragma once
// GpioLed: drives the status LED on one output line with the blink pattern
// of the recorder's state (led_pattern.hpp).
//
// The constructor requests the line as an output (throws std::runtime_error
// naming chip and line) and starts a small thread that toggles it; the
// pattern restarts when the state changes. set_state() may be called from
// any thread and returns at once. The destructor stops the thread, turns
// the LED off and releases the line.
#include <condition_variable>
#include <memory>
#include <mutex>
#include <thread>

#include "drivers/gpio/gpio_options.hpp"
#include "drivers/gpio/led_pattern.hpp"
#include "drivers/status_led.hpp"

namespace gpiod {
class line;
}

namespace wandrec::drivers {

class GpioLed final : public StatusLed {
 public:
  explicit GpioLed(GpioLedOptions options, LedState initial = LedState::Idle);
  ~GpioLed() override;
  GpioLed(const GpioLed&) = delete;
  GpioLed& operator=(const GpioLed&) = delete;

  void set_state(LedState state) override;
  LedState state() const;
  std::string describe() const override { return options_.describe(); }

 private:
  void run();

  GpioLedOptions options_;
  std::unique_ptr<gpiod::line> line_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  LedState state_;
  bool changed_ = false;
  bool stopping_ = false;
  std::thread thread_;
};

}  // namespace wandrec::drivers
