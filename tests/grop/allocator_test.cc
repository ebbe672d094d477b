#include "grop/allocator.h"

#include <gtest/gtest.h>
#include <malloc.h>

#include <cstdlib>

namespace {

// Whether malloc is glibc's (AddressSanitizer and the like replace it and ignore mallopt).
bool GlibcMalloc() {
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  return false;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || \
    __has_feature(memory_sanitizer)
  return false;
#else
  return true;
#endif
#else
  return true;
#endif
}

// ctest runs each test in its own process, so the process-wide settings stay in this test.
TEST(AllocatorTest, TrainingTuningKeepsAFreedBlockAboveOneGibInTheHeap) {
  if (!GlibcMalloc()) GTEST_SKIP() << "malloc is not glibc's here (sanitizer)";
  if (std::getenv("MALLOC_MMAP_MAX_") || std::getenv("MALLOC_TRIM_THRESHOLD_") ||
      std::getenv("MALLOC_MMAP_THRESHOLD_"))
    GTEST_SKIP() << "the environment sets glibc's allocator";
  ASSERT_TRUE(grop::TuneAllocatorForTraining());
  EXPECT_TRUE(grop::AllocatorTuned());
  // 1.5 GiB from the heap (no mmap in training), never touched, so it costs no memory; freed at
  // the heap's top, it stays there below the 2 GiB threshold where the 1 GiB one gave it back.
  constexpr size_t kBlock = size_t{3} << 29;
  void* p = std::malloc(kBlock);
  ASSERT_NE(p, nullptr);
  const size_t with = mallinfo2().arena;
  std::free(p);
  const size_t after = mallinfo2().arena;
  EXPECT_GE(with, kBlock);
  EXPECT_GE(after, kBlock) << "the freed block was returned to the system";
}

}  // namespace
