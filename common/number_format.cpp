// SPDX-License-Identifier: MIT
#include "common/number_format.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <limits>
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

std::optional<std::int64_t> parse_seconds_ns(std::string_view text) {
  std::size_t i = 0;
  const bool negative = i < text.size() && text[i] == '-';
  if (i < text.size() && (text[i] == '-' || text[i] == '+')) ++i;
  // Up to 19 significant digits into `mantissa`, with its power of ten.
  std::uint64_t mantissa = 0;
  int digits = 0, exp10 = 0;
  bool any = false, point = false;
  for (; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '.' && !point) {
      point = true;
      continue;
    }
    if (c < '0' || c > '9') break;
    any = true;
    if (digits < 19) {
      if (mantissa != 0 || c != '0') ++digits;
      mantissa = mantissa * 10 + static_cast<std::uint64_t>(c - '0');
      if (point) --exp10;
    } else if (!point) {
      ++exp10;  // a digit past the 19th only scales (the value is out of range anyway)
    }
  }
  if (!any) return std::nullopt;
  if (i < text.size() && (text[i] == 'e' || text[i] == 'E')) {
    ++i;
    const bool eneg = i < text.size() && text[i] == '-';
    if (i < text.size() && (text[i] == '-' || text[i] == '+')) ++i;
    int e = 0;
    bool edigits = false;
    for (; i < text.size() && text[i] >= '0' && text[i] <= '9'; ++i) {
      edigits = true;
      if (e < 10000) e = e * 10 + (text[i] - '0');
    }
    if (!edigits) return std::nullopt;
    exp10 += eneg ? -e : e;
  }
  if (i != text.size()) return std::nullopt;
  // ns = mantissa * 10^(exp10 + 9), rounded.
  constexpr auto kLimit = static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
  std::uint64_t ns = mantissa;
  int shift = exp10 + 9;
  if (mantissa == 0 || shift < -19) {
    ns = 0;  // zero, or below 0.1 ns
  } else if (shift >= 0) {
    for (; shift > 0; --shift) {
      if (ns > kLimit / 10) return std::nullopt;
      ns *= 10;
    }
  } else {
    std::uint64_t div = 1;
    for (; shift < 0; ++shift) div *= 10;
    const std::uint64_t rem = ns % div;
    ns /= div;
    if (rem >= div - rem) ++ns;
  }
  if (ns > kLimit) return std::nullopt;
  const auto v = static_cast<std::int64_t>(ns);
  return negative ? -v : v;
}

std::string describe_double(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return format_double(v);
}

}  // namespace wandrec
