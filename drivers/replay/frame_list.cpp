// SPDX-License-Identifier: MIT
#include "drivers/replay/frame_list.hpp"

#include "common/atomic_file.hpp"
#include "common/csv_reader.hpp"
#include "common/number_format.hpp"

namespace wandrec::drivers {

std::vector<FrameEntry> read_frame_list(const std::filesystem::path& dir) {
  const CsvTable csv = CsvTable::read(dir / "frames.csv");
  csv.expect_header({"t", "file"});
  std::vector<FrameEntry> out;
  out.reserve(csv.rows().size());
  for (const CsvRow& row : csv.rows()) {
    const double t = csv.number(row, 0);
    if (t < 0.0) csv.fail(row, 0, "must be >= 0");
    if (!out.empty() && !(t > out.back().t)) {
      csv.fail(row, 0,
               "must increase strictly (previous row has t = " + format_double(out.back().t) + ")");
    }
    const std::string& name = csv.text(row, 1);
    if (name.empty()) csv.fail(row, 1, "empty");
    const std::filesystem::path file = dir / name;
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec)) {
      csv.fail(row, 1, csv_echo(file.string()) + " does not exist");
    }
    out.push_back({t, file});
  }
  if (out.empty()) csv.fail_at(csv.header().line, 1, "no frames after the header");
  return out;
}

void write_frame_list(const std::filesystem::path& dir, const std::vector<FrameEntry>& frames) {
  std::string out = "t,file\n";
  for (const auto& f : frames) out += format_double(f.t) + "," + f.file.generic_string() + "\n";
  write_file_atomic(dir / "frames.csv", out);
}

}  // namespace wandrec::drivers
