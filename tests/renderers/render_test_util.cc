#include "render_test_util.h"

namespace grop::render::testing {

Mesh UnitCube(const Vec4f& color) {
  Mesh m;
  m.name = "unit-cube";
  Primitive p;
  for (int f = 0; f < 6; ++f) {
    const int axis = f / 2;
    const float sign = f % 2 ? 1.0f : -1.0f;
    Vec3f n = Vec3f::Zero();
    n[axis] = sign;
    const Vec3f e1 = Vec3f::Unit((axis + 1) % 3), e2 = Vec3f::Unit((axis + 2) % 3);
    const uint32_t base = static_cast<uint32_t>(p.VertexCount());
    for (int k = 0; k < 4; ++k) {
      const float a = (k == 1 || k == 2) ? 0.5f : -0.5f, b = k >= 2 ? 0.5f : -0.5f;
      const Vec3f v = 0.5f * n + a * e1 + b * e2;
      p.positions.insert(p.positions.end(), {v.x(), v.y(), v.z()});
      p.normals.insert(p.normals.end(), {n.x(), n.y(), n.z()});
    }
    p.indices.insert(p.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
  }
  m.primitives.push_back(p);
  Material mat;
  mat.factor = color;
  m.materials.push_back(mat);
  return m;
}

Mesh TexturedQuad(const cv::Mat& rgba) {
  Mesh m;
  m.name = "textured-quad";
  Primitive p;
  p.positions = {-1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1, 0};
  p.normals = {0, 0, -1, 0, 0, -1, 0, 0, -1, 0, 0, -1};
  p.uvs = {0, 1, 1, 1, 1, 0, 0, 0};
  p.indices = {0, 1, 2, 0, 2, 3};
  m.primitives.push_back(p);
  Material mat;
  mat.factor = Vec4f(1, 1, 1, 1);
  mat.texture = rgba;
  m.materials.push_back(mat);
  return m;
}

cv::Mat QuadrantTexture() {
  cv::Mat t(64, 64, CV_8UC4);
  t(cv::Rect(0, 0, 32, 32)) = cv::Scalar(255, 0, 0, 255);
  t(cv::Rect(32, 0, 32, 32)) = cv::Scalar(0, 255, 0, 255);
  t(cv::Rect(0, 32, 32, 32)) = cv::Scalar(0, 0, 255, 255);
  t(cv::Rect(32, 32, 32, 32)) = cv::Scalar(255, 255, 255, 255);
  return t;
}

RenderRequest FrontView(MeshId id) {
  RenderRequest r;
  r.mesh = id;
  r.width = r.height = 128;
  r.K << 100, 0, 63.5, 0, 100, 63.5, 0, 0, 1;
  r.t = Vec3(0, 0, 3);
  r.light.ambient = 1.0;  // colours exactly the base colour
  r.light.diffuse = 0.0;
  return r;
}

}  // namespace grop::render::testing
