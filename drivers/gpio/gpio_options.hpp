// SPDX-License-Identifier: MIT
#pragma once
// Options of the GPIO buttons and the status LED ([buttons.gpio] and [led] in
// the daemon's TOML, docs/config-drivers.md), their validation and TOML
// reading. No libgpiod here, so the daemon can parse a config on a machine
// built without WANDREC_WITH_GPIOD.
#include <string>
#include <vector>

namespace wandrec {
class TomlReader;
}

namespace wandrec::drivers {

enum class GpioBias { AsIs, Disable, PullUp, PullDown };

std::string to_string(GpioBias bias);
// "as-is" | "disable" | "pull-up" | "pull-down"; throws std::invalid_argument.
GpioBias gpio_bias_from_string(const std::string& name);

// One push button on one GPIO line.
struct GpioButtonOptions {
  std::string button;              // name reported in ButtonEvent: "record", "cancel", "mark"
  std::string chip = "gpiochip0";  // name, path (/dev/gpiochip0), label or number
  int line = -1;                   // line offset on the chip, or -1 and use line_name
  std::string line_name;           // line name (e.g. "GPIO17"), when line is -1
  bool active_low = true;          // button to ground with a pull-up: pressed = low
  GpioBias bias = GpioBias::PullUp;
  int debounce_ms = 5;  // contact must be stable this long

  // Throws std::invalid_argument naming the button and the field.
  void validate() const;
  // "record: gpiochip0 line 17 (active-low, pull-up, debounce 5 ms)"
  std::string describe() const;
};

// The status LED on one output line.
struct GpioLedOptions {
  std::string chip = "gpiochip0";
  int line = -1;
  std::string line_name;
  bool active_low = false;  // LED from the pin to ground through a resistor: lit = high

  void validate() const;
  std::string describe() const;
};

// [buttons.gpio]: shared defaults (chip, active_low, bias, debounce_ms) and
// one sub-table per button named record / cancel / mark, each with `line` or
// `line_name` and optional overrides. Unknown keys are errors. Calls
// r.finish(). Returns the buttons in the order record, cancel, mark.
std::vector<GpioButtonOptions> gpio_buttons_from_toml(TomlReader& r);
// [led]: chip, line or line_name, active_low. Calls r.finish().
GpioLedOptions gpio_led_from_toml(TomlReader& r);

}  // namespace wandrec::drivers
