// SPDX-License-Identifier: MIT
#include "common/heap_reuse.hpp"

#include <malloc.h>

namespace wandrec {

void reuse_freed_memory() {
  mallopt(M_ARENA_MAX, 1);
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
}

}  // namespace wandrec
