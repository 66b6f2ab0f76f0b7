// SPDX-License-Identifier: MIT
// Fuzz target: the .mrs parser (emit/mrscript.hpp), which the receiver runs
// on every uploaded script. Any input is a script or an InputError naming
// a line; never another exception, a crash or a hang. A script it accepts
// keeps the parser's promises (finite values, strictly increasing times,
// unit quaternions) and evaluates to finite points along its whole range.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "emit/mrscript.hpp"
#include "tests/fuzz/fuzz_check.hpp"

using namespace wandrec;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  emit::MrsScript s;
  try {
    s = emit::parse_mrs(text, "fuzz.mrs");
  } catch (const InputError& e) {
    FUZZ_CHECK(e.file() == "fuzz.mrs" && !e.message().empty());
    return 0;
  }
  FUZZ_CHECK(s.origin.allFinite());
  for (std::size_t i = 0; i < s.keyframes.size(); ++i) {
    const auto& k = s.keyframes[i].s;
    FUZZ_CHECK(std::isfinite(k.t) && k.p.allFinite() && k.v.allFinite());
    FUZZ_CHECK(std::abs(k.q.norm() - 1.0) < 1e-5);
    if (i > 0) FUZZ_CHECK(k.t > s.keyframes[i - 1].s.t);
  }
  if (s.keyframes.empty()) return 0;
  const double t0 = s.keyframes.front().s.t, t1 = s.keyframes.back().s.t;
  for (int i = 0; i <= 4; ++i) {
    const double a = i / 4.0, t = t0 * (1 - a) + t1 * a;
    const auto c = emit::evaluate_mrs(s, t);
    FUZZ_CHECK(c.p.allFinite());
  }
  return 0;
}
