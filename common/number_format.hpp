// SPDX-License-Identifier: MIT
#pragma once
// Shortest decimal text that reads back to exactly the same double
// (std::to_chars round-trip form). Used by every text output so that files
// are exact and diffs are stable. Non-finite values are an error.
#include <string>

namespace wandrec {

std::string format_double(double v);

}  // namespace wandrec
