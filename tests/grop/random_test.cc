#include "grop/random.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

namespace grop {
namespace {

TEST(Rng, StreamIsFixedAcrossPlatformsAndRuns) {
  // Pins the engine and the derivation: a change here changes every published pair list.
  Rng rng(0);
  const uint64_t first = rng.NextU64();
  Rng again(0);
  EXPECT_EQ(again.NextU64(), first);
  EXPECT_EQ(std::mt19937_64(Mix64(0))(), first);
  EXPECT_EQ(DeriveSeed(1, "a"), DeriveSeed(1, "a"));
  EXPECT_NE(DeriveSeed(1, "a"), DeriveSeed(1, "b"));
  EXPECT_NE(DeriveSeed(1, "a"), DeriveSeed(2, "a"));
}

TEST(Rng, UniformStaysInRangeWithTheRightMean) {
  Rng rng(5);
  double sum = 0;
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    const double u = rng.Uniform(-2.0, 3.0);
    ASSERT_GE(u, -2.0);
    ASSERT_LT(u, 3.0);
    sum += u;
  }
  EXPECT_NEAR(sum / n, 0.5, 0.02);
}

TEST(Rng, BelowCoversEveryValueEvenly) {
  Rng rng(6);
  std::vector<int> counts(7, 0);
  for (int i = 0; i < 70000; ++i) ++counts[rng.Below(7)];
  for (int c : counts) EXPECT_NEAR(c, 10000, 400);
}

TEST(Rng, NormalHasUnitVariance) {
  Rng rng(8);
  double s = 0, s2 = 0;
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    const double x = rng.Normal();
    s += x;
    s2 += x * x;
  }
  EXPECT_NEAR(s / n, 0.0, 0.02);
  EXPECT_NEAR(s2 / n, 1.0, 0.02);
}

}  // namespace
}  // namespace grop
