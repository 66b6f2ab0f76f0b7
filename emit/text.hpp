// SPDX-License-Identifier: MIT
#pragma once
// Internal helpers shared by the emitters: number and string literals.
// Every number goes through format_double (shortest round-trip text).
#include <Eigen/Core>
#include <string>
#include <string_view>

#include "common/number_format.hpp"

namespace wandrec::emit::detail {

inline std::string num(double v) {
  return format_double(v);
}

// A Lua float literal: format_double's text, with ".0" added when it would
// otherwise read as a Lua 5.4 integer (integer arithmetic wraps).
std::string lua_num(double v);

// A JSON string literal (invalid UTF-8 replaced by U+FFFD).
std::string json_string(std::string_view s);

// A double-quoted literal for mrs, Lua and JavaScript source: only '"' and
// '\\' are escaped, so the text must hold no control characters
// (validate_input guarantees that for the names and the source text).
std::string quoted(std::string_view s);

// "a, b, c" of the vector's coordinates.
std::string join3(const Eigen::Vector3d& v, std::string (*fmt)(double) = &num);

}  // namespace wandrec::emit::detail
