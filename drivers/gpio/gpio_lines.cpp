// SPDX-License-Identifier: MIT
#include "drivers/gpio/gpio_lines.hpp"

#include <stdexcept>
#include <system_error>

namespace wandrec::drivers::gpio_detail {

gpiod::line find_gpio_line(const std::string& who, const std::string& chip, int line,
                           const std::string& line_name) {
  const std::string what =
      who + ": " + chip + (line >= 0 ? " line " + std::to_string(line) : " line " + line_name);
  try {
    gpiod::chip c(chip, gpiod::chip::OPEN_LOOKUP);
    gpiod::line l = line >= 0 ? c.get_line(static_cast<unsigned>(line)) : c.find_line(line_name);
    if (!l) throw std::runtime_error("no such line on this chip");
    return l;
  } catch (const std::system_error& e) {
    throw std::runtime_error(what + ": " + e.what());
  } catch (const std::out_of_range& e) {
    throw std::runtime_error(what + ": " + e.what());
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(what + ": " + e.what());
  }
}

std::bitset<32> gpio_flags(bool active_low, GpioBias bias) {
  std::bitset<32> f;
  if (active_low) f |= gpiod::line_request::FLAG_ACTIVE_LOW;
  switch (bias) {
    case GpioBias::AsIs: break;
    case GpioBias::Disable: f |= gpiod::line_request::FLAG_BIAS_DISABLE; break;
    case GpioBias::PullUp: f |= gpiod::line_request::FLAG_BIAS_PULL_UP; break;
    case GpioBias::PullDown: f |= gpiod::line_request::FLAG_BIAS_PULL_DOWN; break;
  }
  return f;
}

}  // namespace wandrec::drivers::gpio_detail
