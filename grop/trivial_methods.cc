#include "grop/trivial_methods.h"

#include <chrono>
#include <thread>

#include "grop/random.h"
#include "grop/virtual_camera.h"

namespace grop {

namespace {

class IdentityMethod : public Method {
 public:
  explicit IdentityMethod(bool virtual_camera) : virtual_camera_(virtual_camera) {}
  Prediction Predict(const PairInput& pair) override {
    Prediction p;
    p.score = 0.0;
    // The object looks the same in both crops: no rotation between the virtual cameras.
    if (virtual_camera_) p.R = CameraFromCrops(Mat3::Identity(), pair);
    return p;
  }

 private:
  bool virtual_camera_;
};

class RandomMethod : public Method {
 public:
  explicit RandomMethod(const Options& o)
      : seed_(static_cast<uint64_t>(o.Int("seed"))), delay_ms_(o.Int("delay_ms")) {}
  Prediction Predict(const PairInput& pair) override {
    if (delay_ms_ > 0) std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms_));
    Rng rng(seed_, "random-method/" + pair.pair_id);
    Prediction p;
    p.R = RandomRotation(rng);
    p.score = rng.Uniform();
    return p;
  }

 private:
  uint64_t seed_;
  int64_t delay_ms_;
};

}  // namespace

void RegisterTrivialMethods(MethodRegistry& registry) {
  MethodInfo identity;
  identity.name = "identity";
  identity.description =
      "Predicts no rotation (R = I) for every pair: the floor of the table (virtual_camera=true: "
      "no rotation between the crops' virtual cameras)";
  identity.options = {VirtualCameraOptionSpec()};
  registry.Register(identity, [](const Options& o) {
    return std::make_unique<IdentityMethod>(o.Bool("virtual_camera"));
  });

  MethodInfo random;
  random.name = "random";
  random.description =
      "A uniformly random rotation per pair, seeded from `seed` and the pair id (chance level)";
  random.options = {
      OptionSpec::Int("seed", 0, "seed of the draws; each pair's draw also depends on its id", 0),
      OptionSpec::Int("delay_ms", 0, "sleep this long per pair, milliseconds (for tests)", 0,
                      600000)};
  registry.Register(random, [](const Options& o) { return std::make_unique<RandomMethod>(o); });
}

}  // namespace grop
