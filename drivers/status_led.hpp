// SPDX-License-Identifier: MIT
#pragma once
// StatusLed: the recorder's state shown on one LED, whatever drives it. The
// daemon maps its state to a LedState and calls set_state(); the back end
// ([led] in the config, drivers/registry.hpp make_status_led()) blinks it.
// set_state() may be called from any thread and returns at once.
#include <string>

namespace wandrec::drivers {

enum class LedState { Idle, Recording, Processing, Uploading, Error };

class StatusLed {
 public:
  virtual ~StatusLed() = default;
  virtual void set_state(LedState state) = 0;
  virtual std::string describe() const = 0;
};

}  // namespace wandrec::drivers
