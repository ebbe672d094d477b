// The files of a posed photo capture (docs/captures.md): COLMAP sparse models (text and binary
// `cameras` and `images`) and NeRF-style `transforms.json` (instant-ngp, nerfstudio), parsed into
// one form, a CaptureModel, from their bytes (`file` names each in errors; FormatError for
// anything malformed: the fuzz targets in tests/fuzz call these). Nothing here touches the disk.
//
// Conventions, written once:
// - Poses: every frame's R is its world-to-camera rotation in OpenCV camera axes (x right, y down,
//   z forward) and `center` its camera centre in world coordinates: a world point X is at
//   R (X - center) in the camera. The world is the capture's own (COLMAP's or the file's), static
//   with the object, so R is GROP's object-to-camera rotation (grop/pair_list.h).
//   - COLMAP stores world-to-camera (qvec = QW QX QY QZ, Hamilton, and tvec) in OpenCV axes
//   already:
//     R = R(q) (normalised), center = -R^T t.
//   - transforms.json stores camera-to-world 4x4 `transform_matrix` in OpenGL camera axes (x right,
//     y up, z backward): R = diag(1, -1, -1) M^T with M its 3x3 block, center = its translation.
//     The block must be a rotation within 1e-4 (a scaled or sheared matrix is refused, not
//     repaired) and the last row 0 0 0 1; it is then made exactly orthonormal.
// - Intrinsics: both formats put pixel centres at half-integers (COLMAP: the image's top-left
//   corner is (0, 0), the first pixel's centre (0.5, 0.5); instant-ngp and nerfstudio the same, and
//   their default principal point is w/2, h/2). GROP puts them at integers (grop/crop.h), as OpenCV
//   does: CaptureCamera::K() subtracts 0.5 from cx and cy.
// - Distortion: OpenCV's model and coefficient order (k1, k2, p1, p2[, k3, k4, k5, k6]), which is
//   COLMAP's for the models below and the one nerfstudio and instant-ngp write.
//
// COLMAP camera models read (the ones a phone capture gives, and FULL_OPENCV, which OpenCV also
// undistorts): SIMPLE_PINHOLE (f, cx, cy), PINHOLE (fx, fy, cx, cy), SIMPLE_RADIAL (f, cx, cy, k),
// RADIAL (f, cx, cy, k1, k2), OPENCV (fx, fy, cx, cy, k1, k2, p1, p2), FULL_OPENCV (fx, fy, cx, cy,
// k1, k2, p1, p2, k3, k4, k5, k6). The fisheye and FOV models are refused, naming the model.
//
// transforms.json fields read: top level and per frame (a frame's own value wins): `fl_x`, `fl_y`,
// `cx`, `cy`, `w`, `h`, `camera_angle_x`, `camera_angle_y`, `k1`, `k2`, `k3`, `k4`, `p1`, `p2`,
// `camera_model` (absent, "OPENCV", "PINHOLE" or "SIMPLE_PINHOLE"; fisheye is refused); per frame
// `file_path`, `transform_matrix`, `mask_path`. fl_x or camera_angle_x must be given (fl_y defaults
// to fl_x, or comes from camera_angle_y); w and h may be left to the images (CaptureCamera
// keeps them 0 and ResolveCaptureCamera fills them in).
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "grop/rotation.h"

namespace grop::pairs {

struct CaptureCamera {
  std::string model;          // COLMAP's model name; transforms.json: "OPENCV" or "PINHOLE"
  int width = 0, height = 0;  // pixels; 0 when the file leaves them to the image
  // As the file gives them (pixel centres at half-integers); NaN: to be derived from the image
  // size (transforms.json: fx from camera_angle_x, cx = w / 2, ...), by ResolveCaptureCamera.
  double fx = std::numeric_limits<double>::quiet_NaN();
  double fy = std::numeric_limits<double>::quiet_NaN();
  double cx = std::numeric_limits<double>::quiet_NaN();
  double cy = std::numeric_limits<double>::quiet_NaN();
  double angle_x = std::numeric_limits<double>::quiet_NaN();  // radians, transforms.json
  double angle_y = std::numeric_limits<double>::quiet_NaN();
  // OpenCV order k1, k2, p1, p2[, k3, k4, k5, k6]; empty or all zero: a pinhole camera.
  std::vector<double> dist;

  bool HasDistortion() const;
  // GROP's K (pixel centres at integers: cx - 0.5, cy - 0.5). Only after ResolveCaptureCamera.
  Mat3 K() const;
};

// Fills in what the file left to the image (size, focal length from the field of view, centre)
// and checks the size against the image's. `where` names the file and the frame in errors
// (FormatError).
void ResolveCaptureCamera(CaptureCamera& camera, int image_width, int image_height,
                          const std::string& file, const std::string& where);

struct CaptureFrame {
  std::string name;   // COLMAP's NAME (relative to the image folder); transforms.json's file_path
  std::string mask;   // transforms.json's mask_path, or ""
  size_t camera = 0;  // index into CaptureModel::cameras
  Mat3 R = Mat3::Identity();   // world-to-camera, OpenCV axes (see the header comment)
  Vec3 center = Vec3::Zero();  // camera centre, world coordinates
  std::string where;           // "image 3 (IMG_0003.jpg)", "frames[2] (./images/r_2)": for errors
};

struct CaptureModel {
  std::string format;  // "colmap-text", "colmap-binary", "nerf-transforms"
  std::vector<CaptureCamera> cameras;
  std::vector<CaptureFrame> frames;  // sorted by name; names unique
};


// COLMAP's cameras.txt and images.txt (the comments and blank lines COLMAP writes are skipped;
// the second line of an image, its 2D points, is not read).
CaptureModel ParseColmapText(std::string_view cameras, const std::string& cameras_file,
                             std::string_view images, const std::string& images_file);
// COLMAP's cameras.bin and images.bin (little-endian, as COLMAP writes them).
CaptureModel ParseColmapBinary(std::string_view cameras, const std::string& cameras_file,
                               std::string_view images, const std::string& images_file);
// A NeRF-style transforms.json.
CaptureModel ParseTransformsJson(std::string_view text, const std::string& file);

}  // namespace grop::pairs
