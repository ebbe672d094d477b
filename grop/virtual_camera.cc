#include "grop/virtual_camera.h"

#include <Eigen/Geometry>
#include <stdexcept>

namespace grop {

Mat3 RayRotation(const Mat3& K, const Vec2& pixel) {
  const Vec3 ray = K.inverse() * Vec3(pixel.x(), pixel.y(), 1.0);
  if (!ray.allFinite() || ray.z() <= 0)
    throw std::invalid_argument("virtual camera: no ray through that pixel (K must be invertible)");
  // Eigen's FromTwoVectors is the least rotation between the two directions (about their cross
  // product), which keeps the virtual camera's x axis as close to the image's as can be.
  return Eigen::Quaterniond::FromTwoVectors(Vec3::UnitZ(), ray.normalized()).toRotationMatrix();
}

Mat3 CropCentreRotation(const Mat3& K_crop, int width, int height) {
  return RayRotation(K_crop, Vec2(0.5 * (width - 1), 0.5 * (height - 1)));
}

Mat3 CameraFromApparent(const Mat3& R_apparent, const Mat3& V_reference, const Mat3& V_query) {
  return V_query * R_apparent * V_reference.transpose();
}

Mat3 ApparentFromCamera(const Mat3& R, const Mat3& V_reference, const Mat3& V_query) {
  return V_query.transpose() * R * V_reference;
}

Mat3 CameraFromCrops(const Mat3& R_apparent, const PairInput& pair) {
  auto v = [](const ViewInput& view) {
    return CropCentreRotation(view.K_crop, view.crop.cols, view.crop.rows);
  };
  return CameraFromApparent(R_apparent, v(pair.reference), v(pair.query));
}

OptionSpec VirtualCameraOptionSpec() {
  return OptionSpec::Bool("virtual_camera", false,
                          "read each crop as the view of a camera looking through its centre and "
                          "turn the estimate into the cameras' rotation (grop/virtual_camera.h; "
                          "false: as PROTOCOL.md, crops read as centred cameras)");
}

}  // namespace grop
