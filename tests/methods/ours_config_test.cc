// The 3D-aware method's configuration (methods/ours/config.h) without LibTorch: values that do not
// fit their field are errors naming the key, sizes are checked without overflow, and what reads
// back is what was written.
#include "methods/ours/config.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "test_util.h"

namespace grop::ours {
namespace {

Json Net(const std::string& key, const Json& value) {
  Json j = OursConfig{}.ToJson();
  j[key] = value;
  return j;
}

Json Objective(const std::string& key, const Json& value) {
  Json j = OursTrainConfig{}.ToJson();
  j[key] = value;
  return j;
}

TEST(OursConfigJson, RoundTripsAndReadsIntegralFloatsAsIntegers) {
  OursConfig c;
  c.turns = 4;
  EXPECT_EQ(OursConfig::FromJson(c.ToJson()).ToJson(), c.ToJson());
  EXPECT_EQ(OursConfig::FromJson(Net("turns", 4.0)).turns, 4);  // Python writes 4.0 for 4
  OursTrainConfig t;
  t.seed = 18446744073709551615u;  // the largest seed
  EXPECT_EQ(OursTrainConfig::FromJson(t.ToJson()).seed, t.seed);
  EXPECT_EQ(OursTrainConfig::FromJson(Objective("seed", 12.0)).seed, 12u);
}

// A float beyond int, a fraction or an integer beyond 32 bits is an error naming the key, not a
// cast (undefined for 1e10) or a truncation (2^32 + 4 read as 4).
TEST(OursConfigJson, AnIntegerOutOfItsRangeNamesTheKey) {
  EXPECT_EQ(grop::testing::FromJsonErrorOf<OursConfig>(Net("turns", 1e10)),
            "ours config: \"turns\": expected an integer in [-2147483648, 2147483647], got "
            "10000000000.0");
  EXPECT_EQ(grop::testing::FromJsonErrorOf<OursConfig>(Net("dim", 3.5)),
            "ours config: \"dim\": expected an integer in [-2147483648, 2147483647], got 3.5");
  EXPECT_NE(grop::testing::FromJsonErrorOf<OursConfig>(Net("turns", int64_t{4294967300}))
                .find("\"turns\": expected an "
                      "integer"),
            std::string::npos);
  EXPECT_NE(grop::testing::FromJsonErrorOf<OursConfig>(Net("blocks", -1e300)).find("\"blocks\""),
            std::string::npos);
  EXPECT_NE(
      grop::testing::FromJsonErrorOf<OursTrainConfig>(Objective("train_hypotheses", 2147483648.0))
          .find("\"objective.train_hypotheses\": expected an integer"),
      std::string::npos);
}

TEST(OursConfigJson, ANegativeOrFractionalSeedIsAnError) {
  for (const Json& bad : {Json(-1.5), Json(-1), Json(0.5), Json(18446744073709551616.0)}) {
    const std::string e = grop::testing::FromJsonErrorOf<OursTrainConfig>(Objective("seed", bad));
    EXPECT_EQ(e, "\"objective.seed\": expected an integer in [0, 18446744073709551615], got " +
                     bad.dump());
  }
}

TEST(OursConfigJson, AWrongTypeNamesTheKey) {
  EXPECT_EQ(grop::testing::FromJsonErrorOf<OursConfig>(Net("c3d", "32")),
            "ours config: \"c3d\": expected an integer in [-2147483648, 2147483647], got string");
  EXPECT_EQ(grop::testing::FromJsonErrorOf<OursConfig>(Net("mask_ratio", "0.25")),
            "ours config: \"mask_ratio\": expected a number, got string");
  EXPECT_EQ(grop::testing::FromJsonErrorOf<OursConfig>(Net("attention", 1)),
            "ours config: \"attention\": expected true or false, got 1");
  EXPECT_EQ(grop::testing::FromJsonErrorOf<OursConfig>(Net("mask", Json::array())),
            "ours config: \"mask\": expected a string, got array");
  EXPECT_EQ(grop::testing::FromJsonErrorOf<OursConfig>(Json("net")),
            "ours config: expected an object, got string");
  EXPECT_EQ(grop::testing::FromJsonErrorOf<OursTrainConfig>(Objective("seed", "7")),
            "\"objective.seed\": expected an integer in [0, 18446744073709551615], got string");
  EXPECT_EQ(grop::testing::FromJsonErrorOf<OursTrainConfig>(Json::array()),
            "\"objective\": expected an object, got array");
  EXPECT_EQ(grop::testing::FromJsonErrorOf<OursTrainConfig>(Objective("bogus", 1)),
            "unknown key \"objective.bogus\"");
  EXPECT_EQ(grop::testing::FromJsonErrorOf<OursConfig>(Net("bogus", 1)),
            "ours config: unknown key \"bogus\"");
}

// dim = c3d * feature_size is compared in int64: (2^29 + 32) * 8 = 2^32 + 256 overflowed int
// (undefined; in practice 256, the default dim, so the configuration passed). The sizes the
// network derives in int (3 * c3d_out * feature_size, 2 * ffn_mult * dim) must fit one.
TEST(OursConfigJson, HugeSizeProductsAreRefusedWithoutOverflow) {
  const std::string mismatch = "ours config: dim must equal c3d * feature_size (C = C3d x D)";
  EXPECT_EQ(grop::testing::FromJsonErrorOf<OursConfig>(Net("c3d", 536870944)), mismatch);
  EXPECT_EQ(grop::testing::FromJsonErrorOf<OursConfig>(Net("c3d", 536870912)),
            mismatch);  // known-bug-c3d-times-...
  EXPECT_NE(grop::testing::FromJsonErrorOf<OursConfig>(Net("c3d_out", 1000000000))
                .find("sizes too large"),
            std::string::npos);
  EXPECT_NE(grop::testing::FromJsonErrorOf<OursConfig>(Net("ffn_mult", 2147483647))
                .find("sizes too large"),
            std::string::npos);
  Json zero = Net("c3d", 0);
  zero["dim"] = 0;
  EXPECT_EQ(grop::testing::FromJsonErrorOf<OursConfig>(zero),
            "ours config: sizes must be positive");
}

}  // namespace
}  // namespace grop::ours
