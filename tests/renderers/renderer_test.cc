#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <thread>

#include "render_test_util.h"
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
