#include "renderers/mesh.h"

#include <cmath>
#include <stdexcept>

namespace grop::render {

size_t Mesh::TriangleCount() const {
  size_t n = 0;
  for (const auto& p : primitives) n += p.TriangleCount();
  return n;
}

void Mesh::Bounds(Vec3f* lo, Vec3f* hi) const {
  Vec3f a = Vec3f::Constant(INFINITY), b = Vec3f::Constant(-INFINITY);
  for (const auto& p : primitives)
    for (size_t i = 0; i + 2 < p.positions.size(); i += 3) {
      const Vec3f v(p.positions[i], p.positions[i + 1], p.positions[i + 2]);
      a = a.cwiseMin(v);
      b = b.cwiseMax(v);
    }
  if (!(a.array() <= b.array()).all()) throw std::invalid_argument(name + ": mesh has no vertices");
  *lo = a;
  *hi = b;
}

void Mesh::Check() const {
  auto fail = [&](const std::string& what) { throw std::invalid_argument(name + ": " + what); };
  if (TriangleCount() == 0) fail("no triangles");
  for (size_t k = 0; k < primitives.size(); ++k) {
    const Primitive& p = primitives[k];
    const std::string at = "primitive " + std::to_string(k) + ": ";
    const size_t n = p.VertexCount();
    if (p.positions.size() != 3 * n) fail(at + "positions not a multiple of 3");
    if (!p.normals.empty() && p.normals.size() != 3 * n) fail(at + "normals of wrong length");
    if (!p.uvs.empty() && p.uvs.size() != 2 * n) fail(at + "uvs of wrong length");
    if (!p.colors.empty() && p.colors.size() != 4 * n) fail(at + "colors of wrong length");
    if (p.indices.size() % 3) fail(at + "indices not a multiple of 3");
    for (uint32_t i : p.indices)
      if (i >= n) fail(at + "index " + std::to_string(i) + " out of range");
    for (float v : p.positions)
      if (!std::isfinite(v)) fail(at + "non-finite position");
    if (p.material < 0 || p.material >= static_cast<int>(materials.size()))
      fail(at + "material index out of range");
  }
  for (const auto& m : materials)
    if (!m.texture.empty() && m.texture.type() != CV_8UC4)
      fail("material '" + m.name + "': texture must be CV_8UC4 RGBA");
}

void Mesh::Transform(double scale, const Eigen::Vector3d& center) {
  for (auto& p : primitives)
    for (size_t i = 0; i + 2 < p.positions.size(); i += 3)
      for (int j = 0; j < 3; ++j)
        p.positions[i + j] = static_cast<float>(scale * (p.positions[i + j] - center[j]));
}

Normalization UnitCubeNormalization(const Mesh& mesh) {
  Vec3f lo, hi;
  mesh.Bounds(&lo, &hi);
  Normalization n;
  // In double: in float, hi - lo and lo + hi overflow to infinity for coordinates beyond
  // FLT_MAX / 2, and the normalised mesh came out NaN or collapsed to a point (tests/fuzz/
  // fuzz_mesh checks that normalised positions are finite and fill the unit cube).
  const Eigen::Vector3d l = lo.cast<double>(), h = hi.cast<double>();
  const double side = (h - l).maxCoeff();
  n.scale = side > 0 ? 1.0 / side : 1.0;
  n.center = 0.5 * (l + h);
  return n;
}

}  // namespace grop::render
