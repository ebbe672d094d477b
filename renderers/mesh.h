// A triangle mesh as the renderers consume it, independent of any file format or GL backend.
//
// Units and frames: positions are in the mesh's own units (millimetres for BOP models; 1 = the
// largest bounding-box side for normalised meshes) in the object frame. Texture coordinates follow
// OpenGL's convention: (0, 0) is the bottom-left corner of the texture image, v up (what Assimp
// returns for OBJ, and for glTF after its own flip). Texture images are stored top row first
// (cv::Mat order).
#pragma once

#include <Eigen/Dense>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace grop::render {

using Vec3f = Eigen::Vector3f;
using Vec4f = Eigen::Vector4f;

// The base colour of a primitive: texture(uv) * factor when there is a texture (and UVs),
// otherwise the vertex colour when there are vertex colours, otherwise factor. Linear 0..1 RGBA
// (no sRGB conversion anywhere: colours are passed through as 8-bit values / 255).
struct Material {
  std::string name;
  Vec4f factor = Vec4f(0.8f, 0.8f, 0.8f, 1.0f);
  cv::Mat texture;  // CV_8UC4, RGBA, top row first; empty for none
};

// One draw call: an indexed triangle list with one material.
struct Primitive {
  std::vector<float> positions;   // x, y, z per vertex
  std::vector<float> normals;     // x, y, z per vertex (unit), or empty: flat normals are made
  std::vector<float> uvs;         // u, v per vertex, or empty
  std::vector<float> colors;      // r, g, b, a per vertex in 0..1, or empty
  std::vector<uint32_t> indices;  // 3 per triangle
  int material = 0;               // index into Mesh::materials

  size_t VertexCount() const { return positions.size() / 3; }
  size_t TriangleCount() const { return indices.size() / 3; }
};

struct Mesh {
  std::string name;  // for messages: usually the source file
  std::vector<Primitive> primitives;
  std::vector<Material> materials;

  size_t TriangleCount() const;
  // Axis-aligned bounds of all vertices; throws std::invalid_argument for a mesh without vertices.
  void Bounds(Vec3f* lo, Vec3f* hi) const;
  // Throws std::invalid_argument (naming `name`) when the mesh is not renderable: no triangles,
  // indices out of range, attribute arrays of the wrong length, a bad material index, or a
  // non-finite position.
  void Check() const;
  // p -> scale * (p - center) on every position (normals are unchanged: scale > 0).
  void Transform(double scale, const Eigen::Vector3d& center);
};

// Objaverse-style normalisation (Zero123, PROTOCOL.md): the scale and centre that make the
// largest side of the bounding box 1 and centre the box at the origin; object point =
// scale * (mesh point - center).
struct Normalization {
  double scale = 1.0;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
};
Normalization UnitCubeNormalization(const Mesh& mesh);

}  // namespace grop::render
