// SPDX-License-Identifier: MIT
#include "emit/text.hpp"

#include <nlohmann/json.hpp>

namespace wandrec::emit::detail {

std::string lua_num(double v) {
  std::string s = format_double(v);
  if (s.find_first_not_of("-0123456789") == std::string::npos) s += ".0";
  return s;
}

std::string json_string(std::string_view s) {
  return nlohmann::json(std::string(s))
      .dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::string quoted(std::string_view s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  out += '"';
  return out;
}

std::string join3(const Eigen::Vector3d& v, std::string (*fmt)(double)) {
  return fmt(v.x()) + ", " + fmt(v.y()) + ", " + fmt(v.z());
}

}  // namespace wandrec::emit::detail
