// SPDX-License-Identifier: MIT
#include "drivers/gpio/gpio_backend.hpp"

#include "drivers/gpio/gpio_options.hpp"
#ifdef WANDREC_HAVE_GPIOD
#include "drivers/gpio/gpio_buttons.hpp"
#include "drivers/gpio/gpio_led.hpp"
#endif

namespace wandrec::drivers {

using GpioButtons = std::vector<GpioButtonOptions>;

ButtonBackend gpio_button_backend() {
  std::function<std::unique_ptr<EventSource>(const GpioButtons&, SourceContext&)> make;
#ifdef WANDREC_HAVE_GPIOD
  make = [](const GpioButtons& o, SourceContext&) -> std::unique_ptr<EventSource> {
    return std::make_unique<GpioEventSource>(o);
  };
#endif
  return typed_backend<EventSource, GpioButtons>(
      "gpio", "buttons.gpio",
      [](TomlReader& r, const OptionContext&) { return gpio_buttons_from_toml(r); }, make,
      [](const GpioButtons& o) { return std::to_string(o.size()) + " lines"; });
}

StatusLedBackend gpio_led_backend() {
  std::function<std::unique_ptr<StatusLed>(const GpioLedOptions&, SourceContext&)> make;
#ifdef WANDREC_HAVE_GPIOD
  make = [](const GpioLedOptions& o, SourceContext&) -> std::unique_ptr<StatusLed> {
    return std::make_unique<GpioLed>(o);
  };
#endif
  return typed_backend<StatusLed, GpioLedOptions>(
      "gpio", "led", [](TomlReader& r, const OptionContext&) { return gpio_led_from_toml(r); },
      make, [](const GpioLedOptions& o) { return o.describe(); });
}

}  // namespace wandrec::drivers
