// `zsp` (baselines/zsp.h) on rendered views with the renderer's depth (rendered_views.h): a
// synthetic scene of known rotation is recovered, a query turned in-plane (the sanity list's
// case) is recovered through the quarter turns, and the documented fallbacks (no depth, nothing
// to match) are identity rows that say why. Rows are the same from separate instances (one per
// worker thread in a run) and from a repeated call.
#include "baselines/zsp.h"

#include <gtest/gtest.h>

#include <functional>
#include <thread>

#include "rendered_views.h"

namespace grop::baselines {
namespace {

std::unique_ptr<Method> Zsp(const std::function<void(Options&)>& edit = {}) {
  const MethodInfo info = ZspMethodInfo();
  Options o(info.name, info.options);
  if (edit) edit(o);
  return CreateZspMethod(o);
}

TEST(ZspTest, DeclaresThatItWantsDepthAndMasks) {
  const MethodInfo info = ZspMethodInfo();
  EXPECT_TRUE(info.wants_depth);
  EXPECT_TRUE(info.wants_masks);
  EXPECT_NE(info.description.find("XFeat"), std::string::npos);
  EXPECT_NE(info.description.find("DINO"), std::string::npos);
}

TEST(ZspTest, RecoversAKnownRotationBetweenRenderedViews) {
  const testing::RenderedObject object(4);
  auto zsp = Zsp();
  for (double angle : {10.0, 25.0}) {
    std::string id = "angle-";
    id += std::to_string(static_cast<int>(angle));
    const auto s = testing::MakeRenderedDepthScene(object, id, angle);
    const Prediction p = zsp->Predict(s.pair);
    ASSERT_EQ(p.status, Status::kOk) << p.message;
    EXPECT_LT(GeodesicAngleDeg(p.R, s.R_gt), 3.0) << angle << ": " << p.message;
  }
}

TEST(ZspTest, RecoversAQueryTurnedInPlane) {
  const testing::RenderedObject object(3);
  auto zsp = Zsp();
  for (double roll : {37.0, 100.0, -150.0}) {
    const auto s = testing::MakeRenderedDepthScene(object, "roll", 0.0, Vec3(0, 1, 0), roll,
                                                   testing::CropK(380, 127.5, 127.5));
    const Prediction p = zsp->Predict(s.pair);
    ASSERT_EQ(p.status, Status::kOk) << roll << ": " << p.message;
    // Cells of 4 px matched to cells of the turned grid: about 2 degrees (2.1 at -150, top_k 500).
    EXPECT_LT(GeodesicAngleDeg(p.R, s.R_gt), 3.0) << roll << ": " << p.message;
  }
}

TEST(ZspTest, WithoutDepthOrMatchesItFallsBackToTheIdentityAndSaysWhy) {
  const testing::RenderedObject object(4);
  auto zsp = Zsp();
  auto s = testing::MakeRenderedDepthScene(object, "nodepth", 20.0);
  PairInput pair = s.pair;
  pair.query.depth.release();
  Prediction p = zsp->Predict(pair);
  EXPECT_EQ(p.status, Status::kFallback);
  EXPECT_EQ(p.R, Mat3::Identity());
  EXPECT_NE(p.message.find("no depth for the query view"), std::string::npos) << p.message;
  // Blank crops: nothing on the object to match.
  pair = s.pair;
  pair.reference.mask = cv::Mat::zeros(256, 256, CV_8U);
  p = zsp->Predict(pair);
  EXPECT_EQ(p.status, Status::kFallback);
  EXPECT_EQ(p.R, Mat3::Identity());
  EXPECT_NE(p.message.find("too few correspondences"), std::string::npos) << p.message;
  EXPECT_NE(p.message.find("0 reference cells"), std::string::npos) << p.message;
}

TEST(ZspTest, RowsDoNotDependOnTheInstanceOrThread) {
  const testing::RenderedObject object(5);
  const auto s = testing::MakeRenderedDepthScene(object, "det", 20.0);
  const Prediction a = Zsp()->Predict(s.pair);
  Prediction b;
  std::thread([&] { b = Zsp()->Predict(s.pair); }).join();
  EXPECT_EQ(a.R, b.R);
  EXPECT_EQ(a.score, b.score);
  EXPECT_EQ(a.message, b.message);
}

}  // namespace
}  // namespace grop::baselines
