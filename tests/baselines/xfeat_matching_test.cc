// `xfeat-lg` and `xfeat-dense` (baselines/xfeat_matching.h): correspondences on a real image
// warped by a known homography, rotations of rendered textured objects, in-plane turns, blank
// crops, bad weights files and determinism.
#include "baselines/xfeat_matching.h"

#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "grop/error.h"
#include "rendered_views.h"
#include "test_util.h"

namespace grop::baselines {
namespace {

namespace fs = std::filesystem;
using grop::testing::AxisAngleDeg;
using grop::testing::RenderedObject;

using grop::testing::CropK;
using Scene = grop::testing::RenderedScene;

MethodInfo Info(const std::string& mode) {
  return mode == "dense" ? XFeatDenseMethodInfo() : XFeatLgMethodInfo();
}

std::unique_ptr<Method> Make(const std::string& mode, const std::vector<std::string>& sets = {}) {
  const MethodInfo info = Info(mode);
  Options o(info.name, info.options);
  for (const auto& kv : sets) o.SetFromString(kv);
  return std::make_unique<XFeatMatchMethod>(o, mode);
}

XFeatMatcher Matcher(const std::string& mode, int turns) {
  const MethodInfo info = Info(mode);
  Options o(info.name, info.options);
  o.Set("turns", turns);
  return XFeatMatcher(XFeatMatchOptionsFrom(o, mode));
}

// As matching_test.cc (rendered_views.h), the query's principal point at the crop's centre, about
// which the query turns are made.
Scene MakeScene(const RenderedObject& object, const std::string& id, double angle_deg,
                const Vec3& axis = Vec3(0.3, 1.0, 0.2), double roll_deg = 0.0) {
  return grop::testing::MakeRenderedScene(object, id, angle_deg, axis, roll_deg,
                                          CropK(400, 127.5, 127.5));
}

class XFeatMethodTest : public ::testing::TestWithParam<std::string> {};

// A real image (LM-O scene 2, image 3, a 256 x 256 window on the objects) and its copy warped by
// a known homography (20 degrees of in-plane turn, 0.9 scale, mild perspective): the matches must
// mostly land where the homography sends their reference point.
TEST_P(XFeatMethodTest, MatchesARealImageToItsWarpedCopyWithinThreePixels) {
  const fs::path image = testing::SharedDataDir() / "lmo-mini/test/000002/rgb/000003.png";
  if (!fs::exists(image)) GTEST_SKIP() << "no ../shared/data";
  cv::Mat bgr = cv::imread(image.string(), cv::IMREAD_COLOR), rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  const cv::Mat ref = rgb(cv::Rect(200, 150, 256, 256)).clone();
  const double a = 20.0 * M_PI / 180.0, sc = 0.9;
  cv::Matx33d H(sc * std::cos(a), -sc * std::sin(a), 0, sc * std::sin(a), sc * std::cos(a), 0, 1e-4,
                -5e-5, 1);
  // Centre the warp on the crop's centre.
  const cv::Matx33d T(1, 0, -127.5, 0, 1, -127.5, 0, 0, 1), Ti(1, 0, 127.5, 0, 1, 127.5, 0, 0, 1);
  H = Ti * H * T;
  cv::Mat query;
  cv::warpPerspective(ref, query, H, ref.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  XFeatMatcher m = Matcher(GetParam(), /*turns=*/1);
  const Correspondences c = m.Correspond(ref, query);
  int close = 0;
  for (size_t i = 0; i < c.ref.size(); ++i) {
    const cv::Vec3d p = H * cv::Vec3d(c.ref[i].x, c.ref[i].y, 1.0);
    close += std::hypot(p[0] / p[2] - c.query[i].x, p[1] / p[2] - c.query[i].y) < 3.0;
  }
  std::printf("%s: %d of %zu matches within 3 px\n", GetParam().c_str(), close, c.ref.size());
  EXPECT_GE(c.ref.size(), 50u);
  EXPECT_GE(close, 0.7 * c.ref.size());
}

// Rendered views of textured meshes 20 degrees apart: the rotation within 5 degrees. Test objects
// 4 and 6 (two of the three matching_test.cc uses); on object 3 xfeat-lg keeps 20 inliers and is
// 15.7 degrees off when written (xfeat-dense: 1.9), which the sample below counts.
TEST_P(XFeatMethodTest, RecoversTheRotationOfRenderedViews) {
  auto method = Make(GetParam());
  int within = 0, n = 0;
  for (int64_t object : {4, 6}) {
    const RenderedObject o(object);
    const Scene s = MakeScene(o, "test-" + std::to_string(object), 20.0);
    const Prediction p = method->Predict(s.pair);
    ++n;
    const double err = GeodesicAngleDeg(p.R, s.R_gt);
    std::printf("%s object %ld: %s, %.2f degrees, score %.0f %s\n", GetParam().c_str(),
                static_cast<long>(object), p.status == Status::kOk ? "ok" : "fallback", err,
                p.score, p.message.c_str());
    within += p.status == Status::kOk && err < 5.0;
    EXPECT_TRUE(IsRotation(p.R, 1e-9));
  }
  EXPECT_EQ(within, n);
}

// A query rolled about the optical axis on top of a 15-degree out-of-plane step: 180 degrees is
// one of the default quarter turns; 135 degrees lies between them, 45 degrees from each, where
// XFeat's descriptors match poorly (../shared/weights/README.md), and turns=8 covers it.
TEST_P(XFeatMethodTest, TurnsRecoverAQueryTurnedInPlane) {
  const RenderedObject o(4);
  for (const auto& [roll, turns] : std::vector<std::pair<double, int>>{{180.0, 4}, {135.0, 8}}) {
    const Scene s = MakeScene(o, "roll", 15.0, Vec3(0.3, 1.0, 0.2), roll);
    const Prediction p = Make(GetParam(), {"turns=" + std::to_string(turns)})->Predict(s.pair);
    ASSERT_EQ(p.status, Status::kOk) << roll << ": " << p.message;
    EXPECT_LT(GeodesicAngleDeg(p.R, s.R_gt), 5.0) << roll;
  }
}

// How often each mode is within 5 degrees at 20 degrees apart: test objects 0-7 (fine detail)
// about three axes, as matching_test.cc measures `sparse` and `dense`.
TEST_P(XFeatMethodTest, RenderedSampleOfObjectsAndAxes) {
  auto method = Make(GetParam());
  const grop::testing::RenderedSample r =
      grop::testing::MeasureRenderedSample(*method, GetParam(), CropK(400, 127.5, 127.5));
  EXPECT_GE(r.within, 12);
}

TEST_P(XFeatMethodTest, BlankCropsFallBackToTheIdentity) {
  auto method = Make(GetParam());
  PairInput pair;
  pair.pair_id = "blank";
  pair.reference.K_crop = pair.query.K_crop = CropK(300, 127.5, 127.5);
  for (int grey : {0, 128}) {
    pair.reference.crop = cv::Mat(256, 256, CV_8UC3, cv::Scalar::all(grey));
    pair.query.crop = pair.reference.crop.clone();
    const Prediction p = method->Predict(pair);
    EXPECT_EQ(p.status, Status::kFallback) << grey << ": " << p.message;
    EXPECT_EQ(p.R, Mat3::Identity());
  }
}

TEST_P(XFeatMethodTest, IsDeterministic) {
  auto a = Make(GetParam()), b = Make(GetParam());
  const RenderedObject o(5);
  const Scene s = MakeScene(o, "x", 30.0), other = MakeScene(o, "y", 10.0);
  const Prediction first = a->Predict(s.pair);
  a->Predict(other.pair);
  EXPECT_EQ(first.R, a->Predict(s.pair).R);
  EXPECT_EQ(first.R, b->Predict(s.pair).R);
}

// The threads option is speed only: XFeat's 1x1 layers and LighterGlue's GEMMs give the same bits
// at 1 and 2 LibTorch threads (grop/learn/pointwise_conv.h, learn::SetTorchThreads).
TEST_P(XFeatMethodTest, AnswersBitIdenticallyAtOneAndTwoThreads) {
  const RenderedObject o(5);
  const Scene s = MakeScene(o, "threads", 25.0, Vec3(0.3, 1.0, 0.2), 70.0);
  const Prediction a = Make(GetParam(), {"threads=1"})->Predict(s.pair);
  const Prediction b = Make(GetParam(), {"threads=2"})->Predict(s.pair);
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.R, b.R);
  EXPECT_EQ(a.score, b.score);
}

TEST_P(XFeatMethodTest, AWeightsFileOfAnotherNetworkIsRefusedNamingIt) {
  testing::TempDir dir;
  const fs::path cut = dir / "cut.onnx";
  {
    std::ifstream in(std::string(GROP_SOURCE_DIR "/nets/weights/xfeat.onnx"), std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    std::ofstream(cut, std::ios::binary) << bytes.substr(0, 1000);
  }
  const std::string lg = std::string(GROP_SOURCE_DIR "/nets/weights/lighterglue_L3.onnx");
  for (const std::string& file : {cut.string(), lg}) {
    try {
      Make(GetParam(), {"xfeat_weights=" + file});
      FAIL() << file << " loaded as XFeat";
    } catch (const FormatError& e) {
      EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Modes, XFeatMethodTest, ::testing::Values("lighterglue", "dense"));

TEST(XFeatMatchTest, BadOptionsAreRefused) {
  EXPECT_THROW(Make("lighterglue", {"nms_size=4"}), UsageError);
  EXPECT_THROW(Make("dense", {"window=4"}), UsageError);
  const MethodInfo info = XFeatLgMethodInfo();
  Options o(info.name, info.options);
  EXPECT_THROW(o.SetFromString("min_conf=1.5"), UsageError);
}

}  // namespace
}  // namespace grop::baselines
