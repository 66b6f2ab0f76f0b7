// SPDX-License-Identifier: MIT
#include "drivers/replay/csv_fields.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

namespace wandrec::drivers {

void csv_fail(const std::filesystem::path& path, std::size_t line, std::size_t column,
              const std::string& message) {
  std::ostringstream os;
  os << path.string() << ":" << line << ":" << column << ": " << message;
  throw ReplayError(os.str());
}

std::vector<CsvRow> read_csv_rows(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ReplayError(path.string() + ": cannot open");
  std::vector<CsvRow> rows;
  std::string line;
  std::size_t number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    CsvRow row;
    row.line = number;
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = line.find(',', start);
      const std::size_t end = comma == std::string::npos ? line.size() : comma;
      row.fields.push_back(CsvField{line.substr(start, end - start), start + 1});
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    rows.push_back(std::move(row));
  }
  if (in.bad()) throw ReplayError(path.string() + ": read error");
  return rows;
}

double csv_double(const std::filesystem::path& path, const CsvRow& row, const CsvField& f,
                  std::string_view what) {
  double v = 0.0;
  const char* b = f.text.data();
  const char* e = b + f.text.size();
  auto [ptr, ec] = std::from_chars(b, e, v);
  if (f.text.empty() || ec != std::errc() || ptr != e || !std::isfinite(v)) {
    csv_fail(path, row.line, f.column,
             std::string(what) + ": expected a number, got \"" + f.text + "\"");
  }
  return v;
}

void csv_expect_header(const std::filesystem::path& path, const std::vector<CsvRow>& rows,
                       const std::vector<std::string_view>& names) {
  std::string want;
  for (auto n : names) want += (want.empty() ? "" : ",") + std::string(n);
  if (rows.empty())
    throw ReplayError(path.string() + ":1:1: empty file, expected header \"" + want + "\"");
  const CsvRow& h = rows.front();
  bool ok = h.fields.size() == names.size();
  for (std::size_t i = 0; ok && i < names.size(); ++i) ok = h.fields[i].text == names[i];
  if (!ok) csv_fail(path, h.line, 1, "expected header \"" + want + "\"");
  for (std::size_t r = 1; r < rows.size(); ++r) {
    const CsvRow& row = rows[r];
    if (row.fields.size() != names.size()) {
      const std::size_t col = row.fields.size() > names.size()
                                  ? row.fields[names.size()].column
                                  : row.fields.back().column + row.fields.back().text.size();
      std::ostringstream os;
      os << "expected " << names.size() << " fields (" << want << "), got " << row.fields.size();
      csv_fail(path, row.line, col, os.str());
    }
  }
}

}  // namespace wandrec::drivers
