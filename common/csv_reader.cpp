// SPDX-License-Identifier: MIT
#include "common/csv_reader.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <utility>

namespace wandrec {

std::string csv_echo(std::string_view text) {
  std::size_t chars = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if ((c & 0xC0) == 0x80) continue;  // a UTF-8 continuation byte
    if (chars == CsvTable::kEchoChars) return std::string(text.substr(0, i)) + "...";
    ++chars;
  }
  return std::string(text);
}

// Turns the lines of one source into a table, one line at a time.
class CsvTable::Builder {
 public:
  explicit Builder(std::string source) { table_.source_ = std::move(source); }

  // `raw` without its '\n'; `number` is 1-based.
  void line(std::string_view raw, std::size_t number) {
    last_ = number;
    if (!raw.empty() && raw.back() == '\r') raw.remove_suffix(1);
    if (number == 1 && raw.starts_with("\xEF\xBB\xBF")) raw.remove_prefix(3);
    if (raw.size() > kMaxLineBytes) too_long(number);
    const auto first = raw.find_first_not_of(" \t");
    if (first == std::string_view::npos || raw[first] == '#') return;
    CsvRow row = split(raw, number);
    if (!have_header_) {
      have_header_ = true;
      check_names(row);
      table_.header_ = std::move(row);
      return;
    }
    const std::size_t want = table_.header_.fields.size();
    if (row.fields.size() != want) {
      const std::size_t col = row.fields.size() < want ? row.end_column : row.fields[want].column;
      table_.fail_at(number, col,
                     "expected " + std::to_string(want) + " fields as in the header, got " +
                         std::to_string(row.fields.size()));
    }
    table_.rows_.push_back(std::move(row));
  }

  [[noreturn]] void too_long(std::size_t number) const {
    table_.fail_at(number, kMaxLineBytes + 1,
                   "line longer than " + std::to_string(kMaxLineBytes) + " bytes");
  }

  CsvTable finish() && {
    if (!have_header_) {
      table_.fail_at(last_ == 0 ? 1 : last_, 1, "empty file: expected a header line");
    }
    return std::move(table_);
  }

 private:
  static CsvRow split(std::string_view line, std::size_t number) {
    CsvRow row;
    row.line = number;
    row.end_column = line.size() + 1;
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = line.find(',', start);
      const std::string_view f =
          line.substr(start, comma == std::string_view::npos ? line.npos : comma - start);
      std::size_t lead = 0;
      while (lead < f.size() && (f[lead] == ' ' || f[lead] == '\t')) ++lead;
      std::size_t end = f.size();
      while (end > lead && (f[end - 1] == ' ' || f[end - 1] == '\t')) --end;
      row.fields.push_back({std::string(f.substr(lead, end - lead)), start + lead + 1});
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
    return row;
  }

  void check_names(const CsvRow& header) const {
    for (std::size_t i = 0; i < header.fields.size(); ++i) {
      for (std::size_t j = 0; j < i; ++j) {
        if (header.fields[j].text == header.fields[i].text) {
          table_.fail_at(header.line, header.fields[i].column,
                         "column '" + csv_echo(header.fields[i].text) + "' appears twice");
        }
      }
    }
  }

  CsvTable table_;
  bool have_header_ = false;
  std::size_t last_ = 0;
};

CsvTable CsvTable::parse(std::string_view text, std::string source) {
  Builder b(std::move(source));
  std::size_t number = 0;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t nl = text.find('\n', pos);
    if (nl == std::string_view::npos) nl = text.size();
    b.line(text.substr(pos, nl - pos), ++number);
    pos = nl + 1;
  }
  return std::move(b).finish();
}

CsvTable CsvTable::read(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), "cannot open for reading");
  Builder b(path.string());
  std::size_t number = 0;
  std::string pending;  // the current line so far
  char buf[16384];
  while (in) {
    in.read(buf, sizeof buf);
    std::string_view chunk(buf, static_cast<std::size_t>(in.gcount()));
    while (!chunk.empty()) {
      const std::size_t nl = chunk.find('\n');
      if (nl == std::string_view::npos) {
        pending.append(chunk);
        // +4: room for a '\r' and a byte-order mark, checked exactly in line()
        if (pending.size() > kMaxLineBytes + 4) b.too_long(number + 1);
        break;
      }
      pending.append(chunk.substr(0, nl));
      b.line(pending, ++number);
      pending.clear();
      chunk.remove_prefix(nl + 1);
    }
  }
  if (in.bad()) throw InputError(path.string(), "read error");
  if (!pending.empty()) b.line(pending, ++number);
  return std::move(b).finish();
}

std::optional<std::size_t> CsvTable::find(std::string_view name) const {
  for (std::size_t i = 0; i < header_.fields.size(); ++i) {
    if (header_.fields[i].text == name) return i;
  }
  return std::nullopt;
}

std::size_t CsvTable::require(std::string_view name, std::string_view hint) const {
  if (auto i = find(name)) return *i;
  std::string msg = "header lacks required column '" + std::string(name) + "'";
  if (!hint.empty()) msg += " " + std::string(hint);
  fail_at(header_.line, 1, msg);
}

void CsvTable::expect_header(std::initializer_list<std::string_view> names) const {
  std::string want;
  for (auto n : names) want += (want.empty() ? "" : ",") + std::string(n);
  bool ok = header_.fields.size() == names.size();
  std::size_t i = 0;
  for (auto n : names) ok = ok && header_.fields[i++].text == n;
  if (!ok) fail_at(header_.line, 1, "expected the header '" + want + "'");
}

double CsvTable::number(const CsvRow& row, std::size_t col) const {
  const std::string& t = text(row, col);
  const char* b = t.data();
  const char* e = b + t.size();
  if (b != e && *b == '+' && (e - b == 1 || b[1] != '-')) ++b;  // "+-1" stays an error
  double v = 0.0;
  const auto [ptr, ec] = std::from_chars(b, e, v);
  if (t.empty() || ec != std::errc() || ptr != e || !std::isfinite(v)) {
    fail(row, col, "expected a finite number, got '" + csv_echo(t) + "'");
  }
  return v;
}

void CsvTable::fail(const CsvRow& row, std::size_t col, const std::string& message) const {
  fail_at(row.line, row.fields.at(col).column, "column '" + csv_echo(name(col)) + "': " + message);
}

void CsvTable::fail_at(std::size_t line, std::size_t column, const std::string& message) const {
  throw InputError(source_, line, column, message);
}

}  // namespace wandrec
