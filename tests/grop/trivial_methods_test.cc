#include "grop/trivial_methods.h"

#include <gtest/gtest.h>

#include "grop/crop.h"
#include "grop/method_registry.h"
#include "grop/virtual_camera.h"

namespace grop {
namespace {

TEST(IdentityMethod, WithTheVirtualCameraAnswersTheRotationBetweenTheCropsRays) {
  MethodRegistry registry;
  RegisterTrivialMethods(registry);
  PairInput pair;
  pair.pair_id = "a";
  Mat3 k;  // LM-O's camera
  k << 572.4114, 0, 325.2611, 0, 573.57043, 242.04899, 0, 0, 1;
  const CropTransform tr = CropTransform::FromBox({40, 30, 60, 60}, 256);
  const CropTransform tq = CropTransform::FromBox({500, 380, 80, 80}, 256);
  pair.reference.crop = cv::Mat::zeros(256, 256, CV_8UC3);
  pair.query.crop = cv::Mat::zeros(256, 256, CV_8UC3);
  pair.reference.K_crop = tr.CropK(k);
  pair.query.K_crop = tq.CropK(k);
  const Mat3 plain =
      registry.Create("identity", registry.MakeOptions("identity", {}, nullptr))->Predict(pair).R;
  EXPECT_LT(GeodesicAngleDeg(plain, Mat3::Identity()), 1e-12);
  const Options o = registry.MakeOptions("identity", {"virtual_camera=true"}, nullptr);
  const Mat3 vc = registry.Create("identity", o)->Predict(pair).R;
  const Mat3 expect = CropCentreRotation(pair.query.K_crop, 256, 256) *
                      CropCentreRotation(pair.reference.K_crop, 256, 256).transpose();
  EXPECT_LT(GeodesicAngleDeg(vc, expect), 1e-5);
  EXPECT_GT(GeodesicAngleDeg(vc, Mat3::Identity()), 20.0);  // opposite corners of LM-O's image
}

}  // namespace
}  // namespace grop
