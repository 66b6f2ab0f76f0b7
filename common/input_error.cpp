// SPDX-License-Identifier: MIT
#include "common/input_error.hpp"

#include <utility>

namespace wandrec {
namespace {
std::string place(const std::string& file, std::size_t line, std::size_t column) {
  std::string p = file;
  if (line > 0) {
    if (!p.empty()) p += ':';
    p += std::to_string(line);
    if (column > 0) p += ':' + std::to_string(column);
  }
  return p;
}
std::string format(const std::string& file, std::size_t line, std::size_t column,
                   const std::string& message) {
  const std::string p = place(file, line, column);
  return p.empty() ? message : p + ": " + message;
}
}  // namespace

InputError::InputError(std::string file, std::size_t line, std::size_t column, std::string message)
    : std::runtime_error(format(file, line, column, message)),
      file_(std::move(file)),
      line_(line),
      column_(line > 0 ? column : 0),
      message_(std::move(message)) {}

InputError::InputError(std::string file, std::string message)
    : InputError(std::move(file), 0, 0, std::move(message)) {}

}  // namespace wandrec
