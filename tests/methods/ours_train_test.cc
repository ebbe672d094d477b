// Training the 3D-aware method: the objective learns, checkpoints resume, weights load into the
// `ours` method. Tiny configurations on a dataset of coloured boxes rendered by the test.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "grop/error.h"
#include "grop/files.h"
#include "grop/learn/data.h"
#include "grop/learn/tensor.h"
#include "grop/learn/trainer.h"
#include "grop/random.h"
#include "grop/view_loader.h"
#include "methods/ours/method.h"
#include "methods/ours_test_util.h"
#include "pairs/protocols.h"
#include "test_util.h"

namespace grop::ours {
namespace {

namespace fs = std::filesystem;

using testing::BoxPairs;

OursConfig Tiny() {
  return grop::testing::TinyOursConfig();
}

// The objective with few hypotheses per pair (training, validation), for speed.
OursTrainConfig Hypotheses(int train, int val) {
  OursTrainConfig tc;
  tc.train_hypotheses = train;
  tc.val_hypotheses = val;
  return tc;
}

learn::DataOptions Data(int input) {
  learn::DataOptions d;
  d.crop_size = 64;
  d.input_size = input;
  return d;
}

TEST(OursTraining, InfoNceLossFallsWhenFittingOneBatch) {
  testing::TempDir tmp;
  const PairList list = BoxPairs(tmp.path(), 2);
  learn::DataOptions d = Data(32);
  d.augment = false;
  learn::PairData data(list, d);
  const learn::Batch b = data.Make({0, 3, 5, 8, 11, 13}, 0);
  torch::manual_seed(0);
  OursTrainConfig tc;
  tc.train_hypotheses = 128;
  OursConfig c = Tiny();
  c.mask = "none";
  OursLearned model(c, tc);
  const auto [first, last] = testing::FitOneBatch(model, b, 40);
  EXPECT_LT(last, 0.7 * first) << "first " << first << " last " << last;
}

TEST(OursTraining, SameSeedSameWeights) {
  testing::TempDir tmp;
  const PairList list = BoxPairs(tmp.path(), 2);
  learn::PairData data(list, Data(32));  // with augmentation and 3D masking
  const learn::Batch b = data.Make({0, 3, 5, 8}, 1);
  OursTrainConfig tc;
  tc.train_hypotheses = 64;
  auto train = [&] {
    torch::manual_seed(11);
    OursLearned model(Tiny(), tc);
    return testing::WeightsAfterThreeSteps(model, b);
  };
  testing::ExpectSameTensors(train(), train());
}

TEST(OursSearch, CoarseToFineFindsTheBestOfASmoothScoreWithFewEvaluations) {
  // A score peaked at a hidden rotation: minus the angle to it. The search must land within 2
  // degrees of it with 3,584 evaluations (50,000 random rotations are 4 degrees apart on
  // average at their nearest to a point).
  Rng truth_rng(5);
  for (int trial = 0; trial < 5; ++trial) {
    const Mat3 truth = RandomRotation(truth_rng);
    const torch::Tensor t = learn::RotationsToTensor({truth});
    int64_t evaluations = 0;
    ScoreFn score = [&](const torch::Tensor& rots) {
      evaluations += rots.size(0);
      const torch::Tensor tr = rots.transpose(1, 2).matmul(t).diagonal(0, 1, 2).sum(-1);
      return -torch::acos(((tr - 1) / 2).clamp(-1, 1));
    };
    Rng rng(trial);
    const Prediction p = SearchCoarseToFine(
        score, learn::RotationsToTensor(SuperFibonacciRotations(2048)), CoarseToFine{}, rng);
    EXPECT_EQ(evaluations, 2048 + 8 * 3 * 64);
    EXPECT_LT(GeodesicAngleDeg(p.R, truth), 2.0) << trial;
  }
}

// turn_sectors: each fold is a left turn by a multiple of 360 / turns, lands the in-plane angle
// within 180 / turns degrees of none, and keeps uniform draws uniform over the sector (the angle
// evenly spread, the viewing direction untouched); one turn leaves the draws alone.
TEST(OursSearch, TurnSectorsFoldUniformDrawsIntoTheTurnsOwnInplaneSector) {
  Rng rng(11);
  const std::vector<Mat3> drawn = RandomRotations(36000, rng);
  std::vector<Mat3> one = drawn, four = drawn;
  FoldIntoTurnSector(one, 1);
  FoldIntoTurnSector(four, 4);
  std::vector<int> bins(9, 0);
  for (size_t i = 0; i < drawn.size(); ++i) {
    EXPECT_EQ(one[i], drawn[i]);
    const double phi = DegFromRad(NearestInplaneAngle(four[i]));
    ASSERT_LE(std::abs(phi), 45.0 + 1e-9) << i;
    const double turn = DegFromRad(NearestInplaneAngle(four[i] * drawn[i].transpose()));
    EXPECT_NEAR(std::remainder(turn, 90.0), 0.0, 1e-9) << i;
    // The turn is about the camera's z axis: the third row (where the camera's z axis points in
    // the rotated frame) is unchanged.
    EXPECT_LT((four[i].row(2) - drawn[i].row(2)).norm(), 1e-12) << i;
    ++bins[std::min(8, static_cast<int>((phi + 45.0) / 10.0))];
  }
  // 4,000 expected per bin; the binomial's standard deviation is about 60.
  for (int b = 0; b < 9; ++b) EXPECT_NEAR(bins[b], 4000, 300) << "bin " << b;
}

TEST(OursMethod, TurnSectorsNeedTheRandomSearchOverAllOfSo3) {
  for (const auto& [key, value] : std::vector<std::pair<std::string, Json>>{
           {"search", "fibonacci"}, {"search", "coarse-to-fine"}, {"max_deg", 90.0}}) {
    Options opts("ours", OursMethodInfo().options);
    opts.Set("turn_sectors", true);
    opts.Set(key, value);
    EXPECT_THROW(CreateOursMethod(opts), UsageError) << key << "=" << value.dump();
  }
}

TEST(OursMethod, AblationOptionsAndTheTrainingFrameMustMatchTheWeights) {
  testing::TempDir tmp;
  const PairList list = BoxPairs(tmp / "data", 3);
  auto [train_list, val_list] = learn::SplitByObject(list, 1);
  learn::PairData train(train_list, Data(32)), val(val_list, Data(32));
  learn::TrainOptions o;
  o.epochs = 1;
  o.batch_size = 2;
  o.steps_per_epoch = 1;
  o.val_pairs = 2;
  o.out = tmp / "run";
  const OursTrainConfig tc = Hypotheses(16, 16);
  OursConfig c = Tiny();
  c.mask = "none";
  OursLearned model(c, tc);
  learn::Train(model, train, val, o);
  Options opts("ours", OursMethodInfo().options);
  opts.Set("weights", (o.out / "weights.pt").string());
  try {
    CreateOursMethod(opts);  // mask=3d by default
    FAIL() << "no error";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("mask=none, not mask=3d"), std::string::npos) << e.what();
  }
  opts.Set("mask", "none");
  EXPECT_NO_THROW(CreateOursMethod(opts));
  // Weights trained between the crops' virtual cameras (grop train --virtual-camera records it in
  // config.json's data) answer in that frame: running them without virtual_camera=true is refused.
  o.data["virtual_camera"] = true;
  o.out = tmp / "run-vc";
  {
    OursLearned vc_model(c, tc);
    learn::Train(vc_model, train, val, o);
  }
  opts.Set("weights", (o.out / "weights.pt").string());
  try {
    CreateOursMethod(opts);
    FAIL() << "no error";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("virtual_camera=true"), std::string::npos) << e.what();
  }
  opts.Set("virtual_camera", true);
  EXPECT_NO_THROW(CreateOursMethod(opts));
  // Without weights, the variant names its own folder.
  Options v("ours", OursMethodInfo().options);
  v.Set("attention", false);
  v.Set("mask", "2d");
  EXPECT_NE(VariantWeightsPath(v).find("ours-grop-synth-attention-false-mask-2d/weights.pt"),
            std::string::npos);
}

TEST(OursTraining, TrainsResumesAndShipsWeightsTheMethodLoads) {
  testing::TempDir tmp;
  testing::TinySplit data(tmp / "data");
  EXPECT_EQ(data.lists.second.Objects(), (std::vector<std::string>{"box2"}));
  learn::PairData &train = data.train, &val = data.val;
  const OursTrainConfig tc = Hypotheses(64, 256);
  learn::TrainOptions o = testing::TinySplit::Options(4, 3, tmp / "run");
  o.val_pairs = 8;
  torch::manual_seed(0);
  {
    OursLearned model(Tiny(), tc);
    const auto s = learn::Train(model, train, val, o);
    EXPECT_EQ(s.epochs_done, 1);
    EXPECT_GE(s.best_val_acc30, 0.0);
  }
  for (const char* f : {"weights.pt", "checkpoint.pt", "config.json", "train.log"})
    EXPECT_TRUE(fs::exists(o.out / f)) << f;
  o.epochs = 2;
  o.resume = true;
  {
    OursLearned model(Tiny(), tc);
    const auto s = learn::Train(model, train, val, o);
    EXPECT_EQ(s.epochs_done, 2);
  }
  const std::string log = ReadFile(o.out / "train.log");
  EXPECT_NE(log.find("epoch 2 val_acc30"), std::string::npos) << log;
  EXPECT_EQ(log.find("epoch 1 val_acc30"), log.rfind("epoch 1 val_acc30")) << "epoch 1 ran twice";

  // The method loads the float16 weights and predicts deterministically.
  Options opts("ours", OursMethodInfo().options);
  opts.Set("weights", (o.out / "weights.pt").string());
  opts.Set("hypotheses", 500);
  auto method = CreateOursMethod(opts);
  const PairInput& in = data.first_val;
  const Prediction p1 = method->Predict(in), p2 = method->Predict(in);
  EXPECT_TRUE(IsRotation(p1.R, 1e-5));
  EXPECT_TRUE(std::isfinite(p1.score));
  EXPECT_EQ(p1.R, p2.R);

  // checkpoint= runs the training's last epoch from checkpoint.pt (float32, nested archives);
  // both options at once is refused.
  Options last("ours", OursMethodInfo().options);
  last.Set("checkpoint", (o.out / "checkpoint.pt").string());
  last.Set("hypotheses", 500);
  const Prediction c = CreateOursMethod(last)->Predict(in);
  EXPECT_TRUE(IsRotation(c.R, 1e-5));
  EXPECT_TRUE(std::isfinite(c.score));
  last.Set("weights", (o.out / "weights.pt").string());
  EXPECT_THROW(CreateOursMethod(last), UsageError);
}

// The checkpoint's tensors are the trained network's: loaded into a fresh one, every parameter
// equals the trained model's (float32, no rounding), and a checkpoint of another size is refused.
TEST(OursTraining, ACheckpointLoadsTheLastEpochsWeights) {
  testing::TempDir tmp;
  testing::TinySplit data(tmp / "data");
  const OursTrainConfig tc = Hypotheses(16, 16);
  learn::TrainOptions o = testing::TinySplit::Options(1, 2, tmp / "run");
  o.val_pairs = 2;
  torch::manual_seed(0);
  OursLearned trained(Tiny(), tc);
  learn::Train(trained, data.train, data.val, o);
  OursNet fresh(Tiny());
  learn::LoadWeights(*fresh, o.out / "checkpoint.pt");
  std::vector<torch::Tensor> a, b;
  for (const auto& p : trained.module().parameters()) a.push_back(p.detach());
  for (const auto& p : fresh->parameters()) b.push_back(p.detach());
  testing::ExpectSameTensors(a, b);
  OursConfig wider = Tiny();
  wider.agg_dim *= 2;
  OursNet other(wider);
  EXPECT_THROW(learn::LoadWeights(*other, o.out / "checkpoint.pt"), FormatError);
}

// --resume compares a checkpoint's model with the model's own Config() through ReadBack: the keys
// an older run's config predates read as their defaults, which are what that run ran with, so it
// resumes; a model of another method does not read and is then compared as written.
TEST(OursTraining, ReadBackGivesAnOlderConfigsMissingKeysTheirDefaults) {
  const OursLearned model(Tiny(), Hypotheses(32, 64));
  Json old = model.Config();
  for (const char* k : {"encoder", "freeze_encoder", "turns"}) old["net"].erase(k);
  for (const char* k : {"positive_samples", "mined_fraction", "mine_hypotheses", "positive_loss"})
    old["objective"].erase(k);
  EXPECT_EQ(model.ReadBack(old), model.Config());
  EXPECT_THROW(model.ReadBack({{"method", "relpose"}, {"net", Json::object()}}),
               std::invalid_argument);
}

// A run killed after its first epoch and resumed from checkpoint.pt ends with the same weights,
// bit for bit, as one that ran both epochs: the hypotheses are keyed by the global step and the
// checkpoint carries LibTorch's generator (3D masking) with the optimiser.
TEST(OursTraining, AResumedRunEqualsAnUninterruptedOne) {
  testing::TempDir tmp;
  testing::TinySplit data(tmp / "data");
  learn::PairData &train = data.train, &val = data.val;
  const OursTrainConfig tc = Hypotheses(32, 64);
  OursConfig net = Tiny();
  net.mask_prob = 1.0;  // masking on every sample: it draws from LibTorch's generator
  learn::TrainOptions o = testing::TinySplit::Options(2, 2, tmp / "whole");
  o.epochs = 2;
  auto weights = [](OursLearned& m) {
    std::vector<torch::Tensor> w;
    for (const auto& p : m.module().parameters()) w.push_back(p.detach().clone());
    return w;
  };
  const int threads = torch::get_num_threads();
  torch::set_num_threads(1);  // bit-identical for a fixed thread count (float reduction order)
  torch::manual_seed(0);
  OursLearned whole(net, tc);
  learn::Train(whole, train, val, o);

  torch::manual_seed(0);
  o.out = tmp / "resumed";
  o.epochs = 1;
  {
    OursLearned first(net, tc);
    learn::Train(first, train, val, o);
  }
  torch::manual_seed(123);  // whatever the generator did in between
  o.epochs = 2;
  o.resume = true;
  OursLearned resumed(net, tc);
  learn::Train(resumed, train, val, o);
  torch::set_num_threads(threads);
  testing::ExpectSameTensors(weights(whole), weights(resumed));
}

TEST(OursWeights, Float16RoundTripKeepsTheNetwork) {
  testing::TempDir tmp;
  torch::manual_seed(3);
  OursNet a(Tiny()), b(Tiny());
  a->eval();
  b->eval();
  learn::SaveWeights(*a, tmp / "w.pt", true);
  learn::LoadWeights(*b, tmp / "w.pt");
  torch::NoGradGuard ng;
  const torch::Tensor x = torch::randn({1, 3, 32, 32}), y = torch::randn({1, 3, 32, 32});
  auto [va, qa] = a->Volumes(x, y, false);
  auto [vb, qb] = b->Volumes(x, y, false);
  EXPECT_LT((va - vb).abs().max().item<double>(), 2e-2 * (va.abs().max().item<double>() + 1e-6));
  OursNet other(OursConfig{});
  EXPECT_THROW(learn::LoadWeights(*other, tmp / "w.pt"), std::exception);
  EXPECT_THROW(learn::LoadWeights(*b, tmp / "missing.pt"), std::exception);
}

TEST(OursMethod, MissingWeightsIsAClearError) {
  Options opts("ours", OursMethodInfo().options);
  opts.Set("weights", "/no/such/weights.pt");
  try {
    CreateOursMethod(opts);
    ADD_FAILURE();
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("grop train --method ours"), std::string::npos);
  }
}

}  // namespace
}  // namespace grop::ours

namespace grop::ours {
namespace {

// The training hypotheses: the ground truth, then the hard negatives within near_deg of it, then
// uniform ones; with near_fraction 0 exactly the ground truth and uniform draws (the sequence the
// shipped weights were trained with), and a bad share or radius is refused by name.
TEST(OursObjective, HardNegativesLieNearTheGroundTruth) {
  const Mat3 gt = RotX(0.4) * RotZ(-1.1);
  OursTrainConfig t;
  Rng a(3, "pair"), b(3, "pair");
  const std::vector<Mat3> plain = TrainingHypotheses(gt, 64, t, a);
  ASSERT_EQ(plain.size(), 64u);
  EXPECT_EQ(plain[0], gt);
  for (int k = 1; k < 64; ++k) EXPECT_EQ(plain[k], RandomRotation(b)) << k;

  t.near_fraction = 0.5;
  t.near_deg = 30;
  Rng c(3, "pair");
  const std::vector<Mat3> hard = TrainingHypotheses(gt, 65, t, c);
  ASSERT_EQ(hard.size(), 65u);
  int far = 0;
  for (int k = 1; k < 65; ++k) {
    const double deg = DegFromRad(RotationAngle(hard[k].transpose() * gt));
    if (k <= 32)
      EXPECT_LE(deg, 30.0 + 1e-9) << k;
    else
      far += deg > 30.0;
  }
  EXPECT_GT(far, 24);  // uniform rotations are within 30 degrees of a given one 3% of the time

  for (const char* bad : {R"({"near_fraction": 1.5})", R"({"near_deg": 0})"}) {
    try {
      OursTrainConfig::FromJson(Json::parse(bad));
      FAIL() << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("near_"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(OursTrainConfig::FromJson(t.ToJson()).near_fraction, 0.5);
}

TEST(OursObjective, InfoNceEqualsAHandComputation) {
  // One positive: -log(e^(1/0.1) / (e^(1/0.1) + e^(0.5/0.1) + e^(-0.2/0.1))).
  // Two positives: -log((e^5 + e^3) / (e^5 + e^3 + e^-1)). The third sample is left out.
  const torch::Tensor s =
      torch::tensor({1.0, 0.5, -0.2, 0.5, 0.3, -0.1, 9.0, 9.0, 9.0}).view({3, 3});
  const torch::Tensor pos =
      torch::tensor({true, false, false, true, true, false, false, true, false}).view({3, 3});
  const torch::Tensor w = torch::tensor({1.0f, 1.0f, 0.0f});
  const double a = -std::log(std::exp(10.0) / (std::exp(10.0) + std::exp(5.0) + std::exp(-2.0)));
  const double b =
      -std::log((std::exp(5.0) + std::exp(3.0)) / (std::exp(5.0) + std::exp(3.0) + std::exp(-1.0)));
  EXPECT_NEAR(InfoNce(s, pos, 0.1, w).item<double>(), (a + b) / 2, 1e-5);
}

// One training step of a tiny model with objective `tc` on four box pairs: every parameter gets a
// gradient. Returns the model and its batch for further checks. agg_dim > 0 replaces the tiny
// model's embedding size.
std::pair<std::unique_ptr<OursLearned>, learn::Batch> StepReachesEveryParameter(
    const OursTrainConfig& tc, const fs::path& dir, int agg_dim = 0) {
  const PairList list = BoxPairs(dir, 1);
  learn::DataOptions d = Data(32);
  d.augment = false;
  learn::Batch b = learn::PairData(list, d).Make({0, 1, 2, 3}, 0);
  torch::manual_seed(1);
  OursConfig c = Tiny();
  c.mask = "none";
  if (agg_dim > 0) c.agg_dim = agg_dim;
  auto model = std::make_unique<OursLearned>(c, tc);
  model->module().train();
  const torch::Tensor loss = model->Loss(b);
  EXPECT_TRUE(std::isfinite(loss.item<double>()));
  loss.backward();
  for (const auto& p : model->module().named_parameters()) {
    EXPECT_TRUE(p.value().grad().defined()) << p.key();
    if (p.value().grad().defined()) {
      EXPECT_GT(p.value().grad().abs().sum().item<double>(), 0.0) << p.key();
    }
  }
  return {std::move(model), std::move(b)};
}

TEST(OursObjective, GradientsReachEveryParameter) {
  testing::TempDir tmp;
  OursTrainConfig tc;
  tc.train_hypotheses = 32;
  StepReachesEveryParameter(tc, tmp.path());
}

// train_scoring=fast: the same loss as the grid path up to float rounding, gradients to every
// parameter; a bad value and the ablation without aggregation are refused.
TEST(OursObjective, FastScoringGivesTheGridPathsLossAndReachesEveryParameter) {
  testing::TempDir tmp;
  OursTrainConfig grid;
  grid.train_hypotheses = 48;
  OursTrainConfig fast = grid;
  fast.train_scoring = "fast";
  auto [a, ba] = StepReachesEveryParameter(grid, tmp.path(), 16);  // the fast path's sizes
  auto [b, bb] = StepReachesEveryParameter(fast, tmp.path(), 16);
  torch::NoGradGuard ng;
  a->module().eval();
  b->module().eval();
  EXPECT_NEAR(a->Loss(ba).item<double>(), b->Loss(bb).item<double>(), 1e-4);
  OursTrainConfig bad;
  bad.train_scoring = "gpu";
  EXPECT_THROW(OursTrainConfig::FromJson(bad.ToJson()), std::invalid_argument);
  OursConfig raw = Tiny();
  raw.aggregation = false;
  EXPECT_THROW(OursLearned(raw, fast), std::invalid_argument);
}

TEST(OursWeights, ATruncatedFileIsAClearError) {
  testing::TempDir tmp;
  OursNet a(Tiny());
  learn::SaveWeights(*a, tmp / "w.pt", true);
  const std::string bytes = ReadFile(tmp / "w.pt");
  testing::WriteText(tmp / "cut.pt", bytes.substr(0, bytes.size() / 2));
  try {
    learn::LoadWeights(*a, tmp / "cut.pt");
    ADD_FAILURE() << "truncated weights accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("cut.pt"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace grop::ours

namespace grop::ours {
namespace {

// peer_fraction draws that share of the negatives near the batch's other ground truths (within
// near_deg), the rest uniform; without peers it is the plain uniform draw.
TEST(OursObjective, PeerNegativesLieNearTheOtherGroundTruths) {
  OursTrainConfig t;
  t.peer_fraction = 0.5;
  t.near_deg = 20;
  Rng rng(1, "peers");
  const Mat3 gt = RotX(0.3);
  const std::vector<Mat3> peers = {RotY(1.0), RotZ(2.0) * RotX(0.5)};
  const std::vector<Mat3> h = TrainingHypotheses(gt, 65, t, rng, peers);
  ASSERT_EQ(h.size(), 65u);
  EXPECT_EQ(h[0], gt);
  for (int i = 1; i <= 32; ++i) {
    double nearest = 1e9;
    for (const Mat3& p : peers) nearest = std::min(nearest, GeodesicAngleDeg(h[i], p));
    EXPECT_LE(nearest, 20.0 + 1e-9) << i;
  }
  Rng a(1, "peers"), b(1, "peers");
  OursTrainConfig plain;
  EXPECT_EQ(TrainingHypotheses(gt, 16, plain, a), TrainingHypotheses(gt, 16, t, b, {}));
  OursTrainConfig bad;
  bad.near_fraction = 0.6;
  bad.peer_fraction = 0.6;
  EXPECT_THROW(OursTrainConfig::FromJson(bad.ToJson()), std::invalid_argument);
}

}  // namespace
}  // namespace grop::ours

namespace grop::ours {
namespace {

// positive_samples replaces the exact ground truth by that many rotations within positive_deg of
// it (the rest of the draw as before), and is refused by name out of range.
TEST(OursObjective, SampledPositivesLieWithinPositiveDegAndReplaceTheGroundTruth) {
  OursTrainConfig t;
  t.positive_samples = 8;
  t.positive_deg = 15;
  const Mat3 gt = RotY(0.7) * RotZ(0.2);
  Rng rng(5, "positives");
  const std::vector<Mat3> h = TrainingHypotheses(gt, 64, t, rng);
  ASSERT_EQ(h.size(), 64u);
  for (int k = 0; k < 8; ++k) {
    EXPECT_LT(GeodesicAngleDeg(h[k], gt), 15.0) << k;
    EXPECT_GT(GeodesicAngleDeg(h[k], gt), 1e-6) << k;  // not the ground truth itself
  }
  int far = 0;
  for (int k = 8; k < 64; ++k) far += GeodesicAngleDeg(h[k], gt) > 15.0;
  EXPECT_GT(far, 50);  // uniform draws are within 15 degrees 0.1% of the time
  OursTrainConfig bad;
  bad.positive_samples = bad.train_hypotheses;
  try {
    OursTrainConfig::FromJson(bad.ToJson());
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("positive_samples"), std::string::npos) << e.what();
  }
  EXPECT_EQ(OursTrainConfig::FromJson(t.ToJson()).positive_samples, 8);
}

// Mining keeps the highest-scoring candidates farther than positive_deg from the ground truth,
// best first, however the score treats the ground truth's neighbourhood.
TEST(OursObjective, MinedNegativesAreTheBestScoringCandidatesAwayFromTheGroundTruth) {
  OursTrainConfig t;
  t.mine_hypotheses = 2000;
  t.positive_deg = 15;
  const Mat3 gt = RotX(0.5);
  const Mat3 decoy = RotZ(2.0) * RotY(1.0);
  // Highest at the ground truth, second peak at a decoy: the mined ones sit around the decoy.
  const ScoreFn score = [&](const torch::Tensor& rots) {
    std::vector<float> s;
    for (int64_t k = 0; k < rots.size(0); ++k) {
      const Mat3 r = learn::TensorToRotation(rots[k]);
      s.push_back(static_cast<float>(
          std::max(2.0 - GeodesicAngleDeg(r, gt) / 90, 1.0 - GeodesicAngleDeg(r, decoy) / 180)));
    }
    return torch::tensor(s);
  };
  Rng a(2, "mine"), b(2, "mine");
  const std::vector<Mat3> mined = MineHardNegatives(score, gt, 10, t, a);
  ASSERT_EQ(mined.size(), 10u);
  const std::vector<Mat3> cand = RandomRotations(t.mine_hypotheses, b);
  // The reference answer by brute force over the same candidates.
  std::vector<std::pair<double, int>> ranked;
  const torch::Tensor all = score(learn::RotationsToTensor(cand));
  for (int k = 0; k < t.mine_hypotheses; ++k)
    if (GeodesicAngleDeg(cand[k], gt) >= 15.0) ranked.push_back({-all[k].item<double>(), k});
  std::sort(ranked.begin(), ranked.end());
  for (int k = 0; k < 10; ++k) {
    EXPECT_EQ(mined[k], cand[ranked[k].second]) << k;
    EXPECT_GE(GeodesicAngleDeg(mined[k], gt), 15.0) << k;
  }
  t.mined_fraction = 0.25;
  t.train_hypotheses = 64;
  EXPECT_EQ(MinedHypotheses(t), 16);
  t.mined_fraction = 1.5;
  EXPECT_THROW(OursTrainConfig::FromJson(t.ToJson()), std::invalid_argument);
}

// each_positive: every positive against the negatives alone, averaged over the positives.
// Row 1: positives 1.0 and 0.5, negative -0.2: mean of -log(e^10 / (e^10 + e^-2)) and
// -log(e^5 / (e^5 + e^-2)); row 2: one positive, as plain InfoNCE.
TEST(OursObjective, EachPositiveInfoNceEqualsAHandComputation) {
  const torch::Tensor s = torch::tensor({1.0, 0.5, -0.2, 0.5, 0.3, -0.1}).view({2, 3});
  const torch::Tensor pos = torch::tensor({true, true, false, true, false, false}).view({2, 3});
  const torch::Tensor w = torch::tensor({1.0f, 1.0f});
  const double a = (-std::log(std::exp(10.0) / (std::exp(10.0) + std::exp(-2.0))) -
                    std::log(std::exp(5.0) / (std::exp(5.0) + std::exp(-2.0)))) /
                   2;
  const double b = -std::log(std::exp(5.0) / (std::exp(5.0) + std::exp(3.0) + std::exp(-1.0)));
  EXPECT_NEAR(InfoNce(s, pos, 0.1, w, true).item<double>(), (a + b) / 2, 1e-5);
  OursTrainConfig bad;
  bad.positive_loss = "all";
  EXPECT_THROW(OursTrainConfig::FromJson(bad.ToJson()), std::invalid_argument);
}

// A step with mined negatives and sampled positives trains every parameter, and validation
// reports the score's shape about the ground truth once per call.
TEST(OursObjective, MiningTrainsAndValidationReportsTheScoreAroundTheGroundTruth) {
  testing::TempDir tmp;
  OursTrainConfig tc;
  tc.train_hypotheses = 32;
  tc.val_hypotheses = 64;
  tc.positive_samples = 4;
  tc.mined_fraction = 0.25;
  tc.mine_hypotheses = 256;
  tc.positive_loss = "each";
  auto [trained, b] = StepReachesEveryParameter(tc, tmp.path());
  OursLearned& model = *trained;
  model.module().eval();
  torch::NoGradGuard ng;
  model.Predict(b);
  const auto stats = model.TakeValidationStats();
  ASSERT_EQ(stats.size(), 3u);
  EXPECT_GE(stats.at("gt_above_all"), 0.0);
  EXPECT_LE(stats.at("gt_above_all"), 1.0);
  EXPECT_TRUE(std::isfinite(stats.at("best_minus_gt")));
  EXPECT_TRUE(std::isfinite(stats.at("gt_minus_10deg")));
  EXPECT_TRUE(model.TakeValidationStats().empty());  // reset by the call
}

}  // namespace
}  // namespace grop::ours
