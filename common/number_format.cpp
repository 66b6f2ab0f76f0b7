// SPDX-License-Identifier: MIT
#include "common/number_format.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <stdexcept>

namespace wandrec {

std::string format_double(double v) {
  if (!std::isfinite(v)) throw std::domain_error("format_double: value is not finite");
  if (v == 0.0) v = 0.0;  // no "-0"
  std::array<char, 32> buf{};
  auto [end, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  if (ec != std::errc()) throw std::runtime_error("format_double: to_chars failed");
  return std::string(buf.data(), end);
}

}  // namespace wandrec
