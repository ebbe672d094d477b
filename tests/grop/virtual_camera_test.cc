#include "grop/virtual_camera.h"

#include <gtest/gtest.h>

#include "grop/crop.h"
#include "grop/random.h"

namespace grop {
namespace {

// LM-O's camera (PROTOCOL.md).
Mat3 LmoCameraK() {
  Mat3 k;
  k << 572.4114, 0, 325.2611, 0, 573.57043, 242.04899, 0, 0, 1;
  return k;
}

Vec2 ProjectThrough(const Mat3& k, const Vec3& p) {
  const Vec3 h = k * p;
  return h.head<2>() / h.z();
}

TEST(RayRotation, IsTheIdentityAtThePrincipalPoint) {
  const Mat3 k = LmoCameraK();
  EXPECT_LT(GeodesicAngleDeg(RayRotation(k, Vec2(k(0, 2), k(1, 2))), Mat3::Identity()), 1e-5);
}

TEST(RayRotation, TurnsTheOpticalAxisOntoThePixelsRayWithoutTwist) {
  const Mat3 k = LmoCameraK();
  Rng rng(3);
  for (int i = 0; i < 100; ++i) {
    const Vec2 px(rng.Uniform(0, 639), rng.Uniform(0, 479));
    const Mat3 v = RayRotation(k, px);
    std::string why;
    ASSERT_TRUE(IsRotation(v, 1e-9, &why)) << why;
    const Vec3 ray = (k.inverse() * Vec3(px.x(), px.y(), 1)).normalized();
    EXPECT_LT((v * Vec3::UnitZ() - ray).norm(), 1e-12);
    // The least rotation: its axis is perpendicular to the optical axis and the ray.
    const Eigen::AngleAxisd aa(v);
    if (aa.angle() > 1e-6) {
      EXPECT_NEAR(aa.axis().dot(Vec3::UnitZ()), 0.0, 1e-9);
    }
  }
}

// V^T takes camera coordinates to the virtual camera's: a point seen through the virtual camera
// (pose V^T R, V^T t) lands where the homography K V^T K^-1 takes its image in the real camera,
// and the object's centre lands on the principal point.
TEST(RayRotation, IsTheVirtualCameraThatLooksAtTheObject) {
  const Mat3 k = LmoCameraK();
  Rng rng(5);
  for (int i = 0; i < 50; ++i) {
    const Mat3 r = RandomRotation(rng);
    const Vec3 t(rng.Uniform(-300, 300), rng.Uniform(-250, 250), rng.Uniform(800, 1200));
    const Mat3 v = RayRotation(k, ProjectThrough(k, t));
    EXPECT_LT((ProjectThrough(k, v.transpose() * t) - Vec2(k(0, 2), k(1, 2))).norm(), 1e-6);
    const Mat3 h = k * v.transpose() * k.inverse();
    for (int j = 0; j < 5; ++j) {
      const Vec3 x(rng.Uniform(-50, 50), rng.Uniform(-50, 50), rng.Uniform(-50, 50));
      const Vec2 virt = ProjectThrough(k, v.transpose() * (r * x + t));
      const Vec2 real = ProjectThrough(k, r * x + t);
      EXPECT_LT((ProjectThrough(h, Vec3(real.x(), real.y(), 1)) - virt).norm(), 1e-6);
    }
  }
}

TEST(VirtualCamera, CameraAndApparentRotationsAreInverses) {
  Rng rng(7);
  const Mat3 k = LmoCameraK();
  for (int i = 0; i < 50; ++i) {
    const Mat3 vr = RayRotation(k, Vec2(rng.Uniform(0, 639), rng.Uniform(0, 479)));
    const Mat3 vq = RayRotation(k, Vec2(rng.Uniform(0, 639), rng.Uniform(0, 479)));
    const Mat3 r = RandomRotation(rng);
    EXPECT_LT(GeodesicAngleDeg(CameraFromApparent(ApparentFromCamera(r, vr, vq), vr, vq), r), 1e-5);
  }
}

// Two views of an object at different places in the image, posed so that it looks the same from
// its own ray in both (same pose relative to each virtual camera): the cameras' relative rotation
// is not the identity, and CameraFromApparent of the identity gives it exactly.
TEST(VirtualCamera, TheSameLookFromTwoRaysGivesTheCamerasRotation) {
  const Mat3 k = LmoCameraK();
  Rng rng(9);
  for (int i = 0; i < 50; ++i) {
    const Mat3 look = RandomRotation(rng);  // object to virtual camera, both views
    const Vec3 tr(rng.Uniform(-300, 300), rng.Uniform(-250, 250), 1000);
    const Vec3 tq(rng.Uniform(-300, 300), rng.Uniform(-250, 250), 1000);
    const Mat3 vr = RayRotation(k, ProjectThrough(k, tr)),
               vq = RayRotation(k, ProjectThrough(k, tq));
    const Mat3 r_ref = vr * look, r_qry = vq * look;
    const Mat3 truth = r_qry * r_ref.transpose();
    EXPECT_LT(GeodesicAngleDeg(CameraFromApparent(Mat3::Identity(), vr, vq), truth), 1e-5);
  }
}

// The crop's virtual camera is the ray through the cropped box's centre: the crop centres the box
// (CropTransform), and K_crop maps the box centre (edge coordinates) to the crop's centre pixel.
TEST(CropCentreRotation, IsTheRayThroughTheBoxCentre) {
  const Mat3 k = LmoCameraK();
  Rng rng(11);
  for (int i = 0; i < 50; ++i) {
    const Box box{rng.Uniform(0, 500), rng.Uniform(0, 350), rng.Uniform(20, 140),
                  rng.Uniform(20, 140)};
    const CropTransform t = CropTransform::FromBox(box, 256);
    const Mat3 from_crop = CropCentreRotation(t.CropK(k), 256, 256);
    // Box centre in the centre convention (crop.h): half a pixel before its edge coordinate.
    const Mat3 from_box = RayRotation(k, Vec2(box.cx() - 0.5, box.cy() - 0.5));
    EXPECT_LT(GeodesicAngleDeg(from_crop, from_box), 1e-5);
  }
}

TEST(RayRotation, ASingularIntrinsicsIsAnError) {
  EXPECT_THROW(RayRotation(Mat3::Zero(), Vec2(1, 1)), std::invalid_argument);
}

}  // namespace
}  // namespace grop
