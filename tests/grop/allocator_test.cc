#include "grop/allocator.h"

#include <gtest/gtest.h>
#include <malloc.h>

#include <cstdlib>

#include "grop/sanitizer.h"

namespace {

// ctest runs each test in its own process, so the process-wide settings stay in this test.
TEST(AllocatorTest, TrainingTuningKeepsAFreedBlockAboveTwoGibInTheHeap) {
#ifdef GROP_SANITIZER_MALLOC
  GTEST_SKIP() << "a sanitizer replaces glibc's malloc here";
#endif
  if (std::getenv("MALLOC_MMAP_MAX_") || std::getenv("MALLOC_TRIM_THRESHOLD_") ||
      std::getenv("MALLOC_MMAP_THRESHOLD_"))
    GTEST_SKIP() << "the environment sets glibc's allocator";
  ASSERT_TRUE(grop::TuneAllocatorForTraining());
  EXPECT_TRUE(grop::AllocatorTuned());
  // 3 GiB from the heap (no mmap in training), never touched, so it costs no memory; freed at the
  // heap's top, it stays there: trimming is off, where the largest finite threshold mallopt
  // takes (2 GiB - 1) gave it back.
  constexpr size_t kBlock = size_t{3} << 30;
  void* p = std::malloc(kBlock);
  // Under strict overcommit (vm.overcommit_memory=2) a machine may refuse the reservation.
  if (p == nullptr) GTEST_SKIP() << "this machine does not reserve 3 GiB";
  const size_t with = mallinfo2().arena;
  std::free(p);
  const size_t after = mallinfo2().arena;
  EXPECT_GE(with, kBlock);
  EXPECT_GE(after, kBlock) << "the freed block was returned to the system";
}

}  // namespace
