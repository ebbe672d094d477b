// Pair protocols: how a benchmark's reference/query pairs are drawn from a dataset, exactly as
// PROTOCOL.md says, from a fixed seed so that the lists can be published and hashed.
//
// Every draw uses grop::Rng seeded from the protocol's seed and a key naming the item (object,
// pair id, view role), so the lists do not depend on thread count or iteration order, and box
// jitter at different levels reuses the same uniforms (only the boxes change, monotonically in
// the level).
//
// Pair ids: "OBJECT:REFKEY:QUERYKEY" with the views' dataset keys (datasets.h).
// Every view carries extra fields: `image_size` [w, h] (for jitter clipping), `object_bbox`
// (the box before squaring and jitter), `t` (translation, dataset units), and `mask` when the
// dataset has mask files.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "grop/datasets.h"
#include "grop/pair_list.h"

namespace grop {
class Rng;
}

namespace grop::pairs {

// The default seed of every published list.
inline constexpr uint64_t kDefaultSeed = 0;

// The rules every protocol shares (LINEMOD, Objaverse, captures: capture.h), written once.
//
// Every ordered pair (i, j) of `rotations` whose geodesic angle is strictly below max_angle_deg,
// in (i, j) order; (i, i) only with self_pairs.
std::vector<std::pair<size_t, size_t>> PairsBelowAngle(const std::vector<Mat3>& rotations,
                                                       double max_angle_deg, bool self_pairs);
// k distinct indices of [0, n) (k <= n), by a partial Fisher-Yates shuffle, sorted.
std::vector<size_t> DrawIndices(size_t n, size_t k, Rng& rng);
// A pair-list view from a dataset view, with object_box squared and clipped as its bbox and the
// extra fields named above (image_size, object_bbox, t, mask).
PairView MakePairView(const DatasetView& v, const Box& object_box);
// Jitters both boxes of a pair at `level` (PROTOCOL.md, Box jitter) from the seed and the pair
// id; level 0 leaves them.
void JitterPair(Pair& p, double level, uint64_t seed);

// LINEMOD (BOP `lm`) and LINEMOD-Occluded (`lmo`), PROTOCOL.md "LINEMOD pairs".
struct LinemodOptions {
  std::string protocol = "linemod";  // or "lmo" (scene 2, cat/driller/duck)
  std::string split = "test";        // test: unseen objects; train: the training objects
  std::vector<std::string> objects;  // empty: the protocol's objects for the split
  uint64_t seed = kDefaultSeed;
  double max_angle_deg = 90.0;  // between in-plane-free rotations, strictly below
  int pairs_per_object = 1000;
  int min_visib_px = 25;  // instances with fewer visible pixels are skipped
  double jitter = 0.0;
  int crop_size = 256;  // recorded in the header; runners crop at the method's size
  std::string name;     // list name; default "<protocol>-<split>"
};
// The objects a LINEMOD-style protocol uses by default.
std::vector<std::string> LinemodObjects(const std::string& protocol, const std::string& split);
PairList MakeLinemodPairs(const Dataset& dataset, const LinemodOptions& options);

// Objaverse-style view folders (Zero123 renders, `grop render` folders), PROTOCOL.md
// "Objaverse pairs". Also the rules of the built-in GROP-Synth benchmark.
struct ObjaverseOptions {
  std::string protocol = "objaverse";  // recorded; "synth" for GROP-Synth
  std::string split = "test";
  // The last `test_objects` folders (sorted by name) are the unseen test objects, the rest train.
  // -1: every folder belongs to the split (the dataset holds one family only, as GROP-Synth).
  int test_objects = 128;
  uint64_t seed = kDefaultSeed;
  double max_angle_deg = 90.0;  // between the views' rotations, strictly below; self-pairs kept
  bool inplane = true;          // test split: random in-plane rotation of the query
  std::string backgrounds;      // folder of images for a seeded background per view, or ""
  int max_pairs = 0;            // > 0: draw this many pairs (train lists); 0: all
  double jitter = 0.0;
  int crop_size = 256;
  std::string name;
  // Only the pairs of a view with itself (the sanity lists: the query is the reference view
  // turned in-plane, R_gt = RotZ(inplane_deg)); the header records `self_pairs_only: true`. The
  // pairs, angles and boxes are those of the same pairs in the full list (same seed and ids).
  bool self_pairs_only = false;
};
PairList MakeObjaversePairs(const Dataset& dataset, const ObjaverseOptions& options);

// The same pairs with the boxes jittered at `level` (PROTOCOL.md, Box jitter); the list's own
// boxes must be the un-jittered square boxes (jitter 0). Name gets "-jitterL" appended.
PairList JitterVariant(const PairList& base, double level);

// A seeded subset with up to `per_object` pairs of every object (a smaller list for quick runs).
PairList SubsetPerObject(const PairList& base, int per_object, uint64_t seed,
                         const std::string& name);

}  // namespace grop::pairs
