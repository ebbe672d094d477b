// LighterGlue's port (nets/lighterglue.h) against the published graph's outputs on a real pair,
// its self-matching, and its loader's checks.
#include "nets/lighterglue.h"

#include <gtest/gtest.h>

#include <fstream>

#include "grop/error.h"
#include "grop/npy.h"
#include "test_util.h"

namespace grop::nets {
namespace {

namespace fs = std::filesystem;

fs::path PairDir() {
  return fs::path(GROP_SHARED_DIR) / "weights" / "reference" / "lighterglue-lmo-000003-000047";
}

// A reference array without its leading batch dimension of 1.
torch::Tensor FromNpy(const fs::path& p, torch::ScalarType type) {
  const NpyArray a = ReadNpy(p);
  std::vector<int64_t> shape(a.shape.begin(), a.shape.end());
  torch::Tensor t = torch::tensor(a.data, torch::kFloat64).view(shape).to(type);
  return shape.size() == 3 ? t.squeeze(0) : t;
}

struct Pair {
  torch::Tensor kpts0, kpts1, desc0, desc1;
};
Pair ReferencePair() {
  const fs::path d = PairDir();
  return {FromNpy(d / "kpts0.npy", torch::kFloat32), FromNpy(d / "kpts1.npy", torch::kFloat32),
          FromNpy(d / "desc0.npy", torch::kFloat32), FromNpy(d / "desc1.npy", torch::kFloat32)};
}

// The message of the FormatError that `load` throws (empty, and a failure, if none).
template <typename Fn>
std::string FormatErrorOf(Fn load) {
  try {
    load();
    ADD_FAILURE() << "loaded";
  } catch (const FormatError& e) {
    return e.what();
  }
  return "";
}

TEST(LighterGlueTest, ReproducesThePublishedGraphsMatchesOnARealPair) {
  if (!fs::exists(PairDir())) GTEST_SKIP() << "no ../shared reference data at " << PairDir();
  const Pair p = ReferencePair();
  ASSERT_EQ(p.kpts0.sizes(), (std::vector<int64_t>{512, 2}));
  const torch::Tensor want = FromNpy(PairDir() / "matches.npy", torch::kInt64);
  const torch::Tensor want_scores = FromNpy(PairDir() / "scores.npy", torch::kFloat32);
  ASSERT_EQ(want.size(0), 195);
  LighterGlue net = LoadLighterGlue();
  const LighterGlueMatches m = net->Match(p.kpts0, p.kpts1, p.desc0, p.desc1);
  ASSERT_EQ(m.matches.sizes(), want.sizes());
  EXPECT_EQ(m.matches.scalar_type(), torch::kInt64);
  EXPECT_TRUE(torch::equal(m.matches, want));
  ASSERT_EQ(m.scores.sizes(), want_scores.sizes());
  const double diff = (m.scores - want_scores).abs().max().item<double>();
  EXPECT_LT(diff, 1e-4);
  std::printf("max |score - reference| = %.3g over %ld matches\n", diff, long(want.size(0)));

  // A threshold keeps the same pairs with score > threshold.
  const LighterGlueMatches t = net->Match(p.kpts0, p.kpts1, p.desc0, p.desc1, 0.1);
  const torch::Tensor above = want_scores > 0.1;
  EXPECT_TRUE(torch::equal(t.matches, want.index({above})));
  EXPECT_GT(t.matches.size(0), 0);
  EXPECT_LT(t.matches.size(0), want.size(0));
}

TEST(LighterGlueTest, InFloat64TheScoresAgreeWithTheFloat64OracleToRounding) {
  // The oracle evaluates the graph in float64: the port in float64 leaves only rounding, which
  // shows that the float32 difference above is float32's and not an error in the arithmetic.
  if (!fs::exists(PairDir())) GTEST_SKIP() << "no ../shared reference data at " << PairDir();
  const Pair p = ReferencePair();
  LighterGlue net = LoadLighterGlue();
  net->to(torch::kFloat64);
  const auto d = [](const torch::Tensor& t) { return t.to(torch::kFloat64); };
  const LighterGlueMatches m = net->Match(d(p.kpts0), d(p.kpts1), d(p.desc0), d(p.desc1));
  EXPECT_TRUE(torch::equal(m.matches, FromNpy(PairDir() / "matches.npy", torch::kInt64)));
  const torch::Tensor want = FromNpy(PairDir() / "scores.npy", torch::kFloat64);
  ASSERT_EQ(m.scores.sizes(), want.sizes());
  // scores.npy is stored as float32: half an ulp below 1 is 3e-8.
  const double diff = (m.scores - want).abs().max().item<double>();
  EXPECT_LT(diff, 1e-7);
  std::printf("float64: max |score - reference| = %.3g\n", diff);
}

TEST(LighterGlueTest, TheFullAssignmentMatrixHoldsTheMatchScoresAndDustbins) {
  if (!fs::exists(PairDir())) GTEST_SKIP() << "no ../shared reference data at " << PairDir();
  const Pair p = ReferencePair();
  const int64_t n0 = 100, n1 = 80;  // unequal sizes, to catch a transposition
  const torch::Tensor k0 = p.kpts0.slice(0, 0, n0), k1 = p.kpts1.slice(0, 0, n1);
  const torch::Tensor d0 = p.desc0.slice(0, 0, n0), d1 = p.desc1.slice(0, 0, n1);
  LighterGlue net = LoadLighterGlue();
  torch::NoGradGuard no_grad;
  const torch::Tensor s =
      net->forward(k0.unsqueeze(0), k1.unsqueeze(0), d0.unsqueeze(0), d1.unsqueeze(0));
  ASSERT_EQ(s.sizes(), (std::vector<int64_t>{1, n0 + 1, n1 + 1}));
  EXPECT_TRUE(s.isfinite().all().item<bool>());
  EXPECT_TRUE((s <= 0).all().item<bool>());  // log-probabilities
  EXPECT_EQ(s[0][n0][n1].item<float>(), 0.0f);
  EXPECT_TRUE((s[0].slice(0, 0, n0).select(1, n1) < 0).all().item<bool>());  // dustbins
  const LighterGlueMatches m = net->Match(k0, k1, d0, d1);
  ASSERT_GT(m.matches.size(0), 0);
  const torch::Tensor i = m.matches.select(1, 0), j = m.matches.select(1, 1);
  EXPECT_TRUE(torch::equal(s[0].index({i, j}).exp(), m.scores));
  // Each match is the best of its row and of its column (the dustbins not counted).
  const torch::Tensor block = s[0].slice(0, 0, n0).slice(1, 0, n1);
  EXPECT_TRUE(torch::equal(std::get<1>(block.max(1)).index_select(0, i), j));
  EXPECT_TRUE(torch::equal(std::get<1>(block.max(0)).index_select(0, j), i));
}

TEST(LighterGlueTest, MatchingAKeypointSetToItselfGivesTheIdentity) {
  if (!fs::exists(PairDir())) GTEST_SKIP() << "no ../shared reference data at " << PairDir();
  const Pair p = ReferencePair();
  LighterGlue net = LoadLighterGlue();
  const torch::Tensor identity = torch::arange(512, torch::kInt64).unsqueeze(1).repeat({1, 2});
  const LighterGlueMatches m = net->Match(p.kpts0, p.kpts0, p.desc0, p.desc0);
  EXPECT_TRUE(torch::equal(m.matches, identity)) << m.matches.size(0) << " matches";
  EXPECT_GT(m.scores.median().item<double>(), 0.9);
  // The same with the keypoints normalised as the authors' code feeds them (640 x 480 images).
  const torch::Tensor k = NormalizeLighterGlueKeypoints(p.kpts0, 640, 480);
  EXPECT_LE(k.abs().max().item<double>(), 1.0);
  const LighterGlueMatches n = net->Match(k, k, p.desc0, p.desc0);
  EXPECT_TRUE(torch::equal(n.matches, identity)) << n.matches.size(0) << " matches";
}

TEST(LighterGlueTest, NoKeypointsGiveNoMatchesAndBadShapesAreRefused) {
  LighterGlue net = LoadLighterGlue();
  const LighterGlueMatches m = net->Match(torch::zeros({0, 2}), torch::rand({5, 2}),
                                          torch::zeros({0, 64}), torch::rand({5, 64}));
  EXPECT_EQ(m.matches.sizes(), (std::vector<int64_t>{0, 2}));
  EXPECT_EQ(m.scores.sizes(), (std::vector<int64_t>{0}));
  EXPECT_THROW(net->Match(torch::rand({5, 2}), torch::rand({5, 2}), torch::rand({5, 128}),
                          torch::rand({5, 64})),
               std::invalid_argument);
  EXPECT_THROW(net->Match(torch::rand({5, 2}), torch::rand({4, 2}), torch::rand({5, 64}),
                          torch::rand({5, 64})),
               std::invalid_argument);
}

TEST(LighterGlueTest, LoadsEveryTensorOfTheShippedFile) {
  const OnnxWeights onnx = OnnxWeights::Read(LighterGlueDefaultPath());
  EXPECT_EQ(onnx.sha256(), "a721f366f54b20328fa98c799cc31478edb1c31f0c941528df3d363c3753760d");
  LighterGlue net;
  net->LoadOnnx(onnx);
  int64_t params = 0;
  for (const auto& p : net->parameters()) params += p.numel();
  // The README's 547,143 elements, less the graph's 38 constant scalars and shapes.
  EXPECT_EQ(params, 547105);
  EXPECT_EQ(net->named_parameters().contains("transformers.2.cross_attn.ffn.3.weight"), true);
}

TEST(LighterGlueTest, ATruncatedFileIsAFormatErrorNamingIt) {
  testing::TempDir dir;
  const fs::path cut = dir / "lighterglue_L3.onnx";
  {
    std::ifstream in(LighterGlueDefaultPath(), std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() * 2 / 3);
  }
  const std::string m = FormatErrorOf([&] { LoadLighterGlue(cut); });
  EXPECT_NE(m.find(cut.string()), std::string::npos) << m;
  EXPECT_NE(m.find("ONNX"), std::string::npos) << m;
}

TEST(LighterGlueTest, AnotherNetworksFileIsRefusedNamingFileAndNode) {
  const fs::path xfeat = fs::path(LighterGlueDefaultPath()).parent_path() / "xfeat.onnx";
  const std::string m = FormatErrorOf([&] { LoadLighterGlue(xfeat); });
  EXPECT_NE(m.find(xfeat.string()), std::string::npos) << m;
  EXPECT_NE(m.find("node /net/input_proj/MatMul"), std::string::npos) << m;
}

TEST(LighterGlueTest, ATensorOfTheWrongShapeIsNamed) {
  const OnnxWeights onnx = OnnxWeights::Read(LighterGlueDefaultPath());
  // The input projection's weight, an unnamed MatMul operand: found through the graph.
  std::string weight;
  for (const OnnxNode& n : onnx.nodes())
    if (n.name == "/net/input_proj/MatMul") weight = n.inputs.at(1);
  ASSERT_EQ(weight.rfind("onnx::MatMul", 0), 0u) << weight;
  LighterGlueOptions wide;
  wide.descriptor_dim = 128;
  const std::string m = FormatErrorOf([&] { LighterGlue(wide)->LoadOnnx(onnx); });
  EXPECT_NE(m.find(onnx.file().string()), std::string::npos) << m;
  EXPECT_NE(m.find("initializer " + weight + ": shape [64, 96], expected [64, 128]"),
            std::string::npos)
      << m;
}

TEST(LighterGlueTest, ADifferentNumberOfLayersIsRefusedNamingTheNodeOrTensor) {
  const OnnxWeights onnx = OnnxWeights::Read(LighterGlueDefaultPath());
  LighterGlueOptions deeper;
  deeper.num_layers = 4;
  std::string m = FormatErrorOf([&] { LighterGlue(deeper)->LoadOnnx(onnx); });
  EXPECT_NE(m.find("node /net/transformers.3/self_attn/Wqkv/MatMul: missing"), std::string::npos)
      << m;
  LighterGlueOptions shallower;
  shallower.num_layers = 2;
  m = FormatErrorOf([&] { LighterGlue(shallower)->LoadOnnx(onnx); });
  EXPECT_NE(m.find("node /net/log_assignment.1/final_proj/MatMul: missing"), std::string::npos)
      << m;
}

}  // namespace
}  // namespace grop::nets
