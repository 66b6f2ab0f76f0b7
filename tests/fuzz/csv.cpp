// SPDX-License-Identifier: MIT
// Fuzz target: the pose CSV reader (pipeline/io/csv.hpp on
// common/csv_reader.hpp), what `wandrec process` and the studio read from
// users' files. Any input is samples or an InputError naming the place;
// accepted samples have finite values, unit quaternions and strictly
// increasing times, and survive a write/read round trip (times and
// positions exactly; the quaternion is normalised again on reading).
#include "pipeline/io/csv.hpp"

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "common/csv_reader.hpp"
#include "tests/fuzz/fuzz_check.hpp"

using namespace wandrec;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const CsvTable table = CsvTable::parse(text, "fuzz.csv");
    for (const auto& row : table.rows())
      FUZZ_CHECK(row.fields.size() == table.header().fields.size());
  } catch (const InputError& e) {
    FUZZ_CHECK(e.file() == "fuzz.csv" && !e.message().empty());
  }
  pipeline::Samples s;
  try {
    s = pipeline::parse_samples_csv(text, "fuzz.csv");
  } catch (const InputError& e) {
    FUZZ_CHECK(e.file() == "fuzz.csv" && !e.message().empty());
    return 0;
  }
  for (std::size_t i = 0; i < s.size(); ++i) {
    FUZZ_CHECK(std::isfinite(s[i].t) && s[i].p.allFinite());
    FUZZ_CHECK(std::abs(s[i].q.norm() - 1.0) < 1e-5);
    if (i > 0) FUZZ_CHECK(s[i].t > s[i - 1].t);
  }
  pipeline::CsvWriteOptions opt;
  opt.euler = false;
  opt.velocity = false;
  const pipeline::Samples back =
      pipeline::parse_samples_csv(pipeline::format_samples_csv(s, opt), "back.csv");
  FUZZ_CHECK(back.size() == s.size());
  for (std::size_t i = 0; i < s.size(); ++i)
    FUZZ_CHECK(back[i].t == s[i].t && back[i].p == s[i].p &&
               (back[i].q.coeffs() - s[i].q.coeffs()).cwiseAbs().maxCoeff() < 1e-12);
  return 0;
}
