// An example GROP method plugin: predicts a fixed rotation about the camera's optical axis.
// Not a useful method; it shows everything a plugin has: options, the crops and their
// intrinsics, a fallback status, and the registration entry point.
#include <grop/sdk/grop_plugin.h>

#include <cmath>

namespace {

class ZRotation : public grop::Method {
 public:
  explicit ZRotation(const grop::Options& o)
      : angle_rad_(o.Double("angle_deg") * M_PI / 180.0), min_mean_(o.Double("min_mean")) {}

  grop::Prediction Predict(const grop::PairInput& pair) override {
    grop::Prediction p;
    // A crop that is (almost) black is not worth a guess: say so with a fallback.
    const double mean = cv::mean(pair.query.crop)[0];
    if (mean < min_mean_) {
      p.status = grop::Status::kFallback;
      p.message = "query crop is too dark";
    }
    const double c = std::cos(angle_rad_), s = std::sin(angle_rad_);
    p.R << c, -s, 0, s, c, 0, 0, 0, 1;
    p.score = pair.reference.K_crop(0, 0) > 0 ? 1.0 : 0.0;  // crops come with their intrinsics
    return p;
  }

 private:
  double angle_rad_, min_mean_;
};

void Register(grop::MethodRegistry& registry) {
  grop::MethodInfo info;
  info.name = "example_zrot";
  info.description = "Example plugin: a fixed rotation about the optical axis";
  info.options = {grop::OptionSpec::Double("angle_deg", 10.0, "the rotation, degrees", -180, 180),
                  grop::OptionSpec::Double("min_mean", 0.0,
                                           "fallback below this mean query intensity", 0, 255)};
  registry.Register(info, [](const grop::Options& o) { return std::make_unique<ZRotation>(o); });
}

}  // namespace

GROP_PLUGIN(Register)
