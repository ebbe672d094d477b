// Procedural objects: GROP's built-in, download-free stand-in for Objaverse.
//
// An object is 3 to 6 parts (boxes, cylinders, cones, UV spheres, tori), each with its own
// random size per axis, orientation and position around a larger body part, and its own
// procedural texture (stripes or smooth noise, overlaid with colour patches and text-like marks
// drawn with OpenCV's Hershey fonts). Boxes take a different region of their texture on every
// face. Random placement, sizes and textures make the objects clearly non-symmetric (no rotation
// but the identity maps one onto itself, up to a vanishing chance).
//
// Every draw comes from grop::Rng seeded with ProceduralSeed(split, index), so an object is the
// same on every machine and thread count. The training and test families are disjoint by
// construction: the seed's lowest bit is the split.
//
// Output: a Mesh in object units, normalised like Objaverse objects for Zero123 (largest
// bounding-box side 1, box centred at the origin); one Primitive and one textured Material per
// part; smooth analytic normals; UVs in OpenGL's convention.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "renderers/mesh.h"

namespace grop::render {

enum class Split { kTrain, kTest };
std::string_view SplitName(Split split);     // "train", "test"
Split SplitFromName(std::string_view name);  // throws UsageError for anything else

struct ProceduralOptions {
  int texture_size = 256;  // texture side per part, pixels (16..2048)
  int min_parts = 3, max_parts = 6;
  void Check() const;  // throws UsageError
};

// 2 * index + (split == kTest): train seeds are even, test seeds odd. index >= 0.
uint64_t ProceduralSeed(Split split, int64_t index);
// "train-000012", "test-000003": folder names used by `grop render --procedural`.
std::string ProceduralName(Split split, int64_t index);

Mesh MakeProceduralObject(uint64_t seed, const ProceduralOptions& options = {});
inline Mesh MakeProceduralObject(Split split, int64_t index,
                                 const ProceduralOptions& options = {}) {
  return MakeProceduralObject(ProceduralSeed(split, index), options);
}

}  // namespace grop::render
