// SPDX-License-Identifier: MIT
#include "drivers/gpio/gpio_options.hpp"

#include <stdexcept>

#include "common/toml_reader.hpp"

namespace wandrec::drivers {
namespace {

std::string line_text(const std::string& chip, int line, const std::string& line_name) {
  return chip + (line >= 0 ? " line " + std::to_string(line) : " line \"" + line_name + "\"");
}

void check_line(const std::string& who, int line, const std::string& line_name,
                const std::string& chip) {
  if (chip.empty()) throw std::invalid_argument(who + ".chip: must not be empty");
  if (line < -1) throw std::invalid_argument(who + ".line: must be >= 0");
  if ((line >= 0) == !line_name.empty()) {
    throw std::invalid_argument(who + ": give exactly one of line (offset) or line_name");
  }
}

// Reads line/line_name of one table; exactly one must be there.
void read_line(TomlReader& r, int& line, std::string& line_name) {
  if (r.has("line") && r.has("line_name")) r.fail("line", "give line or line_name, not both");
  line = r.get("line", line);
  if (r.has("line") && line < 0) r.fail("line", "must be >= 0 (got " + std::to_string(line) + ")");
  line_name = r.get("line_name", line_name);
  if (r.has("line_name") && line_name.empty()) r.fail("line_name", "must not be empty");
}

GpioBias read_bias(TomlReader& r, GpioBias fallback) {
  auto s = r.get_string("bias");
  if (!s) return fallback;
  try {
    return gpio_bias_from_string(*s);
  } catch (const std::invalid_argument& e) {
    r.fail("bias", e.what());
  }
}

}  // namespace

std::string to_string(GpioBias bias) {
  switch (bias) {
    case GpioBias::AsIs: return "as-is";
    case GpioBias::Disable: return "disable";
    case GpioBias::PullUp: return "pull-up";
    case GpioBias::PullDown: return "pull-down";
  }
  return "as-is";
}

GpioBias gpio_bias_from_string(const std::string& name) {
  for (GpioBias b : {GpioBias::AsIs, GpioBias::Disable, GpioBias::PullUp, GpioBias::PullDown}) {
    if (name == to_string(b)) return b;
  }
  throw std::invalid_argument("unknown bias '" + name + "' (as-is, disable, pull-up, pull-down)");
}

void GpioButtonOptions::validate() const {
  if (button.empty()) throw std::invalid_argument("gpio button: name must not be empty");
  check_line("buttons.gpio." + button, line, line_name, chip);
  if (debounce_ms < 0 || debounce_ms > 1000) {
    throw std::invalid_argument("buttons.gpio." + button + ".debounce_ms: must be 0..1000");
  }
}

std::string GpioButtonOptions::describe() const {
  return button + ": " + line_text(chip, line, line_name) + " (" +
         (active_low ? "active-low" : "active-high") + ", " + to_string(bias) + ", debounce " +
         std::to_string(debounce_ms) + " ms)";
}

void GpioLedOptions::validate() const {
  check_line("led", line, line_name, chip);
}

std::string GpioLedOptions::describe() const {
  return "LED " + line_text(chip, line, line_name) + (active_low ? " (active-low)" : "");
}

std::vector<GpioButtonOptions> gpio_buttons_from_toml(TomlReader& r) {
  GpioButtonOptions defaults;
  defaults.chip = r.get("chip", defaults.chip);
  if (defaults.chip.empty()) r.fail("chip", "must not be empty");
  defaults.active_low = r.get("active_low", defaults.active_low);
  defaults.bias = read_bias(r, defaults.bias);
  defaults.debounce_ms = r.get("debounce_ms", defaults.debounce_ms);
  if (defaults.debounce_ms < 0 || defaults.debounce_ms > 1000) {
    r.fail("debounce_ms", "must be 0..1000 (got " + std::to_string(defaults.debounce_ms) + ")");
  }
  std::vector<GpioButtonOptions> out;
  for (const char* name : {"record", "cancel", "mark"}) {
    auto t = r.table(name);
    if (!t) continue;
    GpioButtonOptions b = defaults;
    b.button = name;
    b.chip = t->get("chip", b.chip);
    if (b.chip.empty()) t->fail("chip", "must not be empty");
    read_line(*t, b.line, b.line_name);
    if (b.line < 0 && b.line_name.empty()) t->fail("", "needs line (offset) or line_name");
    b.active_low = t->get("active_low", b.active_low);
    b.bias = read_bias(*t, b.bias);
    b.debounce_ms = t->get("debounce_ms", b.debounce_ms);
    if (b.debounce_ms < 0 || b.debounce_ms > 1000) t->fail("debounce_ms", "must be 0..1000");
    t->finish();
    out.push_back(std::move(b));
  }
  r.finish();
  return out;
}

GpioLedOptions gpio_led_from_toml(TomlReader& r) {
  GpioLedOptions o;
  o.chip = r.get("chip", o.chip);
  if (o.chip.empty()) r.fail("chip", "must not be empty");
  read_line(r, o.line, o.line_name);
  if (o.line < 0 && o.line_name.empty()) r.fail("", "needs line (offset) or line_name");
  o.active_low = r.get("active_low", o.active_low);
  r.finish();
  return o;
}

}  // namespace wandrec::drivers
