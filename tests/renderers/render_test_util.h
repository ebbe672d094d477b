// Meshes and helpers shared by the renderer tests.
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>

#include "renderers/mesh.h"
#include "renderers/renderer.h"

namespace grop::render::testing {

// The cube [-0.5, 0.5]^3 as 12 triangles with flat normals and the given colour.
Mesh UnitCube(const Vec4f& color = Vec4f(0.8f, 0.6f, 0.4f, 1));
// The square [-1, 1]^2 at z = 0 with texture coordinates: object (-1, -1) has uv (0, 1) (the
// texture's top-left), (1, 1) has uv (1, 0).
Mesh TexturedQuad(const cv::Mat& rgba);
// A 64x64 RGBA texture with quadrants: top-left red, top-right green, bottom-left blue,
// bottom-right white.
cv::Mat QuadrantTexture();
// The camera used by the colour tests: R = I, t = (0, 0, 3), so object x is image right and
// object y image down; 128x128 with f = 100.
RenderRequest FrontView(MeshId id);

}  // namespace grop::render::testing
