// SPDX-License-Identifier: MIT
#pragma once
// A test that needs something this machine may lack (shared data, a
// library the build left out) skips with the reason when run by hand, and
// fails naming what is missing when CI=true, so a green CI run never hides
// an untested part.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>
#include <string_view>

namespace wandrec::test {

inline bool in_ci() {
  const char* ci = std::getenv("CI");
  return ci != nullptr && std::string_view(ci) == "true";
}

}  // namespace wandrec::test

// Ends the current test: skipped with `reason` (a std::string), or failed
// with it when CI=true.
#define WANDREC_SKIP_UNLESS_CI(reason)                                    \
  do {                                                                    \
    if (::wandrec::test::in_ci()) {                                       \
      GTEST_FAIL() << "required under CI=true but missing: " << (reason); \
    }                                                                     \
    GTEST_SKIP() << (reason) << " (with CI=true this fails)";             \
  } while (false)
