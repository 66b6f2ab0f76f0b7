// SPDX-License-Identifier: MIT
#pragma once
// InputError: the one exception for bad input files and texts (CSV, TOML,
// .mrs scripts). It names the place: what() is
//   "file:line:column: message"   (line and column 1-based),
//   "file:line: message"          when the column is unknown (0),
//   "file: message"               when the line is unknown too (0),
// and the parts are kept for callers that point at the place themselves.
#include <cstddef>
#include <stdexcept>
#include <string>

namespace wandrec {

class InputError : public std::runtime_error {
 public:
  InputError(std::string file, std::size_t line, std::size_t column, std::string message);
  // A failure of the whole file (cannot open, read error).
  InputError(std::string file, std::string message);

  const std::string& file() const { return file_; }
  std::size_t line() const { return line_; }      // 0 = unknown
  std::size_t column() const { return column_; }  // 0 = unknown
  const std::string& message() const { return message_; }

 private:
  std::string file_;
  std::size_t line_;
  std::size_t column_;
  std::string message_;
};

}  // namespace wandrec
