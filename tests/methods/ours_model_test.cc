#include "methods/ours/model.h"
#include "methods/ours_test_util.h"

#include <gtest/gtest.h>

#include "grop/learn/tensor.h"
#include "grop/random.h"

namespace grop::ours {
namespace {

OursConfig Small() {
  return grop::testing::TinyOursConfig();
}

TEST(OursModel, ProducesVolumesAndEmbeddingsOfThePaperShapes) {
  torch::manual_seed(0);
  OursConfig c;  // the default sizes: C = 256 = 32 x 8, C3d' = 16, C2d = 32
  OursNet net(c);
  net->eval();
  torch::NoGradGuard ng;
  auto [vr, vq] =
      net->Volumes(torch::randn({2, 3, 128, 128}), torch::randn({2, 3, 128, 128}), false);
  EXPECT_EQ(vr.sizes(), (std::vector<int64_t>{2, 16, 8, 8, 8}));
  EXPECT_EQ(vq.sizes(), vr.sizes());
  const torch::Tensor e = net->Embed(vr);
  EXPECT_EQ(e.sizes(), (std::vector<int64_t>{2, 32, 8, 8}));
  EXPECT_NEAR(e.norm(2, 1).mean().item<double>(), 1.0, 1e-5);  // unit length per position
}

TEST(OursModel, IdenticalVolumesScoreOneAtTheIdentityAndNowhereHigher) {
  torch::manual_seed(1);
  OursNet net(Small());
  net->eval();
  torch::NoGradGuard ng;
  const torch::Tensor vol = torch::rand({1, 4, 8, 8, 8});
  Rng rng(3);
  std::vector<Mat3> hyps = RandomRotations(200, rng);
  hyps[17] = Mat3::Identity();
  const torch::Tensor s = net->Score(vol, vol, learn::RotationsToTensor(hyps), 64);
  ASSERT_EQ(s.size(0), 200);
  EXPECT_NEAR(s[17].item<double>(), 1.0, 1e-5);
  EXPECT_EQ(s.argmax().item<int64_t>(), 17);
}

TEST(OursModel, ARotatedVolumeIsRecognisedByTheQueryFromReferenceHypothesis) {
  // The query volume is the reference volume turned by +90 degrees about the camera z axis:
  // Q(p) = R(dR^T p) with dR = RotZ(90). On the 8^3 grid this is an exact index permutation,
  // Q[d, h, w] = R[d, 7 - w, h], so trilinear sampling reproduces it exactly.
  torch::manual_seed(2);
  OursNet net(Small());
  net->eval();
  torch::NoGradGuard ng;
  const torch::Tensor vr = torch::rand({1, 4, 8, 8, 8});
  const torch::Tensor vq = vr.transpose(3, 4).flip(4).contiguous();
  const double q = std::acos(-1.0) / 2;
  const std::vector<Mat3> hyps = {RotZ(q), RotZ(-q), Mat3::Identity(), RotX(q), RotY(q)};
  const torch::Tensor s = net->Score(vq, vr, learn::RotationsToTensor(hyps));
  EXPECT_NEAR(s[0].item<double>(), 1.0, 1e-5);
  for (int i = 1; i < 5; ++i) EXPECT_LT(s[i].item<double>(), s[0].item<double>() - 1e-3) << i;
}

TEST(OursModel, QuarterTurnsAboutEachAxisPermuteTheVoxelsExactly) {
  // Voxel (d, h, w) is the point (x, y, z) = (u(w), u(h), u(d)), u(i) = (2i + 1) / 8 - 1, so
  // u(7 - i) = -u(i) and a quarter turn maps the grid onto itself. The rotated volume at p
  // samples the reference at dR^T p:
  //   RotX(90): dR^T p = (x, z, -y)  ->  Q[d, h, w] = R[7 - h, d, w]
  //   RotY(90): dR^T p = (-z, y, x)  ->  Q[d, h, w] = R[w, h, 7 - d]
  //   RotZ(90): dR^T p = (y, -x, z)  ->  Q[d, h, w] = R[d, 7 - w, h]
  torch::manual_seed(4);
  OursNet net(Small());
  torch::NoGradGuard ng;
  const torch::Tensor vr = torch::rand({1, 3, 8, 8, 8});
  const double q = std::acos(-1.0) / 2;
  const Mat3 rots[3] = {RotX(q), RotY(q), RotZ(q)};
  auto a = vr.accessor<float, 5>();
  for (int axis = 0; axis < 3; ++axis) {
    torch::Tensor expect = torch::empty_like(vr);
    auto e = expect.accessor<float, 5>();
    for (int c = 0; c < 3; ++c)
      for (int d = 0; d < 8; ++d)
        for (int h = 0; h < 8; ++h)
          for (int w = 0; w < 8; ++w)
            e[0][c][d][h][w] = axis == 0   ? a[0][c][7 - h][d][w]
                               : axis == 1 ? a[0][c][w][h][7 - d]
                                           : a[0][c][d][7 - w][h];
    const torch::Tensor got = net->Rotate(vr, learn::RotationsToTensor({rots[axis]}));
    EXPECT_LT((got - expect).abs().max().item<double>(), 1e-5) << "axis " << axis;
  }
  const torch::Tensor same = net->Rotate(vr, learn::RotationsToTensor({Mat3::Identity()}));
  EXPECT_LT((same - vr).abs().max().item<double>(), 1e-6);
}

TEST(OursModel, MaskingActsInTrainingOnly) {
  torch::manual_seed(4);
  OursConfig c = Small();
  c.mask_prob = 1.0;
  OursNet net(c);
  torch::NoGradGuard ng;
  net->eval();
  const torch::Tensor a = torch::randn({1, 3, 32, 32}), b = torch::randn({1, 3, 32, 32});
  auto [v1, q1] = net->Volumes(a, b, false);
  auto [v2, q2] = net->Volumes(a, b, false);
  EXPECT_TRUE(torch::equal(v1, v2));
  auto [v3, q3] = net->Volumes(a, b, true);
  const double zero_voxels = (v3.abs().sum(1) == 0).to(torch::kFloat32).mean().item<double>();
  EXPECT_NEAR(zero_voxels, 0.25, 0.1);
}

TEST(OursModel, ConfigRoundTripsAndRejectsInconsistentSizes) {
  OursConfig c = Small();
  EXPECT_EQ(OursConfig::FromJson(c.ToJson()).ToJson(), c.ToJson());
  Json j = c.ToJson();
  j["dim"] = 60;
  EXPECT_THROW(OursConfig::FromJson(j), std::invalid_argument);
  j = c.ToJson();
  j["bogus"] = 1;
  EXPECT_THROW(OursConfig::FromJson(j), std::invalid_argument);
}

}  // namespace
}  // namespace grop::ours

#include "methods/ours/fast_verify.h"

namespace grop::ours {
namespace {

TEST(OursFastVerifier, EqualsTheNaiveRotateThenAggregatePath) {
  torch::manual_seed(5);
  OursNet net(OursConfig{});  // paper sizes: 16 x 8^3 volumes, 384 -> 32 -> 32 aggregation
  net->eval();
  torch::NoGradGuard ng;
  const torch::Tensor vq = torch::randn({1, 16, 8, 8, 8}), vr = torch::randn({1, 16, 8, 8, 8});
  Rng rng(8);
  std::vector<Mat3> hyps = RandomRotations(300, rng);
  hyps[0] = Mat3::Identity();
  hyps[1] = RotZ(std::acos(-1.0) / 2);
  const torch::Tensor rots = learn::RotationsToTensor(hyps);
  const torch::Tensor naive = net->Score(vq, vr, rots, 128);
  const torch::Tensor fast = FastVerifier(net, vq, vr).Score(rots);
  EXPECT_LT((naive - fast).abs().max().item<double>(), 1e-4);
  EXPECT_EQ(naive.argmax().item<int64_t>(), fast.argmax().item<int64_t>());
}

// The recognition test at test-time scale: the query is the reference turned by
// R = RotZ(90) RotX(90), built by the exact voxel permutations of the quarter-turn test (RotX:
// Q[d, h, w] = V[7 - h, d, w], then RotZ: Q[d, h, w] = Q1[d, 7 - w, h]), and R hides among
// 20,000 uniformly random hypotheses. With the aggregation module at its random initial weights,
// the fast verifier scores R highest, at 1 (identical embeddings), and the naive path agrees.
TEST(OursFastVerifier, TheTrueRotationScoresHighestAmongTwentyThousandHypotheses) {
  torch::manual_seed(12);
  OursNet net(OursConfig{});
  net->eval();
  torch::NoGradGuard ng;
  const torch::Tensor vr = torch::randn({1, 16, 8, 8, 8});
  const torch::Tensor q1 = vr.transpose(2, 3).flip(3);
  const torch::Tensor vq = q1.transpose(3, 4).flip(4).contiguous();
  const double q = std::acos(-1.0) / 2;
  Rng rng(13);
  std::vector<Mat3> hyps = RandomRotations(20000, rng);
  const int truth = 12345;
  hyps[truth] = RotZ(q) * RotX(q);
  const torch::Tensor rots = learn::RotationsToTensor(hyps);
  const torch::Tensor fast = FastVerifier(net, vq, vr).Score(rots);
  EXPECT_EQ(fast.argmax().item<int64_t>(), truth);
  EXPECT_NEAR(fast[truth].item<double>(), 1.0, 1e-4);
  // The naive path on the truth and its closest competitors by the fast score.
  const torch::Tensor top = std::get<1>(fast.topk(8));
  const torch::Tensor naive = net->Score(vq, vr, rots.index_select(0, top));
  EXPECT_EQ(top[naive.argmax().item<int64_t>()].item<int64_t>(), truth);
}

// The fast path is compiled per embedding size (16, 32, 64) and scores hypotheses in batches;
// each size must equal the naive path, including a last, partial batch.
TEST(OursFastVerifier, EqualsTheNaivePathForEveryEmbeddingSize) {
  for (int agg_dim : {16, 64}) {
    torch::manual_seed(agg_dim);
    OursConfig c;
    c.agg_dim = agg_dim;
    OursNet net(c);
    net->eval();
    torch::NoGradGuard ng;
    const torch::Tensor vq = torch::randn({1, 16, 8, 8, 8}), vr = torch::randn({1, 16, 8, 8, 8});
    Rng rng(agg_dim);
    const torch::Tensor rots = learn::RotationsToTensor(RandomRotations(37, rng));
    const torch::Tensor naive = net->Score(vq, vr, rots, 64);
    const torch::Tensor fast = FastVerifier(net, vq, vr).Score(rots);
    EXPECT_LT((naive - fast).abs().max().item<double>(), 1e-4) << "agg_dim " << agg_dim;
  }
}

// The ablation without the aggregation module scores the cosine of the raw volumes; its fast
// path (one hypothesis at a time, no tables) equals the naive rotate-then-normalise path.
TEST(OursFastVerifier, WithoutAggregationEqualsTheNaiveRawCosine) {
  for (int channels : {16, 32}) {
    torch::manual_seed(channels);
    OursConfig c;
    c.aggregation = false;
    c.c3d_out = channels;
    OursNet net(c);
    net->eval();
    torch::NoGradGuard ng;
    const torch::Tensor vq = torch::randn({1, channels, 8, 8, 8});
    const torch::Tensor vr = torch::randn({1, channels, 8, 8, 8});
    Rng rng(channels);
    std::vector<Mat3> hyps = RandomRotations(600, rng);
    hyps[5] = Mat3::Identity();
    const torch::Tensor rots = learn::RotationsToTensor(hyps);
    ASSERT_TRUE(FastVerifier::Supports(c));
    const torch::Tensor naive = net->Score(vq, vr, rots, 128);
    const torch::Tensor fast = FastVerifier(net, vq, vr).Score(rots);
    EXPECT_LT((naive - fast).abs().max().item<double>(), 1e-5) << "channels " << channels;
    EXPECT_EQ(naive.argmax().item<int64_t>(), fast.argmax().item<int64_t>());
  }
}

TEST(OursFastVerifier, ScoresAreBitIdenticalWhateverTheThreadCount) {
  torch::manual_seed(6);
  OursNet net(OursConfig{});
  net->eval();
  torch::NoGradGuard ng;
  const torch::Tensor vq = torch::randn({1, 16, 8, 8, 8}), vr = torch::randn({1, 16, 8, 8, 8});
  Rng rng(9);
  const torch::Tensor rots = learn::RotationsToTensor(RandomRotations(1001, rng));
  const FastVerifier fast(net, vq, vr);
  const int before = torch::get_num_threads();
  torch::set_num_threads(1);
  const torch::Tensor one = fast.Score(rots);
  torch::set_num_threads(2);
  const torch::Tensor two = fast.Score(rots);
  torch::set_num_threads(before);
  EXPECT_TRUE(torch::equal(one, two));
}

// The training path's scores and gradients: FastTrainScores against the paper's path
// (OursNet::BatchScores: every reference volume rotated by grid sampling, then embedded), for a
// batch of two pairs with their own hypotheses, at every embedding size the
// fast path admits. The gradients reach both volumes and both aggregation convs.
struct ScoresAndGrads {
  torch::Tensor scores;
  std::vector<torch::Tensor> grads;  // vr, vq, agg1 weight and bias, agg2 weight and bias
};

ScoresAndGrads TrainScoresOf(OursNet& net, const torch::Tensor& vr0, const torch::Tensor& vq0,
                             const torch::Tensor& rots, bool fast) {
  const torch::Tensor vr = vr0.clone().requires_grad_(true), vq = vq0.clone().requires_grad_(true);
  net->zero_grad();
  const torch::Tensor scores =
      fast ? FastTrainScores(net, vr, vq, rots) : net->BatchScores(vr, vq, rots);
  // A loss that weighs every score differently, so that each hypothesis's gradient counts.
  const torch::Tensor w = torch::linspace(-1, 2, scores.numel()).view(scores.sizes());
  (scores * w).sum().backward();
  return {scores.detach(),
          {vr.grad(), vq.grad(), net->agg1->weight.grad().clone(), net->agg1->bias.grad().clone(),
           net->agg2->weight.grad().clone(), net->agg2->bias.grad().clone()}};
}

double RelativeError(const torch::Tensor& a, const torch::Tensor& b) {
  return (a - b).abs().max().item<double>() / std::max(1e-12, b.abs().max().item<double>());
}

TEST(OursFastTrainScores, EqualTheGridPathAndItsGradientsForEveryEmbeddingSize) {
  for (int agg_dim : {16, 32, 64}) {
    torch::manual_seed(agg_dim + 1);
    OursConfig c;
    c.agg_dim = agg_dim;
    OursNet net(c);
    const torch::Tensor vq = torch::randn({2, 16, 8, 8, 8}), vr = torch::randn({2, 16, 8, 8, 8});
    Rng rng(agg_dim);
    std::vector<Mat3> hyps = RandomRotations(2 * 37, rng);
    hyps[0] = Mat3::Identity();
    hyps[40] = RotZ(std::acos(-1.0) / 2);
    const torch::Tensor rots = learn::RotationsToTensor(hyps).view({2, 37, 3, 3});
    const ScoresAndGrads grid = TrainScoresOf(net, vr, vq, rots, false);
    {
      // The batched grid path is the per-pair one the tests above pin down.
      torch::NoGradGuard ng;
      for (int64_t i = 0; i < 2; ++i)
        EXPECT_LT(
            (grid.scores[i] - net->Score(vq.slice(0, i, i + 1), vr.slice(0, i, i + 1), rots[i]))
                .abs()
                .max()
                .item<double>(),
            1e-5);
    }
    const ScoresAndGrads fast = TrainScoresOf(net, vr, vq, rots, true);
    ASSERT_EQ(fast.scores.sizes(), grid.scores.sizes());
    EXPECT_LT((fast.scores - grid.scores).abs().max().item<double>(), 1e-4) << agg_dim;
    const char* names[] = {"vr", "vq", "agg1.weight", "agg1.bias", "agg2.weight", "agg2.bias"};
    for (size_t i = 0; i < grid.grads.size(); ++i) {
      ASSERT_TRUE(fast.grads[i].defined()) << names[i];
      EXPECT_GT(grid.grads[i].abs().max().item<double>(), 0) << names[i];
      EXPECT_LT(RelativeError(fast.grads[i], grid.grads[i]), 1e-4)
          << "agg_dim " << agg_dim << ", gradient of " << names[i];
    }
  }
}

TEST(OursFastTrainScores, ScoresAndGradientsAreBitIdenticalWhateverTheThreadCount) {
  torch::manual_seed(12);
  OursNet net(OursConfig{});
  const torch::Tensor vq = torch::randn({3, 16, 8, 8, 8}), vr = torch::randn({3, 16, 8, 8, 8});
  Rng rng(13);
  const torch::Tensor rots =
      learn::RotationsToTensor(RandomRotations(3 * 101, rng)).view({3, 101, 3, 3});
  const int before = torch::get_num_threads();
  torch::set_num_threads(1);
  const ScoresAndGrads one = TrainScoresOf(net, vr, vq, rots, true);
  torch::set_num_threads(3);
  const ScoresAndGrads three = TrainScoresOf(net, vr, vq, rots, true);
  torch::set_num_threads(before);
  EXPECT_TRUE(torch::equal(one.scores, three.scores));
  // grads[0] is the scatter's own sums; the rest come through the autograd ops around it.
  const char* names[] = {"vr", "vq", "agg1.weight", "agg1.bias", "agg2.weight", "agg2.bias"};
  for (size_t i = 0; i < one.grads.size(); ++i)
    EXPECT_TRUE(torch::equal(one.grads[i], three.grads[i])) << "gradient of " << names[i];
}

TEST(OursFastTrainScores, RefusesTheAblationWithoutAggregation) {
  OursConfig c;
  c.aggregation = false;
  OursNet net(c);
  const torch::Tensor v = torch::randn({1, 16, 8, 8, 8});
  EXPECT_THROW(FastTrainScores(net, v, v, torch::eye(3).view({1, 1, 3, 3})), std::invalid_argument);
}

}  // namespace
}  // namespace grop::ours

namespace grop::ours {
namespace {

// TurnQueries' quarter turn is cv::rotate's clockwise quarter turn, and a general turn moves a
// point as RotZ(theta) moves its camera ray about the tensor's centre (x right, y down).
TEST(OursTurns, QuarterTurnsAreClockwisePermutationsAndOtherTurnsFollowRotZ) {
  const torch::Tensor q = torch::randn({2, 3, 16, 16});
  const torch::Tensor t4 = TurnQueries(q, 4);
  ASSERT_EQ(t4.sizes(), (std::vector<int64_t>{8, 3, 16, 16}));
  EXPECT_TRUE(t4.slice(0, 0, 2).equal(q));  // turn 0 is the query itself
  // Clockwise on screen: the pixel right of the centre goes below it.
  torch::Tensor dot = -torch::ones({1, 1, 32, 32});
  dot[0][0][15][24] = 1.0;  // row 15, column 24: right of the centre (15.5, 15.5)
  const torch::Tensor d4 = TurnQueries(dot, 4);
  EXPECT_EQ(d4[1][0][24][16].item<float>(), 1.0f);  // quarter turn: (24, 15) -> (16, 24)
  EXPECT_EQ(d4[2][0][16][7].item<float>(), 1.0f);   // half turn: (24, 15) -> (7, 16)
  // An eighth turn by bilinear sampling: the brightest pixel is where RotZ(45) sends the dot.
  const torch::Tensor d8 = TurnQueries(dot, 8)[1][0];
  const int64_t at = d8.argmax().item<int64_t>();
  const double th = M_PI / 4, dx = 24 - 15.5, dy = 15 - 15.5;
  EXPECT_NEAR(at % 32, 15.5 + std::cos(th) * dx - std::sin(th) * dy, 1.0);
  EXPECT_NEAR(at / 32, 15.5 + std::sin(th) * dx + std::cos(th) * dy, 1.0);
  // Outside the turned square reads as the crops' padding (-1 in normalised units).
  EXPECT_EQ(d8[0][0].item<float>(), -1.0f);
  EXPECT_THROW(OursConfig::FromJson({{"turns", 0}}), std::invalid_argument);
}

// The pretrained encoder option: XFeat's map pooled to 8 x 8 cells of 64 channels, unit norm x 8
// per cell; inconsistent sizes are refused by name.
TEST(OursXFeatEncoder, GivesPooledUnitCellsAndRefusesInconsistentSizes) {
  OursConfig c;
  c.encoder = "xfeat";
  c.input_size = 256;
  c.enc_channels = 64;
  c.freeze_encoder = true;
  c.blocks = 1;
  c.Check();
  CnnEncoder enc(c);
  const torch::Tensor f = enc(torch::randn({2, 3, 256, 256}));
  EXPECT_EQ(f.sizes(), (std::vector<int64_t>{2, 64, 8, 8}));
  EXPECT_NEAR(f.norm(2, 1).mean().item<double>(), 8.0, 1e-4);
  EXPECT_FALSE(f.requires_grad());  // frozen: no graph through XFeat
  for (const auto& p : enc->parameters()) EXPECT_FALSE(p.requires_grad());
  OursNet net(c);
  auto [vr, vq] =
      net->Volumes(torch::randn({1, 3, 256, 256}), torch::randn({1, 3, 256, 256}), false);
  EXPECT_EQ(vr.sizes(), (std::vector<int64_t>{1, 16, 8, 8, 8}));
  OursConfig bad = c;
  bad.enc_channels = 256;
  EXPECT_THROW(bad.Check(), std::invalid_argument);
  bad = c;
  bad.input_size = 200;
  EXPECT_THROW(bad.Check(), std::invalid_argument);
  bad = c;
  bad.encoder = "midas";
  EXPECT_THROW(bad.Check(), std::invalid_argument);
}

}  // namespace
}  // namespace grop::ours
