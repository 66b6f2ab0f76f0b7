// SPDX-License-Identifier: MIT
#pragma once
// Allocator settings for a process that runs the pipeline again and again
// on one take (the studio on every change; bench_pipeline as the studio).

namespace wandrec {

// Keeps the memory one run frees for the next (glibc): every run allocates
// and frees the take's sample arrays, a few MB each. By default glibc maps
// arrays over its dynamic threshold afresh, gives the freed top of the heap
// back to the kernel, and gives each allocating thread an arena of its own,
// so each run faults its arrays in again. Here they stay in one heap and are
// reused without page faults; what is kept is one run's peak (arrays of
// 32 MB and more are still mapped and given back). Call before any thread.
void reuse_freed_memory();

}  // namespace wandrec
