// SPDX-License-Identifier: MIT
#pragma once
// CsvTable: the one reader of the project's CSV files (sample CSV,
// frames.csv, events.csv; docs/formats.md, "CSV files"). The rules:
//  - one record a line, fields separated by ',', no quoting;
//  - '\n' or "\r\n" line ends; a UTF-8 byte-order mark at the start is skipped;
//  - blank lines and lines whose first non-blank character is '#' are skipped;
//  - spaces and tabs around a field are not part of it;
//  - the first other line is the header: it names the columns, each once;
//  - every data row has as many fields as the header;
//  - a line is at most kMaxLineBytes bytes (without its line end).
// Every failure is an InputError "file:line:column: message", the column
// being the 1-based byte position of the offending field; a field quoted
// in a message is cut to kEchoChars characters (csv_echo).
#include <cstddef>
#include <filesystem>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/input_error.hpp"

namespace wandrec {

struct CsvField {
  std::string text;
  std::size_t column = 1;  // 1-based byte column of the field's first character
};

struct CsvRow {
  std::size_t line = 0;          // 1-based line number in the file
  std::size_t end_column = 1;    // column just past the last character of the line
  std::vector<CsvField> fields;  // as many as the header has
};

class CsvTable {
 public:
  static constexpr std::size_t kMaxLineBytes = std::size_t{64} * 1024;
  static constexpr std::size_t kEchoChars = 80;

  // Reads `path` (streamed: a line over the cap fails before the rest is
  // read). Cannot open / read error / empty file / bad line: InputError.
  static CsvTable read(const std::filesystem::path& path);
  // The same rules on a text; `source` names it in messages.
  static CsvTable parse(std::string_view text, std::string source);

  const std::string& source() const { return source_; }
  const CsvRow& header() const { return header_; }
  const std::vector<CsvRow>& rows() const { return rows_; }

  // Index of the column named `name`, or nullopt.
  std::optional<std::size_t> find(std::string_view name) const;
  // Index of the column named `name`; an InputError at the header otherwise:
  // "header lacks required column 'NAME'" followed by `hint` when given.
  std::size_t require(std::string_view name, std::string_view hint = {}) const;
  // The header must be exactly `names`, in this order.
  void expect_header(std::initializer_list<std::string_view> names) const;
  // The header's name of column `col`.
  const std::string& name(std::size_t col) const { return header_.fields.at(col).text; }

  // Typed access to field `col` of `row`. number(): a finite decimal number
  // (optional sign, fraction, exponent) filling the whole field, else
  // "column 'NAME': expected a finite number, got 'TEXT'".
  double number(const CsvRow& row, std::size_t col) const;
  const std::string& text(const CsvRow& row, std::size_t col) const {
    return row.fields.at(col).text;
  }

  // InputError at the start of field `col` of `row`: "column 'NAME': message".
  [[noreturn]] void fail(const CsvRow& row, std::size_t col, const std::string& message) const;
  // InputError at an arbitrary place of this table's source.
  [[noreturn]] void fail_at(std::size_t line, std::size_t column, const std::string& message) const;

 private:
  class Builder;
  std::string source_;
  CsvRow header_;
  std::vector<CsvRow> rows_;
};

// `text` for an error message: at most CsvTable::kEchoChars UTF-8 characters,
// followed by "..." when it was cut.
std::string csv_echo(std::string_view text);

}  // namespace wandrec
