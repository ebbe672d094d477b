// Depth for a drawn pair list (`grop make-pairs --depth SOURCE`, docs/depth.md).
//
// A list's pairs, boxes and ground truths do not depend on depth: depth is attached to a list's
// views after the draw, so a depth-carrying list has exactly the pairs of the list without it
// (same ids, views and boxes), and only its hash differs (the views gain `depth` and
// `depth_scale`). The header's `protocol.depth` records the source:
// - `dataset`: the dataset's own depth images: a BOP dataset's `depth/` (sensor depth, with
//   scene_camera.json's depth_scale; recorded as `sensor`), a `grop render` folder's
//   `NNN_depth.png` (the renderer's camera z; recorded as `renderer`, object units read as metres);
// - `model`: each object's model (BOP `models/obj_OBJID.ply`, millimetres) rendered with OSMesa at
//   the view's annotated pose (cam_R_m2c, cam_t_m2c) and the image's K, camera z of the model
//   alone (no occlusion, nothing but the object), written as 16-bit PNGs of the image's size at
//   `depth_scale_mm` under `out_dir`; for datasets that ship no depth (../shared/data/lmo-mini).
#pragma once

#include <filesystem>
#include <string>

#include "grop/datasets.h"
#include "grop/pair_list.h"

namespace grop::pairs {

// Every view of `list` gets its dataset view's depth (matched by object and the keys in the pair
// id, "OBJECT:REFKEY:QUERYKEY"); throws UsageError naming the first view without one.
void AttachDatasetDepth(PairList& list, const Dataset& dataset);

struct ModelDepthOptions {
  std::filesystem::path out_dir;  // depth PNGs: OUT_DIR/OBJECT/KEY.png
  double depth_scale_mm = 0.1;    // millimetres per PNG step (0.1: up to 6.5 m)
  int threads = 0;                // renderer threads (0: every core)
};
// Renders each view's model depth (BOP datasets; see above) and attaches it. The depth paths
// are relative to the header's `dataset.depth_root` (set here to out_dir, absolute; `grop
// make-pairs` stores it relative to the list's folder, as dataset.root), which the runner uses
// for them instead of the dataset root.
void AttachModelDepth(PairList& list, const Dataset& dataset, const ModelDepthOptions& options);

}  // namespace grop::pairs
