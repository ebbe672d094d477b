#include "renderers/procedural.h"

#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "grop/error.h"
#include "grop/random.h"
#include "grop/rotation.h"

namespace grop::render {

namespace {

cv::Scalar RandomColor(Rng& rng) {
  // HSV with decent saturation and value, converted by hand (no OpenCV colour tables).
  const double h = rng.Uniform(0, 6), s = rng.Uniform(0.35, 1.0), v = rng.Uniform(0.35, 1.0);
  const int i = static_cast<int>(h) % 6;
  const double f = h - std::floor(h), p = v * (1 - s), q = v * (1 - s * f),
               t = v * (1 - s * (1 - f));
  double r = 0, g = 0, b = 0;
  switch (i) {
    case 0:
      r = v, g = t, b = p;
      break;
    case 1:
      r = q, g = v, b = p;
      break;
    case 2:
      r = p, g = v, b = t;
      break;
    case 3:
      r = p, g = q, b = v;
      break;
    case 4:
      r = t, g = p, b = v;
      break;
    default:
      r = v, g = p, b = q;
      break;
  }
  return cv::Scalar(255 * r, 255 * g, 255 * b, 255);  // RGBA
}

cv::Mat MakeTexture(int size, Rng& rng) {
  cv::Mat tex(size, size, CV_8UC4);
  const cv::Scalar a = RandomColor(rng), b = RandomColor(rng);
  if (rng.Uniform() < 0.5) {  // stripes at a random angle and frequency
    const double ang = rng.Uniform(0, std::numbers::pi), freq = rng.Uniform(3, 12),
                 duty = rng.Uniform(0.2, 0.6);
    const double c = std::cos(ang), s = std::sin(ang);
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x) {
        const double u = (c * x + s * y) / size * freq;
        const cv::Scalar& col = (u - std::floor(u)) < duty ? a : b;
        tex.at<cv::Vec4b>(y, x) = cv::Vec4b(col[0], col[1], col[2], 255);
      }
  } else {  // smooth value noise between two colours
    const int g = 4 + static_cast<int>(rng.Below(6));
    cv::Mat grid(g, g, CV_32F);
    for (int i = 0; i < g * g; ++i) grid.at<float>(i) = static_cast<float>(rng.Uniform());
    cv::Mat up;
    cv::resize(grid, up, cv::Size(size, size), 0, 0, cv::INTER_CUBIC);
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x) {
        const double w = std::clamp(static_cast<double>(up.at<float>(y, x)), 0.0, 1.0);
        cv::Vec4b px;
        for (int c = 0; c < 3; ++c) px[c] = cv::saturate_cast<uint8_t>(a[c] * w + b[c] * (1 - w));
        px[3] = 255;
        tex.at<cv::Vec4b>(y, x) = px;
      }
  }
  const int patches = 2 + static_cast<int>(rng.Below(5));
  for (int i = 0; i < patches; ++i) {
    const cv::Scalar c = RandomColor(rng);
    const int py = static_cast<int>(rng.Below(size)), px = static_cast<int>(rng.Below(size));
    const cv::Point p(px, py);  // y drawn first: random.h, "Order of draws"
    const int r = static_cast<int>(size * rng.Uniform(0.04, 0.15));
    if (rng.Uniform() < 0.5)
      cv::circle(tex, p, r, c, cv::FILLED, cv::LINE_8);
    else
      cv::rectangle(tex, cv::Rect(p.x, p.y, 2 * r, r), c, cv::FILLED, cv::LINE_8);
  }
  const int marks = 1 + static_cast<int>(rng.Below(3));
  for (int i = 0; i < marks; ++i) {
    std::string text;
    const int len = 2 + static_cast<int>(rng.Below(5));
    for (int k = 0; k < len; ++k) text.push_back(static_cast<char>('A' + rng.Below(26)));
    const cv::Scalar c =
        rng.Uniform() < 0.5 ? cv::Scalar(20, 20, 20, 255) : cv::Scalar(240, 240, 240, 255);
    const double scale = size / 256.0 * rng.Uniform(0.6, 1.4);
    // y drawn first: random.h, "Order of draws".
    const int ty = static_cast<int>(size * rng.Uniform(0.15, 0.95));
    const int tx = static_cast<int>(rng.Below(size * 3 / 4));
    cv::putText(tex, text, cv::Point(tx, ty), cv::FONT_HERSHEY_SIMPLEX, scale, c,
                std::max(1, static_cast<int>(2 * scale)), cv::LINE_8);
  }
  return tex;
}

struct Builder {
  Primitive p;
  uint32_t Vertex(const Vec3& pos, const Vec3& n, double u, double v) {
    for (int c = 0; c < 3; ++c) p.positions.push_back(static_cast<float>(pos[c]));
    const Vec3 nn = n.normalized();
    for (int c = 0; c < 3; ++c) p.normals.push_back(static_cast<float>(nn[c]));
    p.uvs.push_back(static_cast<float>(u));
    p.uvs.push_back(static_cast<float>(v));
    return static_cast<uint32_t>(p.VertexCount() - 1);
  }
  void Tri(uint32_t a, uint32_t b, uint32_t c) { p.indices.insert(p.indices.end(), {a, b, c}); }
  void Quad(uint32_t a, uint32_t b, uint32_t c, uint32_t d) { Tri(a, b, c), Tri(a, c, d); }
  // A grid of (nu+1) x (nv+1) vertices from f(u, v) -> (pos, normal), u, v in [0, 1].
  template <typename F>
  void Grid(int nu, int nv, F f, double u0 = 0, double v0 = 0, double du = 1, double dv = 1) {
    const uint32_t first = static_cast<uint32_t>(p.VertexCount());
    for (int j = 0; j <= nv; ++j)
      for (int i = 0; i <= nu; ++i) {
        const double u = static_cast<double>(i) / nu, v = static_cast<double>(j) / nv;
        Vec3 pos, n;
        f(u, v, &pos, &n);
        Vertex(pos, n, u0 + du * u, v0 + dv * v);
      }
    for (int j = 0; j < nv; ++j)
      for (int i = 0; i < nu; ++i) {
        const uint32_t a = first + j * (nu + 1) + i;
        Quad(a, a + 1, a + nu + 2, a + nu + 1);
      }
  }
};

// Unit-sized shapes centred at the origin (about [-0.5, 0.5]^3).
Primitive Box() {
  Builder b;
  for (int f = 0; f < 6; ++f) {
    const int axis = f / 2;
    const double sign = f % 2 ? 1 : -1;
    Vec3 n = Vec3::Zero();
    n[axis] = sign;
    const Vec3 e1 = Vec3::Unit((axis + 1) % 3), e2 = Vec3::Unit((axis + 2) % 3);
    b.Grid(
        1, 1,
        [&](double u, double v, Vec3* p, Vec3* nn) {
          *p = 0.5 * n + (u - 0.5) * e1 + (v - 0.5) * e2;
          *nn = n;
        },
        (f % 3) / 3.0, (f / 3) / 2.0, 1 / 3.0, 1 / 2.0);
  }
  return b.p;
}

Primitive Cylinder(double top_radius) {
  Builder b;
  constexpr int kSeg = 32;
  const double slope = 0.5 - top_radius;  // radius change per unit height (bottom radius 0.5)
  b.Grid(
      kSeg, 1,
      [&](double u, double v, Vec3* p, Vec3* n) {
        const double a = 2 * std::numbers::pi * u, r = 0.5 + (top_radius - 0.5) * v;
        *p = Vec3(r * std::cos(a), r * std::sin(a), v - 0.5);
        *n = Vec3(std::cos(a), std::sin(a), slope);
      },
      0, 0.25, 1, 0.75);
  for (int cap = 0; cap < 2; ++cap) {
    const double r = cap ? top_radius : 0.5, z = cap ? 0.5 : -0.5;
    if (r <= 0) continue;
    const Vec3 n(0, 0, cap ? 1 : -1);
    const uint32_t c = b.Vertex(Vec3(0, 0, z), n, 0.25 + 0.5 * cap, 0.125);
    const uint32_t first = static_cast<uint32_t>(b.p.VertexCount());
    for (int i = 0; i <= kSeg; ++i) {
      const double a = 2 * std::numbers::pi * i / kSeg;
      b.Vertex(Vec3(r * std::cos(a), r * std::sin(a), z), n, 0.25 + 0.5 * cap + 0.2 * std::cos(a),
               0.125 + 0.1 * std::sin(a));
    }
    for (int i = 0; i < kSeg; ++i) b.Tri(c, first + i, first + i + 1);
  }
  return b.p;
}

Primitive Sphere() {
  Builder b;
  b.Grid(32, 16, [](double u, double v, Vec3* p, Vec3* n) {
    const double a = 2 * std::numbers::pi * u, e = std::numbers::pi * (v - 0.5);
    *n = Vec3(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
    *p = 0.5 * *n;
  });
  return b.p;
}

Primitive Torus(double minor) {
  Builder b;
  const double major = 0.5 - minor;
  b.Grid(32, 16, [&](double u, double v, Vec3* p, Vec3* n) {
    const double a = 2 * std::numbers::pi * u, c = 2 * std::numbers::pi * v;
    *n = Vec3(std::cos(c) * std::cos(a), std::cos(c) * std::sin(a), std::sin(c));
    *p = Vec3(major * std::cos(a), major * std::sin(a), 0) + minor * *n;
  });
  return b.p;
}

// Scales per axis, rotates and moves a part; normals by the inverse transpose.
void Place(Primitive* p, const Vec3& scale, const Mat3& rot, const Vec3& offset) {
  for (size_t i = 0; i < p->positions.size(); i += 3) {
    Vec3 v(p->positions[i], p->positions[i + 1], p->positions[i + 2]);
    Vec3 n(p->normals[i], p->normals[i + 1], p->normals[i + 2]);
    v = rot * v.cwiseProduct(scale) + offset;
    n = (rot * n.cwiseQuotient(scale)).normalized();
    for (int c = 0; c < 3; ++c) {
      p->positions[i + c] = static_cast<float>(v[c]);
      p->normals[i + c] = static_cast<float>(n[c]);
    }
  }
}

}  // namespace

std::string_view SplitName(Split split) {
  return split == Split::kTrain ? "train" : "test";
}

Split SplitFromName(std::string_view name) {
  if (name == "train") return Split::kTrain;
  if (name == "test") return Split::kTest;
  throw UsageError("split must be 'train' or 'test', got '" + std::string(name) + "'");
}

void ProceduralOptions::Check() const {
  if (texture_size < 16 || texture_size > 2048)
    throw UsageError("procedural: texture_size must be in 16..2048");
  if (min_parts < 1 || max_parts < min_parts || max_parts > 32)
    throw UsageError("procedural: need 1 <= min_parts <= max_parts <= 32");
}

uint64_t ProceduralSeed(Split split, int64_t index) {
  if (index < 0) throw UsageError("procedural: object index must be >= 0");
  return 2 * static_cast<uint64_t>(index) + (split == Split::kTest ? 1 : 0);
}

std::string ProceduralName(Split split, int64_t index) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%s-%06lld", std::string(SplitName(split)).c_str(),
                static_cast<long long>(index));
  return buf;
}

Mesh MakeProceduralObject(uint64_t seed, const ProceduralOptions& options) {
  options.Check();
  Rng rng(seed, "grop-procedural-v1");
  Mesh mesh;
  mesh.name = "procedural-" + std::to_string(seed);
  const int parts =
      options.min_parts + static_cast<int>(rng.Below(options.max_parts - options.min_parts + 1));
  for (int k = 0; k < parts; ++k) {
    Primitive p;
    switch (rng.Below(5)) {
      case 0:
        p = Box();
        break;
      case 1:
        p = Cylinder(0.5 * rng.Uniform(0.4, 1.0));
        break;
      case 2:
        p = Cylinder(0.0);
        break;  // cone
      case 3:
        p = Sphere();
        break;
      default:
        p = Torus(rng.Uniform(0.08, 0.2));
        break;
    }
    // The first part is the body; the others sit around it, half sunk into it.
    const double size = k == 0 ? 1.0 : rng.Uniform(0.3, 0.7);
    // z, y, x: random.h, "Order of draws".
    const double sz = rng.Uniform(0.4, 1.0), sy = rng.Uniform(0.4, 1.0), sx = rng.Uniform(0.4, 1.0);
    const Vec3 scale = size * Vec3(sx, sy, sz);
    const Mat3 rot = RandomRotation(rng);
    Vec3 offset = Vec3::Zero();
    if (k > 0) {
      const double z = rng.Normal(), y = rng.Normal(), x = rng.Normal();  // random.h, order
      const Vec3 d(x, y, z);
      offset = rng.Uniform(0.25, 0.45) * d.normalized();
    }
    Place(&p, scale, rot, offset);
    Material m;
    m.name = "part_" + std::to_string(k);
    m.factor = Vec4f(1, 1, 1, 1);
    m.texture = MakeTexture(options.texture_size, rng);
    p.material = k;
    mesh.materials.push_back(std::move(m));
    mesh.primitives.push_back(std::move(p));
  }
  const Normalization n = UnitCubeNormalization(mesh);
  mesh.Transform(n.scale, n.center);
  return mesh;
}

}  // namespace grop::render
