// `zsp`: the zero-shot baseline ZSP (Goodwin, Vaze, Havoutis, Posner: "Zero-Shot Category-Level
// Object Pose Estimation", ECCV 2022), applied to relative pose as the GROP paper did (its seventh
// column: Acc@30 4.2 Objaverse, 10.7 LINEMOD, 25.7 CO3D). No training.
//
// 1. Dense descriptors of both crops from a pretrained network. ZSP uses DINO ViT-S/8 patch
//    features, which are not to be had here; this uses the shared pretrained XFeat (nets/xfeat.h,
//    the published weights of xfeat-lg and xfeat-dense): the crop resized by `upscale` (2: 64 x
//    64 cells of 4 crop pixels, about DINO-S/8's 55 x 55 at stride 4 on 224 px), one
//    L2-normalised 64-d descriptor per cell at the cell's centre.
// 2. Only cells on the object: inside the view's mask where the list has masks, else where the
//    depth is non-zero (rendered and model depth are zero off the object).
// 3. ZSP's correspondences: for every reference cell, its nearest query cell by cosine and that
//    one's nearest reference cell; the cyclical distance is how far the round trip lands from
//    where it started (0 for best buddies); the `top_k` cells of least cyclical distance are kept
//    (zsp_geometry.h; 500 by default, ZSP's 50 with --set top_k=50, see ZspOptions).
// 4. Each matched cell lifted to 3D with its view's depth and the crop's intrinsics
//    (z K_crop^-1 (u, v, 1)); the rotation from a RANSAC over three-point rigid fits
//    (Eigen::umeyama, no scale: both views' depth are in metres), refined on the inliers.
//    Seeded from `seed` and the pair id: rows do not depend on the thread count.
// In-plane turns: XFeat's descriptors follow a turn of the image only up to about 90 degrees, and
// the GROP-Synth queries are turned by up to 180, so (as xfeat-lg and xfeat-dense do) the query
// is also described turned by quarter turns (`turns` 4: exact pixel permutations, its depth and
// mask with it), and the turn whose rigid fit has the most inliers is kept (ties: the lower RMS
// residual). DINO's features are no more rotation-invariant; ZSP itself does not search turns.
//
// The rule for what ZSP cannot answer: a pair whose views have no depth (a list made without
// --depth, docs/depth.md), or fewer than `min_inliers` rigid inliers among the lifted
// correspondences, gives the identity with status `fallback` and the cause and counts in the
// message, as the feature matchers do.
#pragma once

#include <memory>
#include <string>

#include "baselines/zsp_geometry.h"
#include "grop/method.h"

namespace grop::baselines {

struct ZspOptions {
  std::string xfeat_weights;  // "" = the shipped nets/weights/xfeat.onnx
  double upscale = 2.0;       // crop resize before the network (cell = 8 / upscale crop px)
  // Correspondences kept by cyclical distance. ZSP's K is 50 of DINO-S/8's 28 x 28 = 784 patches;
  // the 64 x 64 XFeat cells here are 5 times as many, and on the first 150 pairs of the in-plane
  // sanity list K = 50 was within 15 degrees on 84.7% of them, 200 on 94.7%, 500 on 98.7%
  // (docs/depth.md, "Measured"): the default is 500, --set top_k=50 is ZSP's count.
  int top_k = 500;
  int turns = 4;          // query quarter turns tried: 1, 2 or 4
  bool use_masks = true;  // the views' masks where given (else the non-zero depth)
  int threads = 1;        // LibTorch threads of the network (0: every core)
  uint64_t seed = 0;      // RANSAC, with the pair id
  RigidRansacOptions ransac;
  void Check() const;  // throws UsageError naming the field
};

class ZspMethod : public Method {
 public:
  explicit ZspMethod(const ZspOptions& options);  // loads XFeat
  ~ZspMethod() override;
  Prediction Predict(const PairInput& pair) override;

 private:
  struct Net;
  ZspOptions options_;
  std::unique_ptr<Net> net_;
};

MethodInfo ZspMethodInfo();
ZspOptions ZspOptionsFrom(const Options& options);
std::unique_ptr<Method> CreateZspMethod(const Options& options);

}  // namespace grop::baselines
