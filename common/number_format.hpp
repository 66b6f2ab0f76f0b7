// SPDX-License-Identifier: MIT
#pragma once
// Shortest decimal text that reads back to exactly the same double
// (std::to_chars round-trip form). Used by every text output so that files
// are exact and diffs are stable. Non-finite values are an error.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace wandrec {

std::string format_double(double v);

// A time in seconds written as decimal text ("1700000000.033333", "-2",
// "1.5e-3") as exact integer nanoseconds: digits past the ninth decimal are
// rounded half away from zero. nullopt when the text is not such a number or
// lies beyond +-9.2e9 s.
std::optional<std::int64_t> parse_seconds_ns(std::string_view text);

// format_double, or "nan", "inf", "-inf": for messages about bad values.
std::string describe_double(double v);

}  // namespace wandrec
