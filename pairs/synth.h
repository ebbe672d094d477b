// GROP-Synth: the built-in benchmark, needing no download. Procedural objects (renderers/
// procedural.h) rendered with Zero123's camera protocol and paired by the Objaverse rules
// (protocols.h), sized like the paper's Objaverse split: 128 unseen test objects x 12 views,
// about 8,300 pairs; the training family (disjoint seeds) for the learned methods.
//
// Renders are cached: OUT/SPLIT/ holds one view folder per object and `render.json`, the
// parameters that made them; a cache whose parameters match is reused, one that differs is
// rendered again.
#pragma once

#include <filesystem>
#include <string>

#include "pairs/protocols.h"

namespace grop::pairs {

struct SynthOptions {
  std::filesystem::path cache = "data/grop-synth";  // renders go to cache/SPLIT/
  std::string split = "test";
  int objects = 128;  // test: the paper's 128 unseen objects; train: the family size
  int views = 12;
  int size = 256;
  uint64_t seed = kDefaultSeed;
  int threads = 0;  // renderer threads (0: all cores)
  bool quiet = false;
};

// Renders (or reuses) the views of a split and returns the folder holding them.
std::filesystem::path EnsureSynthRenders(const SynthOptions& options);

}  // namespace grop::pairs
