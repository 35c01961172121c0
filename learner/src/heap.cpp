// keep_heap_for_updates (rl.hpp): glibc's allocator settings for a process
// that runs one network update after another.
#include <malloc.h>

#include "airs/learn/rl.hpp"

namespace airs::learn {

// glibc serves a block above M_MMAP_THRESHOLD with its own mmap and returns
// the free top of the heap to the system once it exceeds M_TRIM_THRESHOLD;
// both thresholds follow the largest block freed so far (about 2 x 433 kB
// for the 847-output DQN's weight gradient). An update allocates and frees a
// few MB of temporaries, so every update shrank the heap and grew it again:
// brk, page faults and the kernel zeroing pages took most of a DQN update
// (6.9 ms of CPU against 1.7 ms with the heap kept; bench/td3_update_bench,
// BM_DqnUpdate grid, flat). Fixed thresholds end that: blocks up to 32 MB
// (glibc's upper bound for this setting) come from the heap, and up to
// 256 MB of free heap stays with the process. The peak RSS, reached during
// an update either way, does not change.
bool keep_heap_for_updates() {
  const bool mmap_ok = mallopt(M_MMAP_THRESHOLD, 32 << 20) == 1;
  const bool trim_ok = mallopt(M_TRIM_THRESHOLD, 256 << 20) == 1;
  return mmap_ok && trim_ok;
}

}  // namespace airs::learn
