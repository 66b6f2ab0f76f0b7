// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <cstring>
#include <memory>

#include "common/heap_reuse.hpp"

namespace {

long minor_faults() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_minflt;
}

// Allocates n bytes, writes every page, frees them.
void touch(std::size_t n) {
  const std::unique_ptr<char[]> p(new char[n]);
  std::memset(p.get(), 1, n);
  volatile char sink = p[n - 1];
  (void)sink;
}

}  // namespace

// A take's arrays freed by one run are faulted in again by the next
// unless the heap keeps them: 24 MB is over glibc's default limits (its
// dynamic mmap threshold follows the last array freed, and the freed top
// of the heap above 128 kB goes back).
TEST(HeapReuse, ARunReusesTheMemoryTheRunBeforeFreed) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "AddressSanitizer's allocator replaces glibc's";
#endif
  constexpr std::size_t kTake = 24u << 20;
  constexpr long kPages = kTake / 4096;
  wandrec::reuse_freed_memory();
  touch(kTake);  // the first run faults its memory in
  const long before = minor_faults();
  touch(kTake);
  touch(kTake / 3);
  touch(kTake);
  EXPECT_LT(minor_faults() - before, kPages / 20) << "of " << kPages << " pages a run";
}
