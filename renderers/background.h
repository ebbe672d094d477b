// Backgrounds behind rendered objects, blended as PROTOCOL.md ("Objaverse pairs") says: the
// alpha is blurred with a 3x3 Gaussian and out = a * object + (1 - a) * background.
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "grop/json_fields.h"

namespace grop {
class Rng;
}

namespace grop::render {

struct BackgroundOptions {
  enum class Kind { kTransparent, kColor, kNoise, kImages };
  Kind kind = Kind::kTransparent;
  cv::Vec3b color = {0, 0, 0};  // RGB, for kColor
  // For kImages: a folder of the user's images (e.g. COCO train2017), searched recursively for
  // .jpg/.jpeg/.png; each view draws one (sorted list, seeded draw), resized to cover the view and
  // centre-cropped.
  std::filesystem::path folder;

  // "transparent", "color:R,G,B", "noise", or "images:FOLDER". Throws UsageError.
  static BackgroundOptions Parse(const std::string& spec);
  OrderedJson ToJson() const;
};

// The sorted image files of options.folder (empty unless kImages). Throws UsageError when the
// folder has none.
std::vector<std::filesystem::path> ListBackgroundImages(const BackgroundOptions& options);

// Composites an RGBA render (CV_8UC4) over the background; returns RGBA with alpha 255, or the
// input unchanged for kTransparent. Draws from rng only for kNoise and kImages.
cv::Mat ApplyBackground(const cv::Mat& rgba, const BackgroundOptions& options,
                        const std::vector<std::filesystem::path>& images, Rng& rng);

}  // namespace grop::render
