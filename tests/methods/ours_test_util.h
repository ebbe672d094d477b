// Shared by the tests of the learned methods: a tiny 3D-aware configuration (32 px input, one
// reasoning block), a training set of coloured boxes drawn by the test itself, and its split.
#pragma once

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "grop/datasets.h"
#include "grop/json_fields.h"
#include "grop/learn/data.h"
#include "grop/learn/trainer.h"
#include "grop/method.h"
#include "grop/pair_list.h"
#include "grop/random.h"
#include "grop/view_loader.h"
#include "methods/ours/model.h"
#include "pairs/protocols.h"
#include "test_util.h"

namespace grop::testing {

inline ours::OursConfig TinyOursConfig() {
  ours::OursConfig c;
  c.input_size = 32;
  c.feature_size = 8;
  c.enc_channels = 32;
  c.c3d = 8;
  c.dim = 64;
  c.heads = 2;
  c.blocks = 1;
  c.c3d_out = 4;
  c.agg_dim = 8;
  return c;
}

// A box with a different colour on each face, drawn with the painter's algorithm (RGBA).
inline void WriteBoxObject(const std::filesystem::path& dir, int views, uint64_t seed) {
  std::filesystem::create_directories(dir);
  Rng rng(seed);
  // Several draws never share a call's arguments: grop/random.h, "Order of draws".
  const double hz = rng.Uniform(0.1, 0.25), hy = rng.Uniform(0.15, 0.3), hx = rng.Uniform(0.2, 0.4);
  const Vec3 half(hx, hy, hz);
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
  WriteText(dir / "views.json", Json({{"views", vs}}).dump());
}

inline PairList BoxPairs(const std::filesystem::path& root, int objects) {
  for (int o = 0; o < objects; ++o) WriteBoxObject(root / ("box" + std::to_string(o)), 6, 100 + o);
  pairs::ObjaverseOptions po;
  po.split = "train";
  po.test_objects = 0;
  PairList list = pairs::MakeObjaversePairs(LoadRenderFolders(root), po);
  list.source = root / "list.json";  // the dataset root is relative to the list's folder
  list.dataset["root"] = ".";
  return list;
}

// Fits one batch for `steps` Adam steps (lr 1e-3, module in train mode); returns the mean loss
// of the first three steps and of the last three.
inline std::pair<double, double> FitOneBatch(learn::LearnedModel& model, const learn::Batch& b,
                                             int steps) {
  model.module().train();
  torch::optim::Adam opt(model.module().parameters(), torch::optim::AdamOptions(1e-3));
  double first = 0, last = 0;
  for (int step = 0; step < steps; ++step) {
    opt.zero_grad();
    torch::Tensor loss = model.Loss(b);
    loss.backward();
    opt.step();
    if (step < 3) first += loss.item<double>() / 3;
    if (step >= steps - 3) last += loss.item<double>() / 3;
  }
  return {first, last};
}

// The parameters after three AdamW steps on one batch, for same-seed-same-weights tests.
inline std::vector<torch::Tensor> WeightsAfterThreeSteps(learn::LearnedModel& model,
                                                         const learn::Batch& b) {
  model.module().train();
  torch::optim::AdamW opt(model.module().parameters(), torch::optim::AdamWOptions(1e-3));
  for (int step = 0; step < 3; ++step) {
    learn::Batch bs = b;
    bs.step = step;  // as learn::Train numbers its batches
    opt.zero_grad();
    model.Loss(bs).backward();
    opt.step();
  }
  std::vector<torch::Tensor> w;
  for (const auto& p : model.module().parameters()) w.push_back(p.detach().clone());
  return w;
}

inline void ExpectSameTensors(const std::vector<torch::Tensor>& a,
                              const std::vector<torch::Tensor>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_TRUE(torch::equal(a[i], b[i])) << i;
}

// Three box objects split into training and validation (one held-out object), as PairData at
// the tiny crop sizes, with the first validation pair as a method input: what the tests that
// train through learn::Train and then run the weights as a method share.
struct TinySplit {
  explicit TinySplit(const std::filesystem::path& root)
      : lists(learn::SplitByObject(BoxPairs(root, 3), 1)),
        train(lists.first, Data(true)),
        val(lists.second, Data(false)) {
    const PairList& v = lists.second;
    first_val.pair_id = v.pairs[0].id;
    const std::filesystem::path data_root = DatasetRoot(v);
    first_val.reference = MakeViewInput(data_root, v.pairs[0].reference, 64, false);
    first_val.query = MakeViewInput(data_root, v.pairs[0].query, 64, false);
  }
  static learn::DataOptions Data(bool augment) {
    learn::DataOptions d;
    d.crop_size = 64;
    d.input_size = 32;
    d.augment = augment;
    return d;
  }
  // One epoch of `steps` batches of `batch` pairs, validated on `batch` pairs, into `out`.
  static learn::TrainOptions Options(int batch, int steps, const std::filesystem::path& out) {
    learn::TrainOptions o;
    o.epochs = 1;
    o.batch_size = batch;
    o.steps_per_epoch = steps;
    o.val_pairs = batch;
    o.out = out;
    return o;
  }
  std::pair<PairList, PairList> lists;
  learn::PairData train, val;
  PairInput first_val;
};

}  // namespace grop::testing
