#include "rendered_views.h"

#include <Eigen/Geometry>
#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "renderers/procedural.h"

namespace grop::testing {

namespace {

// Gives every texture of `mesh` fine detail, seeded: 40 sharp-edged discs and rectangles of
// random colours (corners and blobs at several scales, as natural textures have), then fine
// fractal luminance noise (octaves of random values from 16 to 128 cells per side, bicubically
// upsampled, amplitude 0.7 per octave) multiplied in, around 0.8 of the colour so that bright
// colours do not saturate.
void AddFineDetail(render::Mesh* mesh, uint64_t seed) {
  cv::RNG rng(seed * 2654435761u + 7);
  for (auto& m : mesh->materials) {
    if (m.texture.empty()) continue;
    const cv::Size size = m.texture.size();
    const int n = size.width;
    for (int k = 0; k < 40; ++k) {
      // Several draws never share a call's arguments: grop/random.h, "Order of draws".
      const int red = rng.uniform(0, 256), green = rng.uniform(0, 256), blue = rng.uniform(0, 256);
      const cv::Scalar colour(blue, green, red, 255);
      const int cy = rng.uniform(0, size.height), cx = rng.uniform(0, n);
      const cv::Point c(cx, cy);
      const int r = rng.uniform(n / 50 + 1, n / 12 + 2);
      if (k % 2)
        cv::circle(m.texture, c, r, colour, cv::FILLED, cv::LINE_AA);
      else
        cv::rectangle(m.texture, c, c + cv::Point(r, rng.uniform(n / 50 + 1, n / 12 + 2)), colour,
                      cv::FILLED);
    }
    cv::Mat acc(size, CV_32F, cv::Scalar(0)), up;
    double amplitude = 1, total = 0;
    for (int cells = 16; cells <= std::max(16, n / 2); cells *= 2, amplitude *= 0.7) {
      cv::Mat coarse(cells, cells, CV_32F);
      rng.fill(coarse, cv::RNG::UNIFORM, -1.0, 1.0);
      cv::resize(coarse, up, size, 0, 0, cv::INTER_CUBIC);
      acc += amplitude * up;
      total += amplitude;
    }
    for (int y = 0; y < size.height; ++y) {
      auto* px = m.texture.ptr<cv::Vec4b>(y);
      const float* a = acc.ptr<float>(y);
      for (int x = 0; x < size.width; ++x) {
        const double gain = 0.8 * std::clamp(1.0 + 0.6 * a[x] / total, 0.2, 1.8);
        for (int c = 0; c < 3; ++c) px[x][c] = cv::saturate_cast<uint8_t>(px[x][c] * gain);
      }
    }
  }
}

render::Mesh Object(int64_t test_index, bool fine_detail) {
  render::Mesh mesh = render::MakeProceduralObject(render::Split::kTest, test_index);
  if (fine_detail) AddFineDetail(&mesh, static_cast<uint64_t>(test_index));
  return mesh;
}

// The renderer settings the matching tests' thresholds were measured on (GL multisampling, 4
// samples), fixed here so that a change of the renderer's default does not move the fixtures.
// Measured when the default became 2 x 2 supersampling: on these views dense stays within 5
// degrees at 20 degrees apart on 9-12 of the 24 sampled pairs whatever the anti-aliasing
// (multisample 4: 12, supersample 2x2: 10, 3x3: 11, none: 9; sparse 16-20), but which pairs
// those are moves, and test object 4 went from 1.8 to 8.3 degrees at 2 x 2 (1.2 at 3 x 3, 1.1
// without anti-aliasing): the estimator's known fragility (matching_test.cc), not a bias of the
// renders (renderer_test.cc checks that every anti-aliasing mode is centred on the pixel grid).
render::RendererOptions FixtureRenderer() {
  render::RendererOptions o;
  o.msaa_samples = 4;
  o.antialiasing = render::AntiAliasing::kMultisample;
  return o;
}

}  // namespace

RenderedObject::RenderedObject(int64_t test_index, bool fine_detail)
    : renderer_(render::CreateRenderer(render::Backend::kOsMesa, FixtureRenderer())),
      mesh_(renderer_->Add(Object(test_index, fine_detail))) {}

RenderedObject::~RenderedObject() = default;

cv::Mat RenderedObject::View(const Mat3& K, const Mat3& R, const Vec3& t, int size) const {
  render::RenderRequest rq;
  rq.mesh = mesh_;
  rq.K = K;
  rq.R = R;
  rq.t = t;
  rq.width = rq.height = size;
  rq.want_depth = rq.want_mask = false;
  const cv::Mat rgba = renderer_->Render(rq).color;
  cv::Mat rgb(size, size, CV_8UC3);
  for (int y = 0; y < size; ++y) {
    const auto* s = rgba.ptr<cv::Vec4b>(y);
    auto* d = rgb.ptr<cv::Vec3b>(y);
    for (int x = 0; x < size; ++x)
      for (int c = 0; c < 3; ++c) d[x][c] = static_cast<uint8_t>((s[x][c] * s[x][3] + 127) / 255);
  }
  return rgb;
}

cv::Mat RenderedObject::Depth(const Mat3& K, const Mat3& R, const Vec3& t, int size) const {
  render::RenderRequest rq;
  rq.mesh = mesh_;
  rq.K = K;
  rq.R = R;
  rq.t = t;
  rq.width = rq.height = size;
  rq.want_color = rq.want_mask = false;
  return renderer_->Render(rq).depth;
}

Mat3 AxisAngleDeg(const Vec3& axis, double deg) {
  return Eigen::AngleAxisd(RadFromDeg(deg), axis.normalized()).toRotationMatrix();
}

Mat3 CropK(double f, double cx, double cy) {
  Mat3 K = Mat3::Identity();
  K(0, 0) = K(1, 1) = f;
  K(0, 2) = cx;
  K(1, 2) = cy;
  return K;
}

RenderedScene MakeRenderedScene(const RenderedObject& object, const std::string& id,
                                double angle_deg, const Vec3& axis, double roll_deg,
                                const Mat3& K_query) {
  RenderedScene s;
  const Mat3 R_ref = RotX(-0.5) * RotY(0.4);
  const Mat3 R_query = RotZ(RadFromDeg(roll_deg)) * AxisAngleDeg(axis, angle_deg) * R_ref;
  const Vec3 t(0, 0, 2.0);
  s.pair.pair_id = id;
  s.pair.reference.K_crop = CropK(380, 127.5, 127.5);
  s.pair.query.K_crop = K_query;
  s.pair.reference.crop = object.View(s.pair.reference.K_crop, R_ref, t, 256);
  s.pair.query.crop = object.View(s.pair.query.K_crop, R_query, t, 256);
  s.R_gt = R_query * R_ref.transpose();
  return s;
}

RenderedScene MakeRenderedDepthScene(const RenderedObject& object, const std::string& id,
                                     double angle_deg, const Vec3& axis, double roll_deg,
                                     const Mat3& K_query) {
  RenderedScene s = MakeRenderedScene(object, id, angle_deg, axis, roll_deg, K_query);
  const Mat3 R_ref = RotX(-0.5) * RotY(0.4);
  const Mat3 R_query = RotZ(RadFromDeg(roll_deg)) * AxisAngleDeg(axis, angle_deg) * R_ref;
  const Vec3 t(0, 0, 2.0);
  s.pair.reference.depth = object.Depth(s.pair.reference.K_crop, R_ref, t, 256);
  s.pair.query.depth = object.Depth(s.pair.query.K_crop, R_query, t, 256);
  s.pair.reference.mask = s.pair.reference.depth > 0;
  s.pair.query.mask = s.pair.query.depth > 0;
  return s;
}

RenderedSample MeasureRenderedSample(Method& method, const std::string& label,
                                     const Mat3& K_query) {
  RenderedSample r;
  for (int64_t object = 0; object < 8; ++object) {
    const RenderedObject o(object);
    for (const Vec3& axis : {Vec3(0.3, 1.0, 0.2), Vec3(1, 0.2, -0.3), Vec3(-0.2, 0.4, 1)}) {
      const RenderedScene s =
          MakeRenderedScene(o, "test-" + std::to_string(object), 20.0, axis, 0.0, K_query);
      const Prediction p = method.Predict(s.pair);
      ++r.n;
      r.fallbacks += p.status == Status::kFallback;
      r.within += p.status == Status::kOk && GeodesicAngleDeg(p.R, s.R_gt) < 5.0;
    }
  }
  std::printf("%s: %d of %d within 5 degrees, %d fallbacks\n", label.c_str(), r.within, r.n,
              r.fallbacks);
  return r;
}

}  // namespace grop::testing
