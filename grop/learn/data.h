// Training data for every learned method: crops from a pair list, made by the same crop code as
// `grop run` (view_loader.h, crop.h), with the augmentations of PROTOCOL.md, in a seeded order.
//
// Augmentations (training only), each drawn per (epoch, pair) from Rng(seed, key):
// - in-plane rotation, with probability `inplane_prob`: the query image (and its mask) turned by
//   theta ~ U(-inplane_max_deg, inplane_max_deg) (default 180) degrees about the principal point,
//   R_gt becoming RotZ(theta) R_gt; the box is taken from the rotated mask (or the rotated box when
//   the view has no mask). A turn that would leave less than half of the object's box inside the
//   image (a real object near the frame's edge: LM-O) is not made, and the query stays unturned;
// - background, with probability `background_prob`, for views with an alpha channel: a random
//   window of a random image from `backgrounds` (its side U(0.25, 1) of the largest window of the
//   view's aspect, flipped left-right half the time; the images decoded once and kept, shrunk to a
//   shorter side of at most 384 px), or, with no folder, seeded procedural noise, blended behind
//   the object with the 3x3-blurred alpha; otherwise the view's own background (black for RGBA);
// - occluder, with probability `occlude_prob` per view (default 0: PROTOCOL.md has none): another
//   training view's object (a seeded draw from the list, cut out by its alpha) pasted over the
//   view, its longer side U(0.3, 0.7) of the box's, its centre uniform in the box (the box stays:
//   real lists crop the visible box, and LM-O's occluders lie in it). Views without alpha get
//   none. Real LM-O pairs are mostly occluded views, which renders of one object never show;
// - photometric, with probability `photometric_prob` per view (default 0: PROTOCOL.md has none),
//   after the others, on the whole image: brightness, contrast, saturation and per-channel gains,
//   a Gaussian blur half the time, Gaussian pixel noise half the time (data.cc, Photometric for
//   the ranges). Real crops differ from renders in all of these.
// Ground truth frame: the cameras' rotation R_query R_reference^T (PROTOCOL.md), or, with
// `virtual_camera`, the rotation between the crops' virtual cameras V_q^T R V_r (the cameras
// looking through each crop's centre, after every augmentation: grop/virtual_camera.h), which is
// what a crop shows; a model trained so runs with the methods' `virtual_camera=true`.
#pragma once

#include <torch/torch.h>

#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "grop/pair_list.h"

namespace grop::learn {

struct DataOptions {
  int crop_size = 256;   // protocol crop, px (then resized to the model's input size)
  int input_size = 128;  // tensor side, px
  double inplane_prob = 0.5;
  // Training turns are drawn from U(-inplane_max_deg, inplane_max_deg) (PROTOCOL.md: 180); a
  // method that handles large turns at test time (`ours --set turns=4`) trains on +-45.
  double inplane_max_deg = 180.0;
  // With this probability both views are turned by one shared angle phi ~ U(-180, 180) (both
  // cameras rolled, R_gt becoming RotZ(phi) R_gt RotZ(phi)^T) before the query's own turn, so that
  // the views' absolute orientation (an "upright" pose of the training objects) carries no
  // information; only the relative turn does. 0 (default): as PROTOCOL.md.
  double shared_turn_prob = 0.0;
  double background_prob = 0.5;
  std::string backgrounds;        // folder of images, or "" for procedural noise
  double occlude_prob = 0.0;      // per view: another view's object pasted over it (above)
  double photometric_prob = 0.0;  // per view: colour, blur and noise (above)
  bool virtual_camera = false;    // ground truths between the crops' virtual cameras (above)
  uint64_t seed = 0;
  bool augment = true;  // false for validation
  // Without augmentation: turn every query by its own seeded angle U(-180, 180) as above, so
  // that validation pairs look like a test list that turns its queries (GROP-Synth and
  // Objaverse test lists do; training lists never do).
  bool inplane_all = false;
  int threads = 1;  // loader threads making one batch
};

struct Batch {
  torch::Tensor ref, qry;  // [B, 3, S, S], normalised (tensor.h)
  torch::Tensor R_gt;      // [B, 3, 3] float, query from reference (after augmentation)
  std::vector<std::string> pair_ids;
  // The global training step (epoch x steps per epoch + step), set by Train: what seeds a
  // model's per-step randomness (hypotheses, queries), so that a resumed run draws what an
  // uninterrupted one would.
  int64_t step = 0;
};

class PairData {
 public:
  PairData(const PairList& list, DataOptions options);
  size_t size() const { return list_.pairs.size(); }
  const PairList& list() const { return list_; }
  // The pair order of an epoch: a seeded permutation (identity without augmentation).
  std::vector<size_t> Order(int epoch) const;
  // One batch of the given pairs; deterministic for (epoch, ids) whatever the thread count.
  Batch Make(const std::vector<size_t>& indices, int epoch) const;

 private:
  void MakeOne(size_t index, int epoch, torch::Tensor& ref, torch::Tensor& qry,
               torch::Tensor& rgt) const;
  PairList list_;
  DataOptions o_;
  std::filesystem::path root_;
  std::vector<cv::Mat> backgrounds_;  // decoded once, RGB, shrunk (data.cc, LoadBackground)
};

// Splits a training list by object: the last `val_objects` objects (sorted by name) become the
// validation list, the rest the training list. Checkpoints are chosen on held-out training
// objects, never on the test objects.
std::pair<PairList, PairList> SplitByObject(const PairList& list, int val_objects);

}  // namespace grop::learn
