// The LibTorch methods as the runner makes them (app/torch_methods.h), with their shipped
// weights: their answers do not depend on their `threads` option (README, Determinism).
#include "app/torch_methods.h"

#include <gtest/gtest.h>

#include <cmath>

#include "baselines/rendered_views.h"
#include "grop/method_registry.h"

namespace grop {
namespace {

// Each learned method at 1 and 2 LibTorch threads on the same rendered pairs: the same bits.
// Before December 23 they differed in the last digits (1x1 convolutions and OpenBLAS GEMMs whose
// sums change with the thread count; grop/learn/pointwise_conv.h, learn::SetTorchThreads).
// Options that shorten the run keep every parallel path: ours' verifier splits its hypotheses
// over the threads, relpose's grid scoring its chunks.
TEST(TorchMethods, LearnedMethodsAnswerBitIdenticallyAtOneAndTwoThreads) {
  MethodRegistry registry;
  RegisterTorchMethods(registry);
  const testing::RenderedObject obj(1, /*fine_detail=*/false);
  // One pair (the sanitized CI runs this program too): 25 degrees apart, rolled by -100.
  const std::vector<PairInput> pairs = {
      testing::MakeRenderedScene(obj, "threads", 25.0, Vec3(0.3, 1.0, 0.2), -100.0).pair};
  const std::vector<std::pair<std::string, std::vector<std::string>>> methods = {
      {"ours", {"hypotheses=4000", "refine_samples=16"}},
      {"relpose", {"rotations=6000", "chunk=1000"}},
      {"regress", {}}};
  for (const auto& [name, settings] : methods) {
    std::vector<Prediction> at[2];
    for (const int threads : {1, 2}) {
      std::vector<std::string> s = settings;
      s.push_back("threads=" + std::to_string(threads));
      auto method = registry.Create(name, registry.MakeOptions(name, s, nullptr));
      for (const PairInput& p : pairs) at[threads - 1].push_back(method->Predict(p));
    }
    for (size_t i = 0; i < pairs.size(); ++i) {
      EXPECT_EQ(at[0][i].R, at[1][i].R) << name << ", " << pairs[i].pair_id;
      const double a = at[0][i].score, b = at[1][i].score;  // NaN: no score (regress)
      EXPECT_TRUE(a == b || (std::isnan(a) && std::isnan(b))) << name << ": " << a << " " << b;
    }
  }
}

}  // namespace
}  // namespace grop
