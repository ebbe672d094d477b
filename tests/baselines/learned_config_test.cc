// The learned baselines' configurations (baselines/learned/config.h) without LibTorch: values
// that do not fit their field are errors naming the key, the pair feature's length is checked
// without overflow, and what reads back is what was written.
#include "baselines/learned/config.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "test_util.h"

namespace grop::baselines {
namespace {

TEST(LearnedConfigJson, RoundTrips) {
  RelPoseConfig r;
  r.pair.encoder = "ours";
  r.seed = 9;
  r.positive_samples = 8;
  r.positive_deg = 20;
  EXPECT_EQ(RelPoseConfig::FromJson(r.ToJson()).ToJson(), r.ToJson());
  RegressConfig g;
  g.hidden = 64;
  EXPECT_EQ(RegressConfig::FromJson(g.ToJson()).ToJson(), g.ToJson());
}

// The sampled positives (objective.positive_samples, positive_deg): absent in the shipped weights'
// config.json, read as RelPose's own objective (0: the exact ground truth); out of range, refused.
TEST(LearnedConfigJson, RelPoseSampledPositivesDefaultToTheGroundTruthAndAreChecked) {
  Json j = RelPoseConfig{}.ToJson();
  j["objective"].erase("positive_samples");
  j["objective"].erase("positive_deg");
  const RelPoseConfig c = RelPoseConfig::FromJson(j);
  EXPECT_EQ(c.positive_samples, 0);
  EXPECT_EQ(c.positive_deg, 15.0);
  j["objective"]["positive_samples"] = 4096;  // train_queries: none would be left as negatives
  EXPECT_EQ(grop::testing::FromJsonErrorOf<RelPoseConfig>(j),
            "positive_samples must be in [0, train_queries)");
  j["objective"]["positive_samples"] = 8;
  j["objective"]["positive_deg"] = 0;
  EXPECT_EQ(grop::testing::FromJsonErrorOf<RelPoseConfig>(j), "positive_deg must be in (0, 180]");
}

// The hard negatives (objective.near_fraction, near_deg, peer_fraction, as ours draws them):
// absent in the shipped weights' config.json, read as RelPose's uniform queries; out of range,
// refused by name.
TEST(LearnedConfigJson, RelPoseHardNegativesDefaultToUniformAndAreChecked) {
  Json j = RelPoseConfig{}.ToJson();
  for (const char* k : {"near_fraction", "near_deg", "peer_fraction"}) j["objective"].erase(k);
  const RelPoseConfig c = RelPoseConfig::FromJson(j);
  EXPECT_EQ(c.near_fraction, 0.0);
  EXPECT_EQ(c.peer_fraction, 0.0);
  EXPECT_EQ(c.near_deg, 45.0);
  j["objective"]["near_fraction"] = 0.5;
  j["objective"]["peer_fraction"] = 0.75;
  EXPECT_EQ(grop::testing::FromJsonErrorOf<RelPoseConfig>(j),
            "peer_fraction must be in [0, 1 - near_fraction]");
  j["objective"]["peer_fraction"] = 0.25;
  j["objective"]["near_deg"] = 200;
  EXPECT_EQ(grop::testing::FromJsonErrorOf<RelPoseConfig>(j), "near_deg must be in (0, 180]");
}

// tests/fuzz/corpus/weights_config/known-bug-relpose-float-int-cast.json: 3e9 in an int field.
TEST(LearnedConfigJson, AnIntegerOutOfItsRangeNamesTheKey) {
  Json j = RelPoseConfig{}.ToJson();
  j["net"]["embed_dim"] = 3e9;
  EXPECT_EQ(grop::testing::FromJsonErrorOf<RelPoseConfig>(j),
            "\"net.embed_dim\": expected an integer in [-2147483648, 2147483647], got "
            "3000000000.0");
  j = RelPoseConfig{}.ToJson();
  j["net"]["volume_pool"] = 1.5;
  EXPECT_NE(grop::testing::FromJsonErrorOf<RelPoseConfig>(j).find(
                "\"net.volume_pool\": expected an integer"),
            std::string::npos);
  j = RelPoseConfig{}.ToJson();
  j["net"]["backbone"]["turns"] = 1e10;
  EXPECT_NE(grop::testing::FromJsonErrorOf<RelPoseConfig>(j).find(
                "ours config: \"turns\": expected an integer"),
            std::string::npos);
  Json g = RegressConfig{}.ToJson();
  g["net"]["hidden"] = int64_t{1} << 40;
  EXPECT_NE(
      grop::testing::FromJsonErrorOf<RegressConfig>(g).find("\"net.hidden\": expected an integer"),
      std::string::npos);
}

TEST(LearnedConfigJson, ANegativeOrFractionalSeedIsAnError) {
  for (const Json& bad : {Json(-1.5), Json(-3), Json(2.25)}) {
    Json j = RelPoseConfig{}.ToJson();
    j["objective"]["seed"] = bad;
    EXPECT_EQ(
        grop::testing::FromJsonErrorOf<RelPoseConfig>(j),
        "\"objective.seed\": expected an integer in [0, 18446744073709551615], got " + bad.dump());
  }
}

TEST(LearnedConfigJson, AWrongTypeNamesTheKey) {
  Json j = RelPoseConfig{}.ToJson();
  j["net"]["freqs"] = "8";
  EXPECT_EQ(grop::testing::FromJsonErrorOf<RelPoseConfig>(j),
            "\"net.freqs\": expected an integer in [-2147483648, 2147483647], got string");
  j = RelPoseConfig{}.ToJson();
  j["net"]["encoder"] = 1;
  EXPECT_EQ(grop::testing::FromJsonErrorOf<RelPoseConfig>(j),
            "\"net.encoder\": expected a string, got 1");
  j = RelPoseConfig{}.ToJson();
  j["net"] = "cnn";
  EXPECT_EQ(grop::testing::FromJsonErrorOf<RelPoseConfig>(j),
            "\"net\": expected an object, got string");
  j = RelPoseConfig{}.ToJson();
  j["objective"] = 4096;
  EXPECT_EQ(grop::testing::FromJsonErrorOf<RelPoseConfig>(j),
            "\"objective\": expected an object, got 4096");
  Json g = RegressConfig{}.ToJson();
  g["net"]["hidden"] = nullptr;
  EXPECT_EQ(grop::testing::FromJsonErrorOf<RegressConfig>(g),
            "\"net.hidden\": expected an integer in [-2147483648, 2147483647], got null");
  g = RegressConfig{}.ToJson();
  g["net"]["bogus"] = 1;
  EXPECT_EQ(grop::testing::FromJsonErrorOf<RegressConfig>(g), "unknown key \"net.bogus\"");
}

// net.pair_feature and net.corr_turns: absent in the weights shipped before them (read as
// RelPose's concatenation), written back, and checked with the field named.
TEST(LearnedConfigJson, ThePairFeatureDefaultsToConcatenationAndIsChecked) {
  Json j = RegressConfig{}.ToJson();
  j["net"].erase("pair_feature");
  EXPECT_EQ(RegressConfig::FromJson(j).pair.pair_feature, "concat");
  RelPoseConfig r;
  r.pair.pair_feature = "correlation";
  r.pair.corr_turns = 2;
  EXPECT_EQ(RelPoseConfig::FromJson(r.ToJson()).ToJson(), r.ToJson());
  EXPECT_EQ(r.pair.FeatureDim(), 2 * 64 * 64);  // feature_size 8: 64 cells a view
  j["net"]["pair_feature"] = "sum";
  EXPECT_EQ(grop::testing::FromJsonErrorOf<RegressConfig>(j),
            "pair_feature must be concat, correlation or matches");
  j["net"]["pair_feature"] = 3;
  EXPECT_EQ(grop::testing::FromJsonErrorOf<RegressConfig>(j),
            "\"net.pair_feature\": expected a string, got 3");
  j["net"]["pair_feature"] = "correlation";
  j["net"]["corr_turns"] = 3;
  EXPECT_EQ(grop::testing::FromJsonErrorOf<RegressConfig>(j), "corr_turns must be 1, 2 or 4");
  j["net"]["corr_turns"] = 4;
  j["net"]["encoder"] = "ours";
  EXPECT_EQ(grop::testing::FromJsonErrorOf<RegressConfig>(j),
            "pair_feature correlation needs an image encoder's cells (encoder cnn or xfeat)");
  j["net"]["encoder"] = "cnn";
  j["net"]["match_temperature"] = 0;
  EXPECT_EQ(grop::testing::FromJsonErrorOf<RegressConfig>(j), "match_temperature must be positive");
}

// regress's net.head: "mlp" when absent (the weights shipped before it), "turns" only over a
// feature made of turn blocks.
TEST(LearnedConfigJson, TheRegressHeadDefaultsToTheMlpAndTurnsNeedTurnBlocks) {
  Json j = RegressConfig{}.ToJson();
  j["net"].erase("head");
  EXPECT_EQ(RegressConfig::FromJson(j).head, "mlp");
  j["net"]["head"] = "turns";
  EXPECT_EQ(grop::testing::FromJsonErrorOf<RegressConfig>(j),
            "head turns needs pair_feature correlation or matches");
  j["net"]["pair_feature"] = "matches";
  EXPECT_EQ(RegressConfig::FromJson(j).head, "turns");
  EXPECT_EQ(RegressConfig::FromJson(j).ToJson(), j);
  j["net"]["head"] = "mixture";
  EXPECT_EQ(grop::testing::FromJsonErrorOf<RegressConfig>(j), "head must be mlp or turns");
}

// The pair feature's length (2 * c3d_out * (feature_size / volume_pool)^3 for encoder=ours,
// 2 * enc_channels for cnn) is bounded to int, computed without overflow.
TEST(LearnedConfigJson, AHugePairFeatureIsRefusedWithoutOverflow) {
  PairEncoderConfig p;
  p.encoder = "ours";
  p.volume_pool = 1;
  p.backbone.c3d_out = 3000000;  // 2 * 3e6 * 8^3 = 3.1e9
  EXPECT_THROW(p.Check(), std::invalid_argument);
  p.backbone.c3d_out = 2000;
  EXPECT_NO_THROW(p.Check());
  EXPECT_EQ(p.FeatureDim(), 2 * 2000 * 512);
  PairEncoderConfig c;
  c.backbone.enc_channels = 1100000000;
  try {
    c.Check();
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sizes too large"), std::string::npos) << e.what();
  }
}

// RelPose's rotation encoding: frequencies 2^k in float, inf from k = 128 (NaN scores), noise
// long before; more than kMaxFreqs is refused with the reason.
TEST(LearnedConfigJson, RelPoseFrequenciesBeyondFloatPrecisionAreRefused) {
  RelPoseConfig r;
  r.freqs = kMaxFreqs;
  EXPECT_NO_THROW(r.Check());
  for (int freqs : {kMaxFreqs + 1, 129, 200000000}) {
    r.freqs = freqs;
    try {
      r.Check();
      FAIL() << "no error for freqs = " << freqs;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("freqs must be at most 32"), std::string::npos)
          << e.what();
    }
  }
}

}  // namespace
}  // namespace grop::baselines
