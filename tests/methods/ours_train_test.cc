// Training the 3D-aware method: the objective learns, checkpoints resume, weights load into the
// `ours` method. Tiny configurations on a dataset of coloured boxes rendered by the test.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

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

// A box with a different colour on each face, drawn with the painter's algorithm (RGBA).
void WriteBoxObject(const fs::path& dir, int views, uint64_t seed) {
  fs::create_directories(dir);
  Rng rng(seed);
  const Vec3 half(rng.Uniform(0.2, 0.4), rng.Uniform(0.15, 0.3), rng.Uniform(0.1, 0.25));
  Mat3 K;
  K << 80, 0, 31.5, 0, 80, 31.5, 0, 0, 1;
  const int faces[6][4] = {{0, 1, 3, 2}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 3, 7, 5}};
  const cv::Scalar colours[6] = {{255, 0, 0, 255},   {0, 255, 0, 255},   {0, 0, 255, 255},
                                 {255, 255, 0, 255}, {0, 255, 255, 255}, {255, 0, 255, 255}};
  Json vs = Json::array();
  for (int v = 0; v < views; ++v) {
    const Mat3 R = RandomRotation(rng);
    const Vec3 t(0, 0, 2.0);
    std::vector<Vec3> cam;
    for (int k = 0; k < 8; ++k)
      cam.push_back(R * Vec3((k & 1) ? half.x() : -half.x(), (k & 2) ? half.y() : -half.y(),
                             (k & 4) ? half.z() : -half.z()) +
                    t);
    std::vector<std::pair<double, int>> order;
    for (int f = 0; f < 6; ++f) {
      double z = 0;
      for (int c : faces[f]) z += cam[c].z();
      order.emplace_back(-z, f);
    }
    std::sort(order.begin(), order.end());
    cv::Mat img(64, 64, CV_8UC4, cv::Scalar(0, 0, 0, 0));
    for (auto [z, f] : order) {
      std::vector<cv::Point> poly;
      for (int c : faces[f]) {
        const Vec3 p = K * cam[c];
        poly.emplace_back(cvRound(p.x() / p.z()), cvRound(p.y() / p.z()));
      }
      cv::fillConvexPoly(img, poly, colours[f]);
    }
    char name[16];
    std::snprintf(name, sizeof name, "%03d.png", v);
    cv::imwrite((dir / name).string(), img);
    vs.push_back(
        {{"image", name}, {"K", JsonFromMat3(K)}, {"R", JsonFromMat3(R)}, {"t", {0, 0, 2}}});
  }
  testing::WriteText(dir / "views.json", Json({{"views", vs}}).dump());
}

PairList BoxPairs(const fs::path& root, int objects) {
  for (int o = 0; o < objects; ++o) WriteBoxObject(root / ("box" + std::to_string(o)), 6, 100 + o);
  pairs::ObjaverseOptions po;
  po.split = "train";
  po.test_objects = 0;
  PairList list = pairs::MakeObjaversePairs(LoadRenderFolders(root), po);
  list.source = root / "list.json";  // the dataset root is relative to the list's folder
  list.dataset["root"] = ".";
  return list;
}

OursConfig Tiny() {
  return grop::testing::TinyOursConfig();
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
  model.module().train();
  torch::optim::Adam opt(model.module().parameters(), torch::optim::AdamOptions(1e-3));
  double first = 0, last = 0;
  for (int step = 0; step < 40; ++step) {
    opt.zero_grad();
    torch::Tensor loss = model.Loss(b);
    loss.backward();
    opt.step();
    if (step < 3) first += loss.item<double>() / 3;
    if (step >= 37) last += loss.item<double>() / 3;
  }
  EXPECT_LT(last, 0.7 * first) << "first " << first << " last " << last;
}

TEST(OursTraining, TrainsResumesAndShipsWeightsTheMethodLoads) {
  testing::TempDir tmp;
  const PairList list = BoxPairs(tmp / "data", 3);
  auto [train_list, val_list] = learn::SplitByObject(list, 1);
  EXPECT_EQ(val_list.Objects(), (std::vector<std::string>{"box2"}));
  learn::DataOptions d = Data(32);
  learn::PairData train(train_list, d);
  d.augment = false;
  learn::PairData val(val_list, d);
  OursTrainConfig tc;
  tc.train_hypotheses = 64;
  tc.val_hypotheses = 256;
  learn::TrainOptions o;
  o.epochs = 1;
  o.batch_size = 4;
  o.steps_per_epoch = 3;
  o.val_pairs = 8;
  o.out = tmp / "run";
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
  PairInput in;
  in.pair_id = val_list.pairs[0].id;
  const fs::path root = DatasetRoot(val_list);
  in.reference = MakeViewInput(root, val_list.pairs[0].reference, 64, false);
  in.query = MakeViewInput(root, val_list.pairs[0].query, 64, false);
  const Prediction p1 = method->Predict(in), p2 = method->Predict(in);
  EXPECT_TRUE(IsRotation(p1.R, 1e-5));
  EXPECT_TRUE(std::isfinite(p1.score));
  EXPECT_EQ(p1.R, p2.R);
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

TEST(OursObjective, GradientsReachEveryParameter) {
  testing::TempDir tmp;
  const PairList list = BoxPairs(tmp.path(), 1);
  learn::DataOptions d = Data(32);
  d.augment = false;
  const learn::Batch b = learn::PairData(list, d).Make({0, 1, 2, 3}, 0);
  torch::manual_seed(1);
  OursConfig c = Tiny();
  c.mask = "none";
  OursTrainConfig tc;
  tc.train_hypotheses = 32;
  OursLearned model(c, tc);
  model.module().train();
  model.Loss(b).backward();
  for (const auto& p : model.module().named_parameters()) {
    ASSERT_TRUE(p.value().grad().defined()) << p.key();
    EXPECT_GT(p.value().grad().abs().sum().item<double>(), 0.0) << p.key();
  }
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
