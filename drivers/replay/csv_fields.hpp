// SPDX-License-Identifier: MIT
#pragma once
// Tiny reader for the replay CSV files (frames.csv, events.csv): one row per
// line, comma-separated, no quoting. Every field keeps its 1-based column so
// that errors can name file:line:column. Not a general CSV parser.
#include <cstddef>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace wandrec::drivers {

// Bad replay input; the message starts with "file:line:column: ".
class ReplayError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct CsvField {
  std::string text;
  std::size_t column = 1;  // 1-based column of the field's first character
};

struct CsvRow {
  std::size_t line = 0;  // 1-based
  std::vector<CsvField> fields;
};

// Reads `path`: skips blank lines and lines starting with '#', strips a
// trailing '\r'. Throws ReplayError when the file cannot be read.
std::vector<CsvRow> read_csv_rows(const std::filesystem::path& path);

// "path:line:column: message"
[[noreturn]] void csv_fail(const std::filesystem::path& path, std::size_t line, std::size_t column,
                           const std::string& message);

// A finite double filling the whole field, or a ReplayError at the field.
double csv_double(const std::filesystem::path& path, const CsvRow& row, const CsvField& f,
                  std::string_view what);

// Checks that the first row is exactly `names` (a header) and that every
// other row has names.size() fields.
void csv_expect_header(const std::filesystem::path& path, const std::vector<CsvRow>& rows,
                       const std::vector<std::string_view>& names);

}  // namespace wandrec::drivers
