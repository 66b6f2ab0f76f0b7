// SPDX-License-Identifier: MIT
#pragma once
// FUZZ_CHECK(cond): a harness's invariant. When it does not hold the
// harness prints the condition and its line and aborts, which libFuzzer
// reports as a finding (and the corpus replay of the normal build as a
// failed test).
#include <cstdio>
#include <cstdlib>

#define FUZZ_CHECK(cond)                                                                \
  do {                                                                                  \
    if (!(cond)) {                                                                      \
      std::fprintf(stderr, "%s:%d: invariant broken: %s\n", __FILE__, __LINE__, #cond); \
      std::abort();                                                                     \
    }                                                                                   \
  } while (0)
