#include <gtest/gtest.h>

#include <cstring>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "render_test_util.h"
#include "renderers/procedural.h"
#include "renderers/renderer.h"

namespace grop::render {
namespace {

using testing::FrontView;
using testing::UnitCube;

struct CubeCase {
  double fx, fy, skew, cx, cy;
  int w, h;
  int msaa;
};

class CubeGeometry : public ::testing::TestWithParam<CubeCase> {};

TEST_P(CubeGeometry, MaskCornersAndDepthMatchProjection) {
  const CubeCase c = GetParam();
  auto r = CreateRenderer(Backend::kOsMesa, {.msaa_samples = c.msaa});
  const MeshId id = r->Add(UnitCube());
  RenderRequest rq;
  rq.mesh = id;
  rq.width = c.w;
  rq.height = c.h;
  rq.K << c.fx, c.skew, c.cx, 0, c.fy, c.cy, 0, 0, 1;
  rq.R = RotY(0.5) * RotX(-0.4) * RotZ(0.3);
  rq.t = Vec3(0.15, -0.1, 5.0);
  const RenderOutput out = r->Render(rq);
  ASSERT_EQ(out.mask.size(), cv::Size(c.w, c.h));
  ASSERT_EQ(out.depth.type(), CV_32F);
  ASSERT_EQ(out.color.type(), CV_8UC4);

  // Projected corners and their convex hull.
  std::vector<cv::Point2f> proj;
  for (int i = 0; i < 8; ++i) {
    const Vec3 p((i & 1) ? 0.5 : -0.5, (i & 2) ? 0.5 : -0.5, (i & 4) ? 0.5 : -0.5);
    const Vec3 x = rq.K * (rq.R * p + rq.t);
    proj.emplace_back(static_cast<float>(x.x() / x.z()), static_cast<float>(x.y() / x.z()));
  }
  std::vector<cv::Point2f> hull;
  cv::convexHull(proj, hull);
  // Every hull corner is within 1 px of a mask pixel (its square [x +- 0.5] x [y +- 0.5]): the
  // silhouette's corners are the hull's.
  std::vector<cv::Point> on;
  cv::findNonZero(out.mask, on);
  ASSERT_FALSE(on.empty());
  for (const auto& q : hull) {
    double best = 1e9;
    for (const auto& p : on)
      best = std::min(best, std::hypot(std::max(std::abs(p.x - q.x) - 0.5, 0.0),
                                       std::max(std::abs(p.y - q.y) - 0.5, 0.0)));
    EXPECT_LE(best, 1.0) << "hull corner " << q.x << "," << q.y;
  }
  // The mask is the set of pixel centres inside the hull: exact but for centres within 0.02 px of
  // an edge (this catches half-pixel shifts). Depth 0 outside, and alpha 0 beyond 1 px.
  int checked = 0;
  for (int y = 0; y < c.h; ++y)
    for (int x = 0; x < c.w; ++x) {
      const double s = cv::pointPolygonTest(hull, cv::Point2f(x, y), true);
      const bool m = out.mask.at<uint8_t>(y, x) != 0;
      if (s > 0.02) {
        EXPECT_TRUE(m) << x << "," << y;
        ++checked;
      }
      if (s < -0.02) {
        EXPECT_FALSE(m) << x << "," << y;
        EXPECT_EQ(out.depth.at<float>(y, x), 0.0f);
        // Multisampled colour covers part of the pixels along the edge.
        if (s < -1.0) {
          EXPECT_EQ(out.color.at<cv::Vec4b>(y, x)[3], 0);
        }
      }
      EXPECT_EQ(m, out.depth.at<float>(y, x) > 0);
    }
  EXPECT_GT(checked, 100);
  EXPECT_EQ(out.mask.at<uint8_t>(0, 0), 0);

  // Depth at the centre of the face most facing the camera: the ray through the nearest pixel
  // centre meets the face's plane at camera z = (n . x) / (n . d), d = K^-1 (u, v, 1).
  double best_dot = 0;
  Vec3 face_c = Vec3::Zero(), face_n = Vec3::Zero();
  for (int f = 0; f < 6; ++f) {
    Vec3 n = Vec3::Zero();
    n[f / 2] = f % 2 ? 1 : -1;
    const Vec3 xc = rq.R * (0.5 * n) + rq.t, nc = rq.R * n;
    const double d = nc.dot(xc.normalized());
    if (d < best_dot) best_dot = d, face_c = xc, face_n = nc;
  }
  const Vec3 uv = rq.K * face_c / face_c.z();
  const int u = static_cast<int>(std::lround(uv.x())), v = static_cast<int>(std::lround(uv.y()));
  const Vec3 d = rq.K.inverse() * Vec3(u, v, 1);
  const double z = face_n.dot(face_c) / face_n.dot(d);
  EXPECT_NEAR(out.depth.at<float>(v, u), z, 1e-3);
  EXPECT_EQ(out.color.at<cv::Vec4b>(v, u)[3], 255);
}

INSTANTIATE_TEST_SUITE_P(Cameras, CubeGeometry,
                         ::testing::Values(CubeCase{300, 300, 0, 79.5, 59.5, 160, 120, 1},
                                           // off-centre principal point, non-square pixels
                                           CubeCase{280, 360, 0, 64.2, 71.9, 160, 140, 1},
                                           CubeCase{280, 360, 0, 64.2, 71.9, 160, 140, 4},
                                           // skew
                                           CubeCase{300, 260, 25, 90.0, 50.0, 180, 110, 4}));

// Byte-for-byte equality (same size, type and bytes; -0.0f and 0.0f differ).
bool SameBytes(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  for (int y = 0; y < a.rows; ++y)
    if (std::memcmp(a.ptr(y), b.ptr(y), a.cols * a.elemSize()) != 0) return false;
  return true;
}

// Views of a procedural object (about 1 unit across) at 160x120: inside the image, partly outside
// (left and bottom edges), fully outside, and with the camera inside the object's bounding box
// (the box crosses the camera plane, so the whole image is rendered).
std::vector<RenderRequest> ViewsInAndOutOfFrame(MeshId id) {
  std::vector<RenderRequest> views;
  const Vec3 ts[] = {{0.1, -0.05, 3.0}, {-1.1, 0.2, 3.0}, {0.3, 0.9, 2.5},
                     {4.0, 0.0, 3.0},   {0.0, 0.0, 0.2},  {0.0, 0.0, -3.0}};
  for (int k = 0; k < 6; ++k) {
    RenderRequest rq;
    rq.mesh = id;
    rq.width = 160;
    rq.height = 120;
    rq.K << 150, 0, 79.5, 0, 150, 59.5, 0, 0, 1;
    rq.R = RotZ(0.4 * k) * RotX(0.3 + 0.5 * k);
    rq.t = ts[k];
    views.push_back(rq);
  }
  return views;
}

struct AaCase {
  int samples;
  AntiAliasing aa;
};

class AntiAliasingModes : public ::testing::TestWithParam<AaCase> {};

TEST_P(AntiAliasingModes, BoundingBoxRestrictionGivesTheFullFrameResult) {
  const AaCase c = GetParam();
  RendererOptions restricted{.msaa_samples = c.samples, .antialiasing = c.aa};
  RendererOptions full = restricted;
  full.restrict_to_object = false;
  auto a = CreateRenderer(Backend::kOsMesa, restricted);
  auto b = CreateRenderer(Backend::kOsMesa, full);
  int partly = 0;
  // The cube's bounding box is the cube: its silhouette reaches the projected box's corners.
  for (const Mesh& mesh : {UnitCube(), MakeProceduralObject(Split::kTest, 3)}) {
    const MeshId ia = a->Add(mesh), ib = b->Add(mesh);
    ASSERT_EQ(ia, ib);
    for (const RenderRequest& rq : ViewsInAndOutOfFrame(ia)) {
      const RenderOutput oa = a->Render(rq), ob = b->Render(rq);
      EXPECT_TRUE(SameBytes(oa.color, ob.color)) << mesh.name << " " << rq.t.transpose();
      EXPECT_TRUE(SameBytes(oa.depth, ob.depth)) << mesh.name << " " << rq.t.transpose();
      EXPECT_TRUE(SameBytes(oa.mask, ob.mask)) << mesh.name << " " << rq.t.transpose();
      const int on = cv::countNonZero(oa.mask);
      const int at_border =
          cv::countNonZero(oa.mask.col(0)) + cv::countNonZero(oa.mask.row(oa.mask.rows - 1));
      partly += on > 0 && at_border > 0;
    }
  }
  EXPECT_GE(partly, 4);  // the views cut by the image's edges are
}

TEST_P(AntiAliasingModes, ObjectOutsideTheImageOrBehindTheCameraGivesEmptyOutputs) {
  const AaCase c = GetParam();
  auto r = CreateRenderer(Backend::kOsMesa, {.msaa_samples = c.samples, .antialiasing = c.aa});
  const std::vector<RenderRequest> views = ViewsInAndOutOfFrame(r->Add(UnitCube()));
  RenderOutput out;
  for (const RenderRequest& rq : {views[3], views[5]}) {
    // Reusing outputs that held a rendered object: they are emptied, not left as they were.
    r->Render(views[0], &out);
    ASSERT_GT(cv::countNonZero(out.mask), 0);
    r->Render(rq, &out);
    EXPECT_EQ(cv::countNonZero(out.mask), 0);
    EXPECT_EQ(cv::countNonZero(out.depth), 0);
    EXPECT_EQ(cv::countNonZero(out.color.reshape(1)), 0);
  }
}

TEST_P(AntiAliasingModes, DepthAndMaskEqualSingleSample) {
  // Depth and mask are sampled at pixel centres whatever the colour sampling, and whether or not
  // colour is asked for.
  const AaCase c = GetParam();
  auto aa = CreateRenderer(Backend::kOsMesa, {.msaa_samples = c.samples, .antialiasing = c.aa});
  auto one = CreateRenderer(Backend::kOsMesa, {.msaa_samples = 1});
  const Mesh mesh = MakeProceduralObject(Split::kTest, 5);
  const MeshId id = aa->Add(mesh);
  ASSERT_EQ(one->Add(mesh), id);
  for (const RenderRequest& rq : ViewsInAndOutOfFrame(id)) {
    const RenderOutput a = aa->Render(rq), b = one->Render(rq);
    EXPECT_TRUE(SameBytes(a.depth, b.depth)) << rq.t.transpose();
    EXPECT_TRUE(SameBytes(a.mask, b.mask)) << rq.t.transpose();
    RenderRequest no_color = rq;
    no_color.want_color = false;
    const RenderOutput d = aa->Render(no_color);
    EXPECT_TRUE(d.color.empty());
    EXPECT_TRUE(SameBytes(d.depth, b.depth)) << rq.t.transpose();
    EXPECT_TRUE(SameBytes(d.mask, b.mask)) << rq.t.transpose();
  }
}

TEST_P(AntiAliasingModes, AntiAliasedEdgeHasIntermediateCoverage) {
  // A flat-coloured square (the cube's front face, turned about the optical axis) of 40 x 40 px:
  // with more than one sample, pixels along its edges have alpha strictly between 0 and 255 and
  // the alphas add up to its area; RGB is the face's colour wherever alpha > 0 (straight alpha).
  const AaCase c = GetParam();
  auto r = CreateRenderer(Backend::kOsMesa, {.msaa_samples = c.samples, .antialiasing = c.aa});
  RenderRequest rq = FrontView(r->Add(UnitCube(Vec4f(0.8f, 0.6f, 0.4f, 1))));
  rq.R = RotZ(0.3);
  const RenderOutput out = r->Render(rq);
  int partial = 0, off_colour = 0;
  double area = 0;
  for (int y = 0; y < out.color.rows; ++y)
    for (int x = 0; x < out.color.cols; ++x) {
      const cv::Vec4b p = out.color.at<cv::Vec4b>(y, x);
      area += p[3] / 255.0;
      partial += p[3] > 0 && p[3] < 255;
      const int err = std::max({std::abs(p[0] - 204), std::abs(p[1] - 153), std::abs(p[2] - 102)});
      if (p[3] == 0) {
        EXPECT_EQ(p, cv::Vec4b(0, 0, 0, 0)) << x << "," << y;
      } else if (c.aa == AntiAliasing::kSupersample) {
        off_colour += err > 0;  // the mean of equal sub-pixels
      } else {
        // The multisample resolve is premultiplied and rounded to 8 bits before it is divided by
        // alpha: off by a few levels where alpha is small.
        off_colour += p[3] >= 64 && err > 2;
      }
    }
  if (c.samples == 1) {
    EXPECT_EQ(partial, 0);
  } else {
    EXPECT_GT(partial, 80);  // most of the ~4 x 40 edge pixels
    EXPECT_NEAR(area, 1600.0, 1600.0 * 0.01);
  }
  EXPECT_EQ(off_colour, 0);
}

TEST_P(AntiAliasingModes, ColourIsCentredOnThePixelGrid) {
  // The same square (turned about the optical axis) centred on an off-centre principal point:
  // the alpha-weighted centroid of the colour image is the principal point, in the pixel-centre
  // convention of K, whatever the sub-pixel pattern. A sub-pixel grid shifted by half a
  // sub-pixel (a quarter pixel at 2 x 2) would move it by that much.
  const AaCase c = GetParam();
  auto r = CreateRenderer(Backend::kOsMesa, {.msaa_samples = c.samples, .antialiasing = c.aa});
  RenderRequest rq = FrontView(r->Add(UnitCube()));
  rq.R = RotZ(0.3);
  rq.K(0, 2) = 60.3;
  rq.K(1, 2) = 66.8;
  const RenderOutput out = r->Render(rq);
  double w = 0, sx = 0, sy = 0;
  for (int y = 0; y < out.color.rows; ++y)
    for (int x = 0; x < out.color.cols; ++x) {
      const double a = out.color.at<cv::Vec4b>(y, x)[3] / 255.0;
      w += a;
      sx += a * x;
      sy += a * y;
    }
  // Without anti-aliasing the centroid is that of the pixel centres inside: within 0.05 px here.
  const double tol = c.samples == 1 ? 0.05 : 0.02;
  EXPECT_NEAR(sx / w, 60.3, tol);
  EXPECT_NEAR(sy / w, 66.8, tol);
}

INSTANTIATE_TEST_SUITE_P(
    Modes, AntiAliasingModes,
    ::testing::Values(AaCase{1, AntiAliasing::kSupersample}, AaCase{4, AntiAliasing::kSupersample},
                      AaCase{9, AntiAliasing::kSupersample}, AaCase{16, AntiAliasing::kSupersample},
                      AaCase{4, AntiAliasing::kMultisample}),
    [](const ::testing::TestParamInfo<AaCase>& i) {
      return std::string(i.param.aa == AntiAliasing::kSupersample ? "Supersample" : "Multisample") +
             std::to_string(i.param.samples);
    });

TEST(Renderer, WideImagesBeyondTheSupersamplingLimitStillRender) {
  // 6000 x 3 exceeds llvmpipe's 16384 limit on a side at 3 x 3 (msaa 9): fewer sub-pixels are
  // used, and the outputs are still those of a render (depth and mask as without anti-aliasing).
  auto aa = CreateRenderer(Backend::kOsMesa, {.msaa_samples = 9});
  auto one = CreateRenderer(Backend::kOsMesa, {.msaa_samples = 1});
  RenderRequest rq = FrontView(aa->Add(UnitCube()));
  ASSERT_EQ(one->Add(UnitCube()), rq.mesh);
  rq.R = RotZ(0.3);
  rq.width = 6000;
  rq.K(0, 2) = 2999.5;
  const RenderOutput a = aa->Render(rq), b = one->Render(rq);
  EXPECT_GT(cv::countNonZero(a.mask), 1000);
  EXPECT_TRUE(SameBytes(a.mask, b.mask));
  EXPECT_TRUE(SameBytes(a.depth, b.depth));
  int partial = 0;
  for (int y = 0; y < a.color.rows; ++y)
    for (int x = 0; x < a.color.cols; ++x) partial += a.color.at<cv::Vec4b>(y, x)[3] % 255 != 0;
  EXPECT_GT(partial, 50);
}

TEST(Renderer, EmptyWhenBehindCamera) {
  auto r = CreateRenderer();
  RenderRequest rq = FrontView(r->Add(UnitCube()));
  rq.t = Vec3(0, 0, -5);
  const RenderOutput out = r->Render(rq);
  EXPECT_EQ(cv::countNonZero(out.mask), 0);
  EXPECT_EQ(cv::countNonZero(out.depth), 0);
}

TEST(Renderer, BadRequestsThrow) {
  auto r = CreateRenderer();
  const MeshId id = r->Add(UnitCube());
  RenderRequest rq = FrontView(id);
  RenderRequest bad = rq;
  bad.width = 0;
  EXPECT_THROW(r->Render(bad), std::invalid_argument);
  bad = rq;
  bad.K(0, 0) = -1;
  EXPECT_THROW(r->Render(bad), std::invalid_argument);
  bad = rq;
  bad.R(0, 0) = 2;
  EXPECT_THROW(r->Render(bad), std::invalid_argument);
  bad = rq;
  bad.t.x() = NAN;
  EXPECT_THROW(r->Render(bad), std::invalid_argument);
  bad = rq;
  bad.mesh = id + 100;
  EXPECT_THROW(r->Render(bad), std::invalid_argument);
  Mesh empty;
  empty.name = "empty";
  empty.materials.emplace_back();
  EXPECT_THROW(r->Add(empty), std::invalid_argument);
  Mesh broken = UnitCube();
  broken.primitives[0].indices.push_back(99);
  broken.primitives[0].indices.push_back(0);
  broken.primitives[0].indices.push_back(1);
  EXPECT_THROW(r->Add(broken), std::invalid_argument);
  EXPECT_THROW(CreateRenderer(Backend::kOsMesa, {.msaa_samples = 0}), std::exception);
}

TEST(Renderer, AddRemoveInAnyOrder) {
  auto r = CreateRenderer();
  std::vector<MeshId> ids;
  for (int i = 0; i < 5; ++i) ids.push_back(r->Add(UnitCube()));
  const RenderOutput ref = r->Render(FrontView(ids[0]));
  r->Remove(ids[1]);
  r->Remove(ids[3]);
  EXPECT_THROW(r->Remove(ids[1]), std::invalid_argument);
  EXPECT_THROW(r->Remove(12345), std::invalid_argument);
  // Many late additions (a peer renderer overflowed a fixed array here), removed out of order.
  std::vector<MeshId> late;
  for (int i = 0; i < 300; ++i)
    late.push_back(r->Add(UnitCube(Vec4f(0.1f * (i % 10), 0.5f, 0.2f, 1))));
  EXPECT_EQ(r->MeshCount(), 303u);
  for (size_t i = 0; i < late.size(); i += 2) r->Remove(late[i]);
  r->Remove(ids[0]);
  for (size_t i = late.size() - 1; i < late.size(); i -= 2) r->Remove(late[i]);
  EXPECT_EQ(r->MeshCount(), 2u);
  // What is left still renders as before.
  for (MeshId id : {ids[2], ids[4]}) {
    const RenderOutput out = r->Render(FrontView(id));
    EXPECT_EQ(cv::norm(out.color, ref.color, cv::NORM_INF), 0);
    EXPECT_EQ(cv::norm(out.depth, ref.depth, cv::NORM_INF), 0);
  }
  // Ids are not reused.
  const MeshId fresh = r->Add(UnitCube());
  for (MeshId id : ids) EXPECT_NE(fresh, id);
  for (MeshId id : late) EXPECT_NE(fresh, id);
}

TEST(Renderer, SeveralThreadsRenderTheSame) {
  auto render_once = [](int size) {
    auto r = CreateRenderer();
    RenderRequest rq = FrontView(r->Add(UnitCube()));
    rq.R = RotX(0.7) * RotY(0.4);
    rq.width = size;
    RenderOutput last;
    for (int i = 0; i < 5; ++i) last = r->Render(rq);
    return last;
  };
  const RenderOutput ref = render_once(128);
  std::vector<RenderOutput> outs(4);
  std::vector<std::thread> threads;
  for (int k = 0; k < 4; ++k) threads.emplace_back([&, k] { outs[k] = render_once(128); });
  for (auto& t : threads) t.join();
  for (const auto& o : outs) {
    EXPECT_EQ(cv::norm(o.color, ref.color, cv::NORM_INF), 0);
    EXPECT_EQ(cv::norm(o.depth, ref.depth, cv::NORM_INF), 0);
  }
  // Buffers grow and shrink in use: a smaller render after a larger one is the same as alone.
  auto r = CreateRenderer();
  RenderRequest rq = FrontView(r->Add(UnitCube()));
  rq.R = RotX(0.7) * RotY(0.4);
  rq.width = rq.height = 300;
  r->Render(rq);
  rq.width = rq.height = 128;
  const RenderOutput again = r->Render(rq);
  EXPECT_EQ(cv::norm(again.color, ref.color, cv::NORM_INF), 0);
}

}  // namespace
}  // namespace grop::render
