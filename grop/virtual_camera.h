// Off-centre crops and the cameras' relative rotation.
//
// A method that reads a crop as a centred camera's image (every crop-reading method of the
// paper's protocol does: ours, RelPose, the regression, the in-plane search) estimates the
// rotation between the two *virtual* cameras that look through the crops' centres, not between
// the real cameras. For an object off the optical axis the two differ: the two views' virtual
// cameras differ by 12.9 degrees for the median pair of pairs/lists/lmo-mini.json (up to 29;
// LM-O's objects lie anywhere in the frame), by 2.4 on GROP-Synth's test list, whose renders look
// at the object (the box centre's offset alone).
//
// With V_x the rotation from camera x to its virtual camera (the least rotation taking the
// optical axis (0, 0, 1) onto the ray through the crop's centre: V_x^T takes camera coordinates
// to the virtual camera's), the object-to-virtual-camera rotation is V_x^T R_x, so for the
// relative rotation R = R_q R_r^T (method.h):
//   R_apparent = V_q^T R V_r,   R = V_q R_apparent V_r^T.
// PROTOCOL.md's crops carry no such correction (its methods read them as centred cameras); the
// crop-reading methods' option `virtual_camera=true` makes it.
#pragma once

#include "grop/method.h"
#include "grop/rotation.h"

namespace grop {

// The least rotation taking (0, 0, 1) onto the ray K^-1 (u, v, 1) through the centre-convention
// pixel (u, v) (crop.h): the rotation from the camera to the one looking through that pixel.
Mat3 RayRotation(const Mat3& K, const Vec2& pixel);

// A crop's virtual camera: the ray through the centre of a width x height crop with intrinsics
// K_crop (the crop's centre pixel is ((width - 1) / 2, (height - 1) / 2); CropTransform centres
// the box there).
Mat3 CropCentreRotation(const Mat3& K_crop, int width, int height);

// The cameras' relative rotation from the virtual cameras', and back (formulas above).
Mat3 CameraFromApparent(const Mat3& R_apparent, const Mat3& V_reference, const Mat3& V_query);
Mat3 ApparentFromCamera(const Mat3& R, const Mat3& V_reference, const Mat3& V_query);

// CameraFromApparent with each view's virtual camera from its crop and K_crop.
Mat3 CameraFromCrops(const Mat3& R_apparent, const PairInput& pair);

// The crop-reading methods' option: Bool "virtual_camera", default false (as PROTOCOL.md).
OptionSpec VirtualCameraOptionSpec();

}  // namespace grop
