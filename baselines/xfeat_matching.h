// The learned feature-matching baselines, on the pretrained networks of nets/ (XFeat and
// LighterGlue, published weights shipped in nets/weights/), with the same two-view geometry and
// fallback rules as `sparse` and `dense` (relative_pose.h):
//
// - `xfeat-lg` (the paper's SuperGlue row, PROTOCOL.md "Feature-matching baselines"): XFeat
//   keypoints and descriptors on both crops (XFeat's detectAndCompute: heatmap peaks by 5x5
//   non-maximum suppression above `detection_threshold`, scored by heatmap x reliability, the
//   `top_k` best, refined to sub-pixel by a quadratic fit of the heatmap, descriptors sampled
//   bicubically and L2-normalised; nets/xfeat.h), only inside each crop's content mask
//   (image_mask.h), matched by LighterGlue (nets/lighterglue.h) with its confidence threshold
//   `min_conf`.
// - `xfeat-dense` (the paper's LoFTR row): XFeat's semi-dense mode (extractDense): the crop,
//   resized by `upscale`, gives one descriptor per 8x8 cell; the `top_k` most reliable cells of
//   each crop are matched by mutual nearest neighbours of their descriptors (cosine at least
//   `min_cossim`). XFeat's own refinement (the fine-matcher MLP of "XFeat*", which predicts a
//   sub-cell offset) is not in the published weights, so each coarse match is refined by the
//   `dense` baseline's pyramidal Lucas-Kanade with the forward-backward check (dense.h) instead.
//
// In-plane rotation: XFeat's descriptors follow an in-plane turn of the image up to about 90
// degrees (measured in ../shared/weights/README.md) and GROP-Synth's queries carry up to 180, so
// the query is matched turned in-plane by k * 360 / `turns` degrees about its centre (default 4:
// quarter turns, exact pixel permutations; other counts resample), all turns through the network
// in one batch with the reference, and the turn with the most correspondences is kept, its
// points mapped back to the query crop's own pixels (as `dense` does), so that the pose is
// estimated with the crop's intrinsics unchanged.
//
// Both are registered with the built-in methods (FeatureMatchingMethods() in register.h).
#pragma once

#include <memory>
#include <string>

#include "baselines/dense.h"
#include "baselines/relative_pose.h"
#include "baselines/sparse.h"
#include "grop/method.h"

namespace grop::baselines {

struct XFeatMatchOptions {
  std::string mode = "lighterglue";  // lighterglue (xfeat-lg) | dense (xfeat-dense)
  std::string xfeat_weights;         // "" = the shipped nets/weights/xfeat.onnx
  std::string lighterglue_weights;   // "" = the shipped nets/weights/lighterglue_L3.onnx
  int turns = 4;                     // query turns tried: k * 360 / turns degrees, k < turns
  int mask_margin = 2;               // points at least this far from the crop's padding, pixels
  int threads = 1;                   // LibTorch threads of the network (0: every core)
  // xfeat-lg
  int top_k = 4096;                   // keypoints per crop (XFeat's default)
  double detection_threshold = 0.05;  // XFeat's heatmap threshold
  int nms_size = 5;                   // pixels, odd
  bool subpixel = true;               // quadratic sub-pixel refinement of the keypoints
  double min_conf = 0.1;              // LighterGlue's match confidence threshold (its default)
  // xfeat-dense
  double upscale = 2.0;       // crop resize before the network (XFeat's dense mode runs at 1.3x
                              // of 640-px images; a 256-px crop at 2x gives 64 x 64 cells)
  int dense_top_k = 2048;     // cells per crop, most reliable first
  double min_cossim = 0.0;    // mutual nearest neighbours with at least this cosine
  bool lk_refine = true;      // Lucas-Kanade refinement with the forward-backward check
  int window = 15;            // Lucas-Kanade window side, crop pixels (odd)
  int levels = 2;             // Lucas-Kanade pyramid levels
  double fb_threshold = 1.0;  // forward-backward consistency, crop pixels

  void Check() const;  // throws UsageError naming the field
};

// Correspondences between two RGB crops by XFeat (+ LighterGlue); one instance per thread.
class XFeatMatcher {
 public:
  explicit XFeatMatcher(const XFeatMatchOptions& options);  // loads the networks
  ~XFeatMatcher();
  Correspondences Correspond(const cv::Mat& rgb_ref, const cv::Mat& rgb_query);
  const XFeatMatchOptions& options() const { return options_; }

 private:
  struct Nets;
  XFeatMatchOptions options_;
  std::unique_ptr<Nets> nets_;
};

class XFeatMatchMethod : public Method {
 public:
  explicit XFeatMatchMethod(const Options& options, const std::string& mode);
  Prediction Predict(const PairInput& pair) override;

 private:
  std::string name_;
  XFeatMatcher matcher_;
  RelativePoseOptions pose_;
};

// "xfeat-lg" and "xfeat-dense" with their options (and RelativePoseOptionSpecs()).
MethodInfo XFeatLgMethodInfo();
MethodInfo XFeatDenseMethodInfo();
XFeatMatchOptions XFeatMatchOptionsFrom(const Options& options, const std::string& mode);

}  // namespace grop::baselines
