// A C++ plugin (grop/sdk/grop_plugin.h) that asks for depth and masks (MethodInfo::wants_depth,
// wants_masks) and reports what it got, for tests/grop/depth_test.cc: the identity, score = the
// mean non-zero depth of the reference crop in metres, and a message with each view's count of
// non-zero depth pixels and of mask pixels (-1: no mask), as tests/grop/depth_plugin.py does
// through the exec protocol.
#include <memory>
#include <opencv2/core.hpp>
#include <stdexcept>
#include <string>
#include <utility>

#include "grop/sdk/grop_plugin.h"

namespace {

class DepthProbe : public grop::Method {
 public:
  grop::Prediction Predict(const grop::PairInput& pair) override {
    grop::Prediction p;
    if (pair.reference.depth.empty() || pair.query.depth.empty()) {
      p.status = grop::Status::kFallback;
      p.message = "no depth";
      p.score = 0;
      return p;
    }
    std::string msg;
    const std::pair<const char*, const grop::ViewInput*> views[] = {{"reference", &pair.reference},
                                                                    {"query", &pair.query}};
    for (const auto& [role, v] : views) {
      if (v->depth.type() != CV_32FC1 || v->depth.size() != v->crop.size())
        throw std::runtime_error("depth crop of the wrong type or size");
      const cv::Mat nz = v->depth > 0;
      if (std::string(role) == "reference") p.score = cv::mean(v->depth, nz)[0];
      msg += std::string(msg.empty() ? "" : "; ") + role + " depth " +
             std::to_string(cv::countNonZero(nz)) + " mask " +
             std::to_string(v->mask.empty() ? -1 : cv::countNonZero(v->mask));
    }
    p.message = msg;
    return p;
  }
};

void Register(grop::MethodRegistry& registry) {
  grop::MethodInfo info;
  info.name = "depth-probe";
  info.description = "reports the depth and mask crops it gets (tests/grop/depth_test.cc)";
  info.wants_depth = true;
  info.wants_masks = true;
  registry.Register(info, [](const grop::Options&) { return std::make_unique<DepthProbe>(); });
}

}  // namespace

GROP_PLUGIN(Register)
