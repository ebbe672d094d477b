// A tiny 3D-aware verifier configuration for fast tests (32 px input, one reasoning block).
#pragma once

#include "methods/ours/model.h"

namespace grop::testing {

inline ours::OursConfig TinyOursConfig() {
  ours::OursConfig c;
  c.input_size = 32;
  c.feature_size = 8;
  c.enc_channels = 32;
  c.c3d = 8;
  c.dim = 64;
  c.heads = 2;
  c.blocks = 1;
  c.c3d_out = 4;
  c.agg_dim = 8;
  return c;
}

}  // namespace grop::testing
