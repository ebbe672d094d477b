// The `inplane` method: a rendered object's view and the same view turned in-plane as the pair
// protocols turn a query (pairs/protocols.cc: the full image rotated about the principal point,
// the rotation composed as RotZ(angle) R, the box taken from the turned image), blank crops,
// swapped views, determinism and its declared options.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "baselines/inplane.h"
#include "baselines/register.h"
#include "grop/crop.h"
#include "grop/error.h"
#include "grop/view_loader.h"
#include "grop/virtual_camera.h"
#include "rendered_views.h"

namespace grop::baselines {
namespace {

using grop::testing::RenderedObject;

// The benchmark's camera at 256 x 256 (Zero123's 49.1 degree field of view).
Mat3 FullK() {
  Mat3 K = Mat3::Identity();
  K(0, 0) = K(1, 1) = 280;
  K(0, 2) = K(1, 2) = 127.5;
  return K;
}

// A view as `grop run` gives it to a method (view_loader.h): the box of the image's non-zero
// pixels (a render over black), squared, clipped, cropped to 256 x 256, with K_crop.
ViewInput CropOf(const cv::Mat& image, const Mat3& K) {
  std::vector<cv::Mat> ch;
  cv::split(image, ch);
  const cv::Mat mask = (ch[0] | ch[1] | ch[2]) > 0;
  const auto box = MaskBoundingBox(mask);
  ViewInput v;
  if (!box) {
    v.crop = cv::Mat(256, 256, CV_8UC3, cv::Scalar::all(0));
    v.K_crop = K;
    return v;
  }
  const CropTransform t = CropTransform::FromBox(SquareBox(*box, image.cols, image.rows), 256);
  v.crop = CropImage(image, t);
  v.K_crop = t.CropK(K);
  return v;
}

using Scene = grop::testing::RenderedScene;  // a pair and its R_gt

// A self pair of the sanity list's kind: the reference view of `object` at pose R (2 units
// away), and the same view with the full image turned by `deg` about the principal point.
Scene TurnedSelfPair(const RenderedObject& object, const Mat3& R, double deg,
                     const std::string& id) {
  const Mat3 K = FullK();
  const cv::Mat image = object.View(K, R, Vec3(0, 0, 2.0), 256);
  Scene s;
  s.pair.pair_id = id;
  s.pair.reference = CropOf(image, K);
  s.pair.query = CropOf(RotateInplane(image, K, deg, cv::INTER_LINEAR), K);
  // R_query = RotZ(deg) R, so R_gt = R_query R^T = RotZ(deg).
  s.R_gt = RotZ(RadFromDeg(deg)) * R * R.transpose();
  return s;
}

std::unique_ptr<Method> Make(const std::vector<std::string>& settings = {}) {
  const MethodInfo info = InplaneMethodInfo();
  Options options(info.name, info.options);
  for (const auto& kv : settings) options.SetFromString(kv);
  return std::make_unique<InplaneMethod>(options);
}

const double kAngles[] = {-170.0, -60.0, 0.0, 45.0, 135.0};

class InplaneTurnTest : public ::testing::TestWithParam<std::vector<std::string>> {};

// Benchmark-like objects (GROP-Synth's own low-frequency textures, no fine detail), three of
// them at two poses, each turned by angles of both signs and beyond a quarter turn.
TEST_P(InplaneTurnTest, RecoversAKnownInplaneTurnOfARenderedObject) {
  auto method = Make(GetParam());
  for (int64_t index : {2, 5, 9}) {
    const RenderedObject object(index, /*fine_detail=*/false);
    for (const Mat3& R : {Mat3(RotX(-0.5) * RotY(0.4)), Mat3(RotY(2.0) * RotX(0.9))}) {
      for (const double deg : kAngles) {
        const Scene s = TurnedSelfPair(object, R, deg, "turn");
        const Prediction p = method->Predict(s.pair);
        ASSERT_EQ(p.status, Status::kOk) << p.message;
        EXPECT_LT(GeodesicAngleDeg(p.R, s.R_gt), 2.0) << "object " << index << ", " << deg;
        EXPECT_TRUE(IsRotation(p.R, 1e-9));
        EXPECT_GT(p.score, 0.5) << "object " << index << ", " << deg;
      }
    }
  }
}

// The default (content centroid, content area) and the pure rotation model (principal point,
// focal ratio), both exact for a turned view; and a finer working resolution.
INSTANTIATE_TEST_SUITE_P(Settings, InplaneTurnTest,
                         ::testing::Values(std::vector<std::string>{},
                                           std::vector<std::string>{"pivot=principal",
                                                                    "scale=focal"},
                                           std::vector<std::string>{"size=96", "step_deg=10"}));

// The answer is RotZ of the angle, about the optical axis, with the sign of the image turn:
// the rotation axis is +z and the angle matches, for a turn that is not a symmetry of the crop.
TEST(InplaneTest, AnswersARotationAboutTheOpticalAxisWithTheTurnsSign) {
  const RenderedObject object(4);
  auto method = Make();
  for (const double deg : {30.0, -30.0, 100.0}) {
    const Scene s = TurnedSelfPair(object, RotX(-0.5) * RotY(0.4), deg, "sign");
    const Prediction p = method->Predict(s.pair);
    ASSERT_EQ(p.status, Status::kOk) << p.message;
    EXPECT_NEAR(p.R(2, 2), 1.0, 1e-12);
    EXPECT_NEAR(DegFromRad(std::atan2(p.R(1, 0), p.R(0, 0))), deg, 2.0);
  }
}

TEST(InplaneTest, SwappingTheViewsInvertsTheTurn) {
  const RenderedObject object(5, false);
  auto method = Make();
  const Scene s = TurnedSelfPair(object, RotY(2.0) * RotX(0.9), 70.0, "swap");
  PairInput swapped = s.pair;
  std::swap(swapped.reference, swapped.query);
  const Prediction a = method->Predict(s.pair), b = method->Predict(swapped);
  ASSERT_EQ(a.status, Status::kOk) << a.message;
  ASSERT_EQ(b.status, Status::kOk) << b.message;
  EXPECT_LT(GeodesicAngleDeg(a.R, b.R.transpose()), 2.0);
}

TEST(InplaneTest, BlankCropsFallBackToTheIdentityWithAMessage) {
  auto method = Make();
  PairInput pair;
  pair.pair_id = "blank";
  pair.reference.K_crop = pair.query.K_crop = FullK();
  for (const int grey : {0, 128}) {
    pair.reference.crop = cv::Mat(256, 256, CV_8UC3, cv::Scalar::all(grey));
    pair.query.crop = pair.reference.crop.clone();
    const Prediction p = method->Predict(pair);
    EXPECT_EQ(p.status, Status::kFallback) << grey;
    EXPECT_EQ(p.R, Mat3::Identity());
    EXPECT_EQ(p.score, 0.0);
    EXPECT_NE(p.message.find(grey == 0 ? "no content" : "no edges"), std::string::npos)
        << p.message;
  }
  // One blank side is enough to fall back.
  const RenderedObject object(2, false);
  pair.query = TurnedSelfPair(object, RotX(0.3), 20.0, "half").pair.query;
  pair.reference.crop = cv::Mat(256, 256, CV_8UC3, cv::Scalar::all(0));
  EXPECT_EQ(method->Predict(pair).status, Status::kFallback);
}

TEST(InplaneTest, IsDeterministic) {
  const RenderedObject object(9, false);
  const Scene s = TurnedSelfPair(object, RotX(-0.5) * RotY(0.4), 123.0, "a");
  const Scene other = TurnedSelfPair(object, RotY(2.0) * RotX(0.9), -40.0, "b");
  auto a = Make(), b = Make();
  const Prediction first = a->Predict(s.pair);
  a->Predict(other.pair);
  const Prediction again = a->Predict(s.pair), fresh = b->Predict(s.pair);
  EXPECT_EQ(first.R, again.R);
  EXPECT_EQ(first.R, fresh.R);
  EXPECT_EQ(first.score, fresh.score);
}

// The search evaluates the coarse grid, then refine_top x 2 (step / refine - 1) angles at most,
// then the parabola's two neighbours at most.
TEST(InplaneTest, SearchEvaluatesTheGridAndTheRefinement) {
  const RenderedObject object(2, false);
  const Scene s = TurnedSelfPair(object, RotX(-0.5) * RotY(0.4), 45.0, "count");
  InplaneOptions o;
  InplaneSearch search(o);
  const auto ref = search.Prepare(s.pair.reference.crop, s.pair.reference.K_crop);
  const auto query = search.Prepare(s.pair.query.crop, s.pair.query.K_crop);
  const InplaneSearch::Result r = search.Search(ref, query);
  EXPECT_GE(r.evaluations, 72);
  EXPECT_LE(r.evaluations, 72 + 3 * 8 + 2);
  EXPECT_GT(r.deg, -180.0);
  EXPECT_LE(r.deg, 180.0);
  EXPECT_NEAR(r.score, search.Similarity(ref, query, std::round(r.deg)), 0.05);
  o.refine_top = 0;
  EXPECT_EQ(InplaneSearch(o).Search(ref, query).evaluations, 72);
}

TEST(InplaneTest, OptionsOutOfRangeAreRefused) {
  Options options("inplane", InplaneMethodInfo().options);
  EXPECT_THROW(options.Set("step_deg", 0.0), UsageError);
  EXPECT_THROW(options.Set("step_deg", 120.0), UsageError);
  EXPECT_THROW(options.Set("size", 8), UsageError);
  EXPECT_THROW(options.Set("refine_top", -1), UsageError);
  EXPECT_THROW(options.Set("w_iou", -1.0), UsageError);
  EXPECT_THROW(options.Set("pivot", "centre"), UsageError);
  EXPECT_THROW(options.Set("scale", "bbox"), UsageError);
  // Values in range but inconsistent with each other: refused by the factory.
  Options finer = options;
  finer.Set("step_deg", 2.0);
  finer.Set("refine_deg", 3.0);
  EXPECT_THROW(InplaneMethod{finer}, UsageError);
  Options weightless = options;
  for (const char* w : {"w_grey", "w_grad", "w_iou"}) weightless.Set(w, 0.0);
  EXPECT_THROW(InplaneMethod{weightless}, UsageError);
}

// An object rendered in two corners of the image, posed so that it looks the same from its own
// ray in both (the same pose relative to each view's virtual camera, grop/virtual_camera.h): the
// crops show no turn, so the plain search answers about the identity, some 25 degrees from the
// cameras' rotation; with virtual_camera=true it answers the cameras' rotation.
TEST(InplaneTest, TheVirtualCameraTurnsTheCropsAnswerIntoTheCamerasRotation) {
  const RenderedObject object(4);
  const Mat3 K = FullK();
  const Mat3 look = RotX(-0.5) * RotY(0.4);
  const Vec3 tr(-0.35, -0.25, 2.0), tq(0.35, 0.25, 2.0);
  auto pixel = [&](const Vec3& t) {
    return Vec2(K(0, 0) * t.x() / t.z() + K(0, 2), K(1, 1) * t.y() / t.z() + K(1, 2));
  };
  const Mat3 vr = RayRotation(K, pixel(tr)), vq = RayRotation(K, pixel(tq));
  PairInput pair;
  pair.pair_id = "corners";
  pair.reference = CropOf(object.View(K, vr * look, tr, 256), K);
  pair.query = CropOf(object.View(K, vq * look, tq, 256), K);
  const Mat3 truth = (vq * look) * (vr * look).transpose();
  ASSERT_GT(GeodesicAngleDeg(truth, Mat3::Identity()), 20.0);
  const Prediction plain = Make()->Predict(pair);
  const Prediction vc = Make({"virtual_camera=true"})->Predict(pair);
  ASSERT_EQ(plain.status, Status::kOk) << plain.message;
  ASSERT_EQ(vc.status, Status::kOk) << vc.message;
  EXPECT_LT(GeodesicAngleDeg(plain.R, Mat3::Identity()), 3.0);
  EXPECT_LT(GeodesicAngleDeg(vc.R, truth), 3.0);
  EXPECT_LT(GeodesicAngleDeg(vc.R, CameraFromCrops(plain.R, pair)), 1e-5);
}

TEST(InplaneTest, IsRegisteredWithEveryOptionDeclared) {
  for (const auto& [info, factory] : FeatureMatchingMethods()) {
    if (info.name != "inplane") continue;
    EXPECT_FALSE(info.description.empty());
    EXPECT_EQ(info.crop_size_option, "crop_size");
    EXPECT_FALSE(info.internally_parallel);
    EXPECT_FALSE(info.wants_full_images);
    for (const auto& spec : info.options) {
      EXPECT_FALSE(spec.help.empty()) << spec.name;
      EXPECT_FALSE(spec.default_value.is_null()) << spec.name;
    }
    const Options options(info.name, info.options);
    EXPECT_EQ(options.Double("step_deg"), 5.0);
    EXPECT_EQ(options.Double("refine_deg"), 1.0);
    EXPECT_NE(factory(options), nullptr);
    return;
  }
  FAIL() << "not registered";
}

}  // namespace
}  // namespace grop::baselines
