// learn::ParallelRanges (grop/learn/tensor.h): every item once, the caller's grad mode in every
// range, and a worker's exception rethrown to the caller.
#include "grop/learn/tensor.h"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>

namespace grop::learn {
namespace {

TEST(ParallelRanges, CoversEveryItemOnceInContiguousRanges) {
  for (const int64_t threads : {1, 2, 3, 8}) {
    std::vector<std::atomic<int>> seen(1000);
    std::atomic<int> ranges{0};
    ParallelRanges(1000, threads, 100, [&](int64_t begin, int64_t end) {
      ++ranges;
      for (int64_t i = begin; i < end; ++i) ++seen[i];
    });
    for (const auto& s : seen) ASSERT_EQ(s.load(), 1) << threads << " threads";
    EXPECT_EQ(ranges.load(), threads);
  }
  // At least `grain` items a range: 250 items, grain 100 -> 2 ranges whatever the threads.
  std::atomic<int> ranges{0};
  ParallelRanges(250, 8, 100, [&](int64_t, int64_t) { ++ranges; });
  EXPECT_EQ(ranges.load(), 2);
  ParallelRanges(0, 4, 1, [&](int64_t, int64_t) { FAIL() << "no items, no call"; });
}

TEST(ParallelRanges, RangesRunInTheCallersGradMode) {
  for (const bool grad : {false, true}) {
    torch::AutoGradMode mode(grad);
    std::atomic<int> agree{0};
    ParallelRanges(4, 4, 1,
                   [&](int64_t, int64_t) { agree += torch::GradMode::is_enabled() == grad; });
    EXPECT_EQ(agree.load(), 4) << "grad " << grad;
  }
}

TEST(ParallelRanges, AWorkersExceptionReachesTheCallerAfterAllRangesEnd) {
  std::atomic<int> finished{0};
  EXPECT_THROW(ParallelRanges(4, 4, 1,
                              [&](int64_t begin, int64_t) {
                                if (begin == 3) throw std::runtime_error("range 3");
                                ++finished;
                              }),
               std::runtime_error);
  EXPECT_EQ(finished.load(), 3);
}

}  // namespace
}  // namespace grop::learn
