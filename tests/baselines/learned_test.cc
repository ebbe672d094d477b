// The learned baselines (RelPose, regression): their building blocks against hand computations,
// training on a tiny drawn set, save/load, determinism, and the methods loading shipped weights.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "baselines/learned/regress.h"
#include "baselines/learned/relpose.h"
#include "baselines/learned/turn_back.h"
#include "grop/error.h"
#include "grop/files.h"
#include "grop/learn/data.h"
#include "grop/learn/tensor.h"
#include "grop/method_registry.h"
#include "grop/random.h"
#include "app/torch_methods.h"
#include "grop/torch_module.h"
#include "grop/view_loader.h"
#include "grop/virtual_camera.h"
#include "methods/ours_test_util.h"
#include "test_util.h"

namespace grop::baselines {
namespace {

namespace fs = std::filesystem;

PairEncoderConfig TinyPair(const std::string& encoder = "cnn") {
  PairEncoderConfig p;
  p.encoder = encoder;
  p.backbone = testing::TinyOursConfig();
  return p;
}

RelPoseConfig TinyRelPose(const std::string& encoder = "cnn") {
  RelPoseConfig c;
  c.pair = TinyPair(encoder);
  c.embed_dim = 32;
  c.train_queries = 256;
  c.val_rotations = 512;
  return c;
}

RegressConfig TinyRegress() {
  RegressConfig c;
  c.pair = TinyPair();
  c.hidden = 32;
  return c;
}

learn::Batch TinyBatch(const fs::path& root, std::vector<size_t> idx, bool augment = false) {
  const PairList list = testing::BoxPairs(root, 2);
  learn::DataOptions d;
  d.crop_size = 64;
  d.input_size = 32;
  d.augment = augment;
  return learn::PairData(list, d).Make(idx, 0);
}

TEST(RelPoseEncoding, EqualsAHandComputation) {
  const Mat3 r = RotZ(0.3) * RotX(-1.1);
  const torch::Tensor pe = RotationPositionalEncoding(learn::RotationsToTensor({r}), 3)[0];
  ASSERT_EQ(pe.size(0), 9 * 2 * 3);
  for (int e = 0; e < 9; ++e)
    for (int k = 0; k < 3; ++k) {
      const double x = r(e / 3, e % 3) * std::pow(2.0, k);
      EXPECT_NEAR(pe[e * 6 + k].item<double>(), std::sin(x), 1e-6) << e << " " << k;
      EXPECT_NEAR(pe[e * 6 + 3 + k].item<double>(), std::cos(x), 1e-6) << e << " " << k;
    }
}

TEST(RelPoseHead, EnergyMlpEqualsAHandComputation) {
  // One hidden layer of width 2 with known weights:
  // score = w_o . lrelu(W_h lrelu(e_img + e_rot) + b_h) + b_o, lrelu(x) = max(x, 0.01 x).
  RelPoseConfig c = TinyRelPose();
  c.embed_dim = 2;
  c.layers = 1;
  RelPoseNet net(c);
  torch::NoGradGuard ng;
  auto& h = *net->hidden[0]->as<torch::nn::Linear>();
  h.weight.copy_(torch::tensor({{1.0f, -2.0f}, {0.5f, 3.0f}}));
  h.bias.copy_(torch::tensor({0.1f, -0.2f}));
  net->out->weight.copy_(torch::tensor({{2.0f, -1.0f}}));
  net->out->bias.copy_(torch::tensor({0.3f}));
  const torch::Tensor pair_e = torch::tensor({{0.5f, -1.0f}});
  const torch::Tensor rot_e = torch::tensor({{0.2f, 0.4f}, {-1.0f, 2.0f}});
  const torch::Tensor s = net->Scores(pair_e, rot_e);
  auto lrelu = [](double x) { return x > 0 ? x : 0.01 * x; };
  const double in[2][2] = {{0.7, -0.6}, {-0.5, 1.0}};
  for (int m = 0; m < 2; ++m) {
    const double a0 = lrelu(in[m][0]), a1 = lrelu(in[m][1]);
    const double h0 = lrelu(1.0 * a0 - 2.0 * a1 + 0.1), h1 = lrelu(0.5 * a0 + 3.0 * a1 - 0.2);
    EXPECT_NEAR(s[0][m].item<double>(), 2.0 * h0 - 1.0 * h1 + 0.3, 1e-5) << m;
  }
}

TEST(RelPoseObjective, NllOfTheGroundTruthEntry) {
  const torch::Tensor s = torch::tensor({{1.0f, 2.0f, 3.0f}, {0.0f, -1.0f, 0.5f}});
  const double l0 = -std::log(std::exp(1.0) / (std::exp(1.0) + std::exp(2.0) + std::exp(3.0)));
  const double l1 = -std::log(1.0 / (1.0 + std::exp(-1.0) + std::exp(0.5)));
  EXPECT_NEAR(RelPoseNll(s).item<double>(), (l0 + l1) / 2, 1e-5);
}

TEST(Regress6D, OutputIsAlwaysARotation) {
  torch::manual_seed(3);
  const torch::Tensor r = Rotation6D(torch::randn({200, 6}) * 5);
  for (int64_t i = 0; i < r.size(0); ++i) {
    std::string why;
    EXPECT_TRUE(IsRotation(learn::TensorToRotation(r[i]), 1e-4, &why)) << i << ": " << why;
  }
  // The first two columns of a rotation are a fixed point.
  const Mat3 q = RotX(0.4) * RotY(-2.0);
  const torch::Tensor q6 = torch::tensor({float(q(0, 0)), float(q(1, 0)), float(q(2, 0)),
                                          float(q(0, 1)), float(q(1, 1)), float(q(2, 1))});
  EXPECT_LT(GeodesicAngleDeg(learn::TensorToRotation(Rotation6D(q6.unsqueeze(0))[0]), q), 1e-3);
}

TEST(RegressObjective, GeodesicLossIsTheAngle) {
  const torch::Tensor a = learn::RotationsToTensor({RotZ(0.5), RotX(0.0)});
  const torch::Tensor b = learn::RotationsToTensor({RotZ(0.2), RotY(1.0)});
  EXPECT_NEAR(GeodesicLoss(a, b).item<double>(), (0.3 + 1.0) / 2, 1e-4);
}

// Fits one batch for 30 steps: the loss falls by at least `factor`.
template <typename Learned, typename Config>
void ExpectLossFalls(const Config& c, const learn::Batch& b, double factor) {
  torch::manual_seed(0);
  Learned model(c);
  const auto [first, last] = testing::FitOneBatch(model, b, 30);
  EXPECT_LT(last, factor * first) << "first " << first << " last " << last;
}

TEST(LearnedBaselines, AFewTrainingStepsLowerTheLoss) {
  testing::TempDir tmp;
  const learn::Batch b = TinyBatch(tmp.path(), {0, 3, 5, 8, 11, 13});
  ExpectLossFalls<RelPoseLearned>(TinyRelPose(), b, 0.8);
  ExpectLossFalls<RegressLearned>(TinyRegress(), b, 0.8);
}

// RelPose with sampled positives, each held above the negatives (objective.positive_samples):
// the loss is finite, falls on one batch, and reaches every parameter.
TEST(LearnedBaselines, RelPoseWithSampledPositivesTrains) {
  testing::TempDir tmp;
  const learn::Batch b = TinyBatch(tmp.path(), {0, 3, 5, 8, 11, 13});
  RelPoseConfig c = TinyRelPose();
  c.positive_samples = 4;
  ExpectLossFalls<RelPoseLearned>(c, b, 0.8);
  torch::manual_seed(0);
  RelPoseLearned model(c);
  model.Loss(b).backward();
  for (const auto& p : model.module().named_parameters())
    if (p.value().requires_grad()) {
      ASSERT_TRUE(p.value().grad().defined()) << p.key();
      EXPECT_GT(p.value().grad().abs().sum().item<double>(), 0.0) << p.key();
    }
}

// RelPose with negatives near the ground truth and near the batch's other ground truths
// (objective.near_fraction, peer_fraction): with RelPose's exact ground truth and with sampled
// positives the loss is finite and falls on one batch (more slowly than with uniform queries:
// the near ones are harder to tell from the ground truth).
TEST(LearnedBaselines, RelPoseWithHardNegativesTrains) {
  testing::TempDir tmp;
  const learn::Batch b = TinyBatch(tmp.path(), {0, 3, 5, 8, 11, 13});
  RelPoseConfig c = TinyRelPose();
  c.near_fraction = 0.25;
  c.peer_fraction = 0.25;
  c.near_deg = 30;
  ExpectLossFalls<RelPoseLearned>(c, b, 0.9);
  c.positive_samples = 4;
  ExpectLossFalls<RelPoseLearned>(c, b, 0.9);

  // The shares reach the loss: the same weights on the same batch give another loss with the
  // hard negatives than with uniform queries alone.
  RelPoseConfig uniform = c;
  uniform.near_fraction = uniform.peer_fraction = 0;
  torch::manual_seed(0);
  RelPoseLearned hard_model(c);
  torch::manual_seed(0);
  RelPoseLearned uniform_model(uniform);
  EXPECT_NE(hard_model.Loss(b).item<double>(), uniform_model.Loss(b).item<double>());
}

TEST(LearnedBaselines, RelPoseStarOnTheOursBackboneTrains) {
  testing::TempDir tmp;
  const learn::Batch b = TinyBatch(tmp.path(), {0, 3, 5, 8});
  ExpectLossFalls<RelPoseLearned>(TinyRelPose("ours"), b, 0.9);
}

// RelPose* pools each 3D volume before its first layer (volume_pool^3 voxels): the pair feature
// of c3d_out x (S / pool)^3 per view is what the network sees, and a pool that does not divide
// the volume is refused by name.
TEST(LearnedBaselines, RelPoseStarPoolsTheVolumesToTheDeclaredFeatureSize) {
  testing::TempDir tmp;
  const learn::Batch b = TinyBatch(tmp.path(), {0, 3});
  for (int pool : {1, 2, 4}) {
    PairEncoderConfig p = TinyPair("ours");
    p.volume_pool = pool;
    const int s = p.backbone.feature_size / pool;
    EXPECT_EQ(p.FeatureDim(), 2 * p.backbone.c3d_out * s * s * s);
    PairEncoder enc(p);
    enc->eval();
    torch::NoGradGuard ng;
    EXPECT_EQ(enc->forward(b.ref, b.qry).sizes(), (std::vector<int64_t>{2, p.FeatureDim()}));
    EXPECT_EQ(PairEncoderConfig::FromJson(p.ToJson()).volume_pool, pool);
  }
  PairEncoderConfig bad = TinyPair("ours");
  bad.volume_pool = 3;
  try {
    bad.Check();
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("volume_pool"), std::string::npos) << e.what();
  }
}

// encoder=xfeat: the pretrained XFeat of nets/ (its 64-channel cells pooled to feature_size)
// through a learned stride-2 conv, flattened, not pooled away; XFeat frozen when asked, and the
// backbone's image encoder is XFeat by implication (FromJson), so the two cannot disagree.
TEST(LearnedBaselines, TheXFeatEncoderKeepsTheCellLayoutAndTrainsItsAdapter) {
  PairEncoderConfig p;
  p.encoder = "xfeat";
  p.backbone.encoder = "xfeat";
  p.backbone.input_size = 64;  // XFeat cells 8 x 8 = feature_size, no pooling
  p.backbone.enc_channels = 64;
  p.backbone.freeze_encoder = true;
  EXPECT_EQ(p.FeatureDim(), 2 * kXFeatAdapterChannels * 4 * 4);
  PairEncoder enc(p);
  const torch::Tensor f = enc->forward(torch::randn({2, 3, 64, 64}), torch::randn({2, 3, 64, 64}));
  EXPECT_EQ(f.sizes(), (std::vector<int64_t>{2, p.FeatureDim()}));
  f.sum().backward();
  for (const auto& w : enc->OtherParameters()) EXPECT_TRUE(w.grad().defined());
  for (const auto& w : enc->EncoderParameters()) EXPECT_FALSE(w.grad().defined());
  Json j = p.ToJson();
  j["backbone"]["encoder"] = "cnn";
  EXPECT_EQ(PairEncoderConfig::FromJson(j).backbone.encoder, "xfeat");
}

// pair_feature=correlation: the cosines of every reference cell with every cell of the query
// turned back by each quarter turn. A query that is the reference turned by 90 degrees (rot90:
// exact on the pixel grid) gives, in its quarter-turn block, exactly the self pair's unturned
// block, whose diagonal is 1 (each cell against itself).
TEST(LearnedBaselines, TheCorrelationFeatureUndoesQuarterTurnsOfTheQuery) {
  testing::TempDir tmp;
  const learn::Batch b = TinyBatch(tmp.path(), {0, 3});
  PairEncoderConfig p = TinyPair("cnn");
  p.pair_feature = "correlation";
  const int64_t cells = p.backbone.feature_size * p.backbone.feature_size;
  EXPECT_EQ(p.FeatureDim(), 4 * cells * cells);
  PairEncoder enc(p);
  enc->eval();
  torch::NoGradGuard ng;
  const torch::Tensor self = enc->forward(b.ref, b.ref).view({2, 4, cells, cells});
  const torch::Tensor turned =
      enc->forward(b.ref, torch::rot90(b.ref, 1, {2, 3})).view({2, 4, cells, cells});
  EXPECT_TRUE(torch::allclose(turned.select(1, 1), self.select(1, 0), 1e-5, 1e-5));
  EXPECT_TRUE(
      torch::allclose(self.select(1, 0).diagonal(0, 1, 2), torch::ones({2, cells}), 1e-5, 1e-5));
  EXPECT_LE(self.abs().max().item<float>(), 1.0f + 1e-5f);
  // Half turns: the blocks of 0 and 180 degrees only.
  p.corr_turns = 2;
  PairEncoder half(p);
  half->eval();
  const torch::Tensor h =
      half->forward(b.ref, torch::rot90(b.ref, 2, {2, 3})).view({2, 2, cells, cells});
  EXPECT_TRUE(
      torch::allclose(h.select(1, 1).diagonal(0, 1, 2), torch::ones({2, cells}), 1e-5, 1e-5));
}

// pair_feature=matches from the cosines of pair_feature=correlation, by hand: per reference cell
// and turn, the cell centres' mean (x, y in [-1, 1], x along the row) weighted by
// exp(cosine / temperature), then the best cosine.
TEST(LearnedBaselines, TheMatchFeatureIsTheCosinesExpectedMatchPositionAndBest) {
  testing::TempDir tmp;
  const learn::Batch b = TinyBatch(tmp.path(), {0, 3});
  PairEncoderConfig p = TinyPair("cnn");
  p.pair_feature = "correlation";
  torch::manual_seed(3);
  PairEncoder corr(p);
  p.pair_feature = "matches";
  p.match_temperature = 0.2;
  torch::manual_seed(3);
  PairEncoder match(p);  // same seed: the same CNN weights
  corr->eval();
  match->eval();
  torch::NoGradGuard ng;
  const int64_t n = p.backbone.feature_size, cells = n * n;
  EXPECT_EQ(p.FeatureDim(), 4 * cells * 3);
  const torch::Tensor c = corr->forward(b.ref, b.qry).view({2, 4, cells, cells}).to(torch::kDouble);
  const torch::Tensor m = match->forward(b.ref, b.qry).view({2, 4, cells, 3});
  for (int64_t pair : {0, 1})
    for (int64_t turn : {0, 2})
      for (int64_t i : {int64_t{0}, cells / 2 + 1, cells - 1}) {
        double w = 0, x = 0, y = 0, best = -2;
        for (int64_t j = 0; j < cells; ++j) {
          const double cos = c[pair][turn][i][j].item<double>();
          const double e = std::exp(cos / 0.2);
          w += e;
          x += e * ((j % n + 0.5) * 2.0 / n - 1.0);
          y += e * ((j / n + 0.5) * 2.0 / n - 1.0);
          best = std::max(best, cos);
        }
        EXPECT_NEAR(m[pair][turn][i][0].item<double>(), x / w, 1e-5);
        EXPECT_NEAR(m[pair][turn][i][1].item<double>(), y / w, 1e-5);
        EXPECT_NEAR(m[pair][turn][i][2].item<double>(), best, 1e-5);
      }
}

// regress head=turns: turning the query by a further quarter turn (RotZ(90 degrees), clockwise on
// screen) moves each block's input to its neighbour, so the answer is the same rotation with that
// turn composed: R' = RotZ(90) R, whatever the weights.
TEST(LearnedBaselines, TheTurnsHeadAnswersAQuarterTurnedQueryWithTheTurnComposed) {
  testing::TempDir tmp;
  const learn::Batch b = TinyBatch(tmp.path(), {0, 3});
  RegressConfig c = TinyRegress();
  c.pair.pair_feature = "matches";
  c.head = "turns";
  torch::manual_seed(5);
  RegressNet net(c);
  net->eval();
  torch::NoGradGuard ng;
  const torch::Tensor r = net->forward(b.ref, b.qry);
  const torch::Tensor turned = net->forward(b.ref, torch::rot90(b.qry, 1, {3, 2}));
  const torch::Tensor rz = learn::RotationsToTensor({RotZ(RadFromDeg(90))});
  EXPECT_TRUE(torch::allclose(turned, torch::matmul(rz, r), 1e-4, 1e-4))
      << turned << torch::matmul(rz, r);
  RegressConfig bad = TinyRegress();
  bad.head = "turns";  // on the concatenated features: no blocks
  EXPECT_THROW(bad.Check(), std::invalid_argument);
}

// Both heads train on the cells' comparisons (relpose on the cosines, regress on the matches);
// on XFeat there is no adapter and nothing in the encoder takes a gradient.
TEST(LearnedBaselines, BothHeadsTrainOnTheCorrelationFeature) {
  testing::TempDir tmp;
  const learn::Batch b = TinyBatch(tmp.path(), {0, 3, 5, 8});
  RelPoseConfig r = TinyRelPose();
  r.pair.pair_feature = "correlation";
  RegressConfig g = TinyRegress();
  g.pair.pair_feature = "matches";
  torch::manual_seed(0);
  RelPoseLearned relpose(r);
  RegressLearned regress(g);
  for (learn::LearnedModel* m : std::vector<learn::LearnedModel*>{&relpose, &regress}) {
    torch::optim::Adam opt(m->module().parameters(), torch::optim::AdamOptions(3e-3));
    const double first = m->Loss(b).item<double>();
    double last = first;
    for (int i = 0; i < 30; ++i) {
      opt.zero_grad();
      const torch::Tensor loss = m->Loss(b);
      loss.backward();
      opt.step();
      last = loss.item<double>();
    }
    EXPECT_LT(last, first);
  }
  PairEncoderConfig x;
  x.encoder = "xfeat";
  x.pair_feature = "correlation";
  x.backbone.encoder = "xfeat";
  x.backbone.input_size = 64;
  x.backbone.enc_channels = 64;
  x.backbone.freeze_encoder = true;
  PairEncoder enc(x);
  EXPECT_TRUE(enc->OtherParameters().empty());
  EXPECT_FALSE(
      enc->forward(torch::randn({1, 3, 64, 64}), torch::randn({1, 3, 64, 64})).requires_grad());
}

// Turning a crop about its centre moves camera-frame points by RotZ(deg): a pixel right of the
// centre goes below it for +90 degrees (x right, y down), and back for -90.
TEST(TurnBack, TurningACropAboutItsCentreFollowsRotZ) {
  cv::Mat crop(33, 33, CV_8UC3, cv::Scalar::all(0));
  crop.at<cv::Vec3b>(16, 26) = cv::Vec3b(255, 255, 255);  // (u, v) = (26, 16): 10 px right
  const cv::Mat turned = TurnCropAboutCentre(crop, 90.0);
  EXPECT_EQ(turned.at<cv::Vec3b>(26, 16), cv::Vec3b(255, 255, 255));  // 10 px below
  EXPECT_EQ(turned.at<cv::Vec3b>(16, 26), cv::Vec3b(0, 0, 0));
  const cv::Mat back = TurnCropAboutCentre(turned, -90.0);
  EXPECT_EQ(cv::norm(back, crop, cv::NORM_INF), 0.0);
}

// Each pass predicts on the original query crop turned back by the current answer's in-plane
// angle and composes the answer with that turn; 0 passes return the first answer unchanged.
TEST(TurnBack, EachPassTurnsTheQueryBackAndComposesTheTurn) {
  cv::Mat query(32, 32, CV_8UC3);
  cv::randu(query, cv::Scalar::all(0), cv::Scalar::all(255));
  const Mat3 first = RotZ(0.9) * RotX(0.3), residual = RotY(0.1) * RotZ(-0.05);
  std::vector<cv::Mat> seen;
  const auto predict = [&](const cv::Mat& q) {
    seen.push_back(q.clone());
    return residual;
  };
  EXPECT_EQ(RefineByTurningBack(query, first, 0, predict), first);
  EXPECT_TRUE(seen.empty());
  const Mat3 r2 = RefineByTurningBack(query, first, 2, predict);
  ASSERT_EQ(seen.size(), 2u);
  const double phi1 = NearestInplaneAngle(first);
  const Mat3 r1 = RotZ(phi1) * residual;
  const double phi2 = NearestInplaneAngle(r1);
  EXPECT_LT((r2 - RotZ(phi2) * residual).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(cv::norm(seen[0], TurnCropAboutCentre(query, -DegFromRad(phi1)), cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(seen[1], TurnCropAboutCentre(query, -DegFromRad(phi2)), cv::NORM_INF), 0.0);

  // With a spread, one pass answers three turned-back queries and averages the composed answers.
  seen.clear();
  const Mat3 e = RefineByTurningBack(query, first, 1, predict, 10.0);
  ASSERT_EQ(seen.size(), 3u);
  Mat3 sum = Mat3::Zero();
  for (int k = 0; k < 3; ++k) {
    const double a = phi1 + RadFromDeg(10.0 * (k - 1));
    EXPECT_EQ(cv::norm(seen[k], TurnCropAboutCentre(query, -DegFromRad(a)), cv::NORM_INF), 0.0);
    sum += RotZ(a) * residual;
  }
  EXPECT_LT((e - NearestRotation(sum)).cwiseAbs().maxCoeff(), 1e-12);
  // A constant answer turned by -10, 0, +10 degrees averages to the middle one.
  EXPECT_LT((e - RotZ(phi1) * residual).cwiseAbs().maxCoeff(), 1e-12);
}

// The turns of a pass are evenly spaced from -spread to +spread; 3 are exactly -s, 0, +s, and no
// spread or one turn is the answer's own angle alone. Five turns answer five turned queries.
TEST(TurnBack, TurnsAreEvenlySpacedAcrossTheSpread) {
  EXPECT_EQ(TurnBackOffsetsDeg(0.0, 5), std::vector<double>{0.0});
  EXPECT_EQ(TurnBackOffsetsDeg(20.0, 1), std::vector<double>{0.0});
  EXPECT_EQ(TurnBackOffsetsDeg(20.0), (std::vector<double>{-20.0, 0.0, 20.0}));
  EXPECT_EQ(TurnBackOffsetsDeg(20.0, 5), (std::vector<double>{-20.0, -10.0, 0.0, 10.0, 20.0}));

  cv::Mat query(32, 32, CV_8UC3);
  cv::randu(query, cv::Scalar::all(0), cv::Scalar::all(255));
  const Mat3 first = RotZ(-1.2) * RotY(0.4);
  int calls = 0;
  // An answer that depends on the turned crop (its mean grey level), so that the mean is not
  // that of one repeated rotation.
  const auto predict = [&](const cv::Mat& q) {
    ++calls;
    return Mat3(RotX(cv::mean(q)[0] / 255.0));
  };
  const Mat3 r5 = RefineByTurningBack(query, first, 1, predict, 20.0, 5);
  EXPECT_EQ(calls, 5);
  const double phi = NearestInplaneAngle(first);
  Mat3 sum = Mat3::Zero();
  for (double d : {-20.0, -10.0, 0.0, 10.0, 20.0}) {
    const double a = phi + RadFromDeg(d);
    sum += RotZ(a) * RotX(cv::mean(TurnCropAboutCentre(query, -DegFromRad(a)))[0] / 255.0);
  }
  EXPECT_LT((r5 - NearestRotation(sum)).cwiseAbs().maxCoeff(), 1e-12);
  // One turn with a spread is the plain pass.
  calls = 0;
  EXPECT_EQ(RefineByTurningBack(query, first, 1, predict, 20.0, 1),
            RefineByTurningBack(query, first, 1, predict));
  EXPECT_EQ(calls, 2);
}

// relpose and regress declare the three turn-back options alike (one spec list), with their
// defaults (1 pass, spread 20, 3 turns), and the reader returns what was set.
TEST(TurnBack, RelposeAndRegressDeclareTheSameOptionsAndReadThem) {
  // The two methods' turn-back options, compared with each other (not with Specs(), which both
  // call): same names, types, defaults, ranges and help.
  const auto turn_back_specs = [](const MethodInfo& info) {
    std::vector<OptionSpec> out;
    for (const OptionSpec& s : info.options)
      if (s.name.rfind("turn_back", 0) == 0 && s.name != "turn_back_fuse") out.push_back(s);
    return out;
  };
  const std::vector<OptionSpec> r = turn_back_specs(RelPoseMethodInfo());
  const std::vector<OptionSpec> g = turn_back_specs(RegressMethodInfo());
  ASSERT_EQ(r.size(), 3u);
  ASSERT_EQ(g.size(), 3u);
  for (size_t i = 0; i < r.size(); ++i) {
    EXPECT_EQ(r[i].name, g[i].name);
    EXPECT_EQ(r[i].type, g[i].type) << r[i].name;
    EXPECT_EQ(r[i].default_value, g[i].default_value) << r[i].name;
    EXPECT_EQ(r[i].min, g[i].min) << r[i].name;
    EXPECT_EQ(r[i].max, g[i].max) << r[i].name;
    EXPECT_EQ(r[i].help, g[i].help) << r[i].name;
  }
  for (const MethodInfo& info : {RelPoseMethodInfo(), RegressMethodInfo()}) {
    Options o(info.name, info.options);
    const TurnBackOptions d = TurnBackOptions::Read(o);
    EXPECT_EQ(d.passes, 1) << info.name;
    EXPECT_EQ(d.spread_deg, 20.0) << info.name;
    EXPECT_EQ(d.turns, 3) << info.name;
    o.SetFromString("turn_back=2");
    o.SetFromString("turn_back_spread=7.5");
    o.SetFromString("turn_back_turns=5");
    const TurnBackOptions t = TurnBackOptions::Read(o);
    EXPECT_EQ(t.passes, 2) << info.name;
    EXPECT_EQ(t.spread_deg, 7.5) << info.name;
    EXPECT_EQ(t.turns, 5) << info.name;
    // The ranges: up to 8 passes, a spread within 90 degrees, 1 to 9 turns.
    for (const char* ok : {"turn_back=0", "turn_back=8", "turn_back_spread=0",
                           "turn_back_spread=90", "turn_back_turns=1", "turn_back_turns=9"})
      EXPECT_NO_THROW(o.SetFromString(ok)) << info.name << " " << ok;
    for (const char* bad : {"turn_back=-1", "turn_back=9", "turn_back_spread=-1",
                            "turn_back_spread=90.5", "turn_back_turns=0", "turn_back_turns=10"})
      EXPECT_THROW(o.SetFromString(bad), UsageError) << info.name << " " << bad;
  }
}

TEST(LearnedBaselines, SameSeedSameWeights) {
  testing::TempDir tmp;
  const learn::Batch b = TinyBatch(tmp.path(), {0, 3, 5, 8}, true);
  auto train = [&] {
    torch::manual_seed(7);
    RelPoseLearned model(TinyRelPose());
    return testing::WeightsAfterThreeSteps(model, b);
  };
  testing::ExpectSameTensors(train(), train());
}

TEST(LearnedBaselines, SaveLoadGivesIdenticalOutputs) {
  testing::TempDir tmp;
  const learn::Batch b = TinyBatch(tmp / "data", {0, 3});
  torch::manual_seed(1);
  RegressNet a(TinyRegress());
  RegressNet c(TinyRegress());  // other random weights
  a->eval();
  c->eval();
  learn::SaveWeights(*a, tmp / "w.pt", false);
  learn::LoadWeights(*c, tmp / "w.pt");
  torch::NoGradGuard ng;
  EXPECT_TRUE(torch::equal(a->forward(b.ref, b.qry), c->forward(b.ref, b.qry)));
  // Weights of another configuration are a clear error naming the file.
  RegressConfig other = TinyRegress();
  other.hidden = 16;
  RegressNet d(other);
  EXPECT_THROW(learn::LoadWeights(*d, tmp / "w.pt"), FormatError);
}

TEST(LearnedBaselines, TrainedWeightsRunAsMethods) {
  testing::TempDir tmp;
  testing::TinySplit data(tmp / "data");
  const PairInput& in = data.first_val;
  learn::TrainOptions o = testing::TinySplit::Options(4, 2, tmp / "relpose");
  RelPoseLearned relpose(TinyRelPose());
  learn::Train(relpose, data.train, data.val, o);
  Options ro("relpose", RelPoseMethodInfo().options);
  ro.Set("weights", (o.out / "weights.pt").string());
  ro.Set("rotations", 2000);
  ro.Set("refine", 100);
  auto rm = CreateRelPoseMethod(ro);
  const Prediction r1 = rm->Predict(in), r2 = rm->Predict(in);
  EXPECT_TRUE(IsRotation(r1.R, 1e-5));
  EXPECT_EQ(r1.R, r2.R);
  // virtual_camera=true: the same answer turned into the cameras' rotation (virtual_camera.h).
  ro.Set("virtual_camera", true);
  EXPECT_LT(
      (CreateRelPoseMethod(ro)->Predict(in).R - CameraFromCrops(r1.R, in)).cwiseAbs().maxCoeff(),
      1e-12);
  ro.Set("virtual_camera", false);

  o.out = tmp / "regress";
  RegressLearned regress(TinyRegress());
  learn::Train(regress, data.train, data.val, o);
  Options go("regress", RegressMethodInfo().options);
  go.Set("weights", (o.out / "weights.pt").string());
  go.Set("turn_back", 0);
  const Prediction g = CreateRegressMethod(go)->Predict(in);
  EXPECT_TRUE(IsRotation(g.R, 1e-9));
  go.Set("virtual_camera", true);
  EXPECT_LT(
      (CreateRegressMethod(go)->Predict(in).R - CameraFromCrops(g.R, in)).cwiseAbs().maxCoeff(),
      1e-12);
  go.Set("virtual_camera", false);

  // turn_back = 1 (no spread): the answer for the query turned back by g's in-plane angle,
  // turned forward.
  go.Set("turn_back", 1);
  go.Set("turn_back_spread", 0.0);
  const Prediction g1 = CreateRegressMethod(go)->Predict(in);
  EXPECT_TRUE(IsRotation(g1.R, 1e-9));
  const double phi = NearestInplaneAngle(g.R);
  PairInput back = in;
  back.query.crop = TurnCropAboutCentre(in.query.crop, -DegFromRad(phi));
  go.Set("turn_back", 0);
  const Prediction g_back = CreateRegressMethod(go)->Predict(back);
  EXPECT_LT((g1.R - RotZ(phi) * g_back.R).cwiseAbs().maxCoeff(), 1e-6);
  // With the default spread (20 degrees): the chordal mean of the answers for the query turned
  // back by phi - 20, phi and phi + 20 degrees, each turned forward by its own turn.
  Mat3 sum = Mat3::Zero();
  for (double d : {-20.0, 0.0, 20.0}) {
    const double a = phi + RadFromDeg(d);
    PairInput turned = in;
    turned.query.crop = TurnCropAboutCentre(in.query.crop, -DegFromRad(a));
    sum += RotZ(a) * CreateRegressMethod(go)->Predict(turned).R;
  }
  Options gs("regress", RegressMethodInfo().options);
  gs.Set("weights", (o.out / "weights.pt").string());
  EXPECT_LT((CreateRegressMethod(gs)->Predict(in).R - NearestRotation(sum)).cwiseAbs().maxCoeff(),
            1e-6);
  // turn_back_fuse=energy sums the turned queries' log-probabilities on one grid; with no spread
  // (one turn) its argmax is the plain pass's answer, and with a spread it is the fused pass
  // recomputed from the network below.
  ro.Set("refine", 0);
  ro.Set("turn_back", 1);
  ro.Set("turn_back_spread", 0.0);
  ro.Set("mode_deg", 0.0);
  const Prediction plain = CreateRelPoseMethod(ro)->Predict(in);
  ro.Set("turn_back_fuse", "energy");
  const Prediction fused = CreateRelPoseMethod(ro)->Predict(in);
  EXPECT_LT((fused.R - plain.R).cwiseAbs().maxCoeff(), 1e-9);
  ro.Set("turn_back_spread", 10.0);
  const Prediction fused3 = CreateRelPoseMethod(ro)->Predict(in);
  EXPECT_TRUE(IsRotation(fused3.R, 1e-5));
  {
    // The fused pass recomputed from the network by its definition: phi the plain answer's
    // in-plane angle, and for d in {-10, 0, 10} the query turned back by phi + d scored on the
    // grid turned back by -d; the answer is RotZ(phi) times the grid rotation whose summed
    // log-softmax is highest.
    auto [cfg, net] = LoadTrained<RelPoseNet, RelPoseConfig>(
        "relpose", (tmp / "relpose" / "weights.pt").string(), "", 0, false);
    torch::NoGradGuard ng;
    const int s = cfg.pair.backbone.input_size;
    const torch::Tensor grid = learn::RotationsToTensor(SuperFibonacciRotations(2000));
    const torch::Tensor ref = learn::CropToTensor(in.reference.crop, s).unsqueeze(0);
    const torch::Tensor pe0 =
        net->PairEmbedding(ref, learn::CropToTensor(in.query.crop, s).unsqueeze(0));
    const torch::Tensor first = net->Scores(pe0, net->RotationEmbedding(grid))[0];
    const double phi =
        NearestInplaneAngle(learn::TensorToRotation(grid[first.argmax().item<int64_t>()]));
    torch::Tensor total = torch::zeros({grid.size(0)}, first.options());
    for (double d : {-10.0, 0.0, 10.0}) {
      const cv::Mat q = TurnCropAboutCentre(in.query.crop, -DegFromRad(phi + RadFromDeg(d)));
      const torch::Tensor pe = net->PairEmbedding(ref, learn::CropToTensor(q, s).unsqueeze(0));
      const torch::Tensor back =
          learn::RotationsToTensor({RotZ(-RadFromDeg(d))}).to(grid.dtype())[0];
      total += torch::log_softmax(
          net->Scores(pe, net->RotationEmbedding(torch::matmul(back, grid)))[0], 0);
    }
    const Mat3 want = RotZ(phi) * learn::TensorToRotation(grid[total.argmax().item<int64_t>()]);
    EXPECT_LT((fused3.R - want).cwiseAbs().maxCoeff(), 1e-6);
  }
  ro.Set("refine", 100);
  EXPECT_THROW(CreateRelPoseMethod(ro), UsageError);
  ro.Set("turn_back_fuse", "mean");
  ro.Set("turn_back_spread", 0.0);
  ro.Set("turn_back", 2);
  ro.Set("mode_deg", 20.0);
  const Prediction r3 = CreateRelPoseMethod(ro)->Predict(in);
  EXPECT_TRUE(IsRotation(r3.R, 1e-5));

  // Weights of one method given to the other: a clear error naming config.json's field.
  Options wrong("regress", RegressMethodInfo().options);
  wrong.Set("weights", (tmp / "relpose" / "weights.pt").string());
  try {
    CreateRegressMethod(wrong);
    FAIL() << "no error";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("model.method"), std::string::npos) << e.what();
  }
}

// `ours --set head=energy` is the paper's RelPose* ablation: the relpose method on relpose
// weights trained with the 3D-aware backbone (encoder=ours). Through the registry it predicts what
// relpose predicts with those weights, and plain RelPose weights (encoder=cnn) are refused.
TEST(LearnedBaselines, OursWithTheEnergyHeadRunsRelPoseStarWeights) {
  testing::TempDir tmp;
  testing::TinySplit data(tmp / "data");
  const PairInput& in = data.first_val;
  RelPoseLearned star(TinyRelPose("ours"));
  learn::Train(star, data.train, data.val, testing::TinySplit::Options(2, 1, tmp / "relpose-star"));
  RelPoseLearned plain(TinyRelPose());
  learn::Train(plain, data.train, data.val, testing::TinySplit::Options(2, 1, tmp / "relpose"));

  MethodRegistry registry;
  RegisterTorchMethods(registry);
  const std::string star_weights = (tmp / "relpose-star" / "weights.pt").string();
  const Options ours = registry.MakeOptions(
      "ours", {"head=energy", "weights=" + star_weights, "threads=1"}, nullptr);
  const Options relpose =
      registry.MakeOptions("relpose", {"weights=" + star_weights, "threads=1"}, nullptr);
  const Prediction a = registry.Create("ours", ours)->Predict(in);
  const Prediction b = registry.Create("relpose", relpose)->Predict(in);
  EXPECT_TRUE(IsRotation(a.R, 1e-5));
  EXPECT_EQ(a.R, b.R);
  EXPECT_EQ(a.score, b.score);
  // ours' virtual_camera reaches the relpose it runs: the same answer, turned into the cameras'
  // rotation, for crops whose principal points lie off their centres.
  PairInput off = in;
  off.reference.K_crop(0, 2) -= 150;
  off.query.K_crop(1, 2) += 150;
  const Options ours_vc = registry.MakeOptions(
      "ours", {"head=energy", "weights=" + star_weights, "threads=1", "virtual_camera=true"},
      nullptr);
  const Mat3 plain_off = registry.Create("ours", ours)->Predict(off).R;
  const Mat3 vc = registry.Create("ours", ours_vc)->Predict(off).R;
  EXPECT_LT((vc - CameraFromCrops(plain_off, off)).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_GT(GeodesicAngleDeg(vc, plain_off), 5.0);

  const Options wrong = registry.MakeOptions(
      "ours", {"head=energy", "weights=" + (tmp / "relpose" / "weights.pt").string()}, nullptr);
  try {
    registry.Create("ours", wrong);
    FAIL() << "no error";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("encoder=cnn"), std::string::npos) << e.what();
  }

  // A config.json whose encoder is not a string is an error naming the file and the field.
  const auto config = tmp / "relpose" / "config.json";
  Json j = Json::parse(ReadFile(config));
  j["model"]["net"]["encoder"] = 7;
  testing::WriteText(config, j.dump());
  try {
    registry.Create("ours", wrong);
    FAIL() << "no error";
  } catch (const std::exception& e) {  // the registry prefixes the method's name
    const std::string m = e.what();
    EXPECT_NE(m.find(config.string()), std::string::npos) << m;
    EXPECT_NE(m.find("net.encoder"), std::string::npos) << m;
  }
}

}  // namespace
}  // namespace grop::baselines

// `grop` knows the LibTorch methods by name before it loads their module (torch_module.h): the
// list it registers as deferred is exactly the methods the module provides, in the same order.
TEST(TorchModule, TheDeferredNamesAreTheLibTorchMethods) {
  std::vector<std::string> provided;
  for (const auto& [info, factory] : grop::TorchMethods()) provided.push_back(info.name);
  EXPECT_EQ(provided, grop::TorchMethodNames());
}
