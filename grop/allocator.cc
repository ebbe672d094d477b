#include "grop/allocator.h"

#include <malloc.h>

#include <atomic>
#include <cstdlib>

namespace grop {

namespace {
std::atomic<bool> g_tuned{false};
}  // namespace

bool TuneAllocatorForThroughput() {
  // A user's own MALLOC_*_ environment settings win.
  if (std::getenv("MALLOC_MMAP_THRESHOLD_") || std::getenv("MALLOC_TRIM_THRESHOLD_")) return false;
  bool ok = true;
  ok &= mallopt(M_TRIM_THRESHOLD, 1 << 30) == 1;
  ok &= mallopt(M_MMAP_THRESHOLD, 32 << 20) == 1;
  ok &= mallopt(M_TOP_PAD, 64 << 20) == 1;
  g_tuned = true;
  return ok;
}

bool TuneAllocatorForTraining() {
  bool ok = TuneAllocatorForThroughput();
  if (!std::getenv("MALLOC_MMAP_MAX_")) ok &= mallopt(M_MMAP_MAX, 0) == 1;
  // -1: trimming off (man mallopt). The largest finite threshold, 2 GiB - 1 (an int), still gave
  // back the top of a step whose peak passed it (thousands of hypotheses a pair).
  if (!std::getenv("MALLOC_TRIM_THRESHOLD_")) ok &= mallopt(M_TRIM_THRESHOLD, -1) == 1;
  return ok;
}

bool AllocatorTuned() {
  return g_tuned;
}

}  // namespace grop
