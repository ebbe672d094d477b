// Two-view test data for the feature-matching baselines, made by the real renderer
// (renderers/): a seeded procedural test object (renderers/procedural.h; textured, non-symmetric)
// rendered by the OSMesa backend with its defaults (4x multisampled colour, light at the camera)
// and composited over black, as the benchmark's crops of GROP-Synth renders are.
#pragma once

#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "grop/method.h"
#include "grop/rotation.h"
#include "renderers/renderer.h"

namespace grop::testing {

class RenderedObject {
 public:
  // The procedural test object `test_index` (render::Split::kTest), normalised (largest side 1,
  // centred at the origin). Creates a renderer bound to the calling thread: use the object on
  // that thread only.
  // With `fine_detail`, every texture is modulated by fine fractal luminance noise first
  // (rendered_views.cc): GROP-Synth's textures are deliberately low-frequency (stripes, smooth
  // noise, a few patches), and on them SIFT finds a few dozen keypoints per crop, too few to test
  // the pose geometry on.
  explicit RenderedObject(int64_t test_index, bool fine_detail = true);
  ~RenderedObject();

  // The object seen by a camera with intrinsics K (centre convention, size x size pixels) and
  // pose x_cam = R x_obj + t: CV_8UC3 RGB, premultiplied by coverage over a black (zero)
  // background.
  cv::Mat View(const Mat3& K, const Mat3& R, const Vec3& t, int size) const;
  // The same camera's depth: CV_32FC1 camera z (object units, read as metres), 0 = no surface.
  cv::Mat Depth(const Mat3& K, const Mat3& R, const Vec3& t, int size) const;

 private:
  std::unique_ptr<render::Renderer> renderer_;
  render::MeshId mesh_ = 0;
};

// Rotation of `deg` degrees about `axis` (normalised here).
Mat3 AxisAngleDeg(const Vec3& axis, double deg);

// Intrinsics of a crop: focal f, principal point (cx, cy), pixels.
Mat3 CropK(double f, double cx, double cy);

// A pair of views of a rendered object for the correspondence baselines' tests and benchmarks:
// the reference at R_ref = RotX(-0.5) RotY(0.4), 2 units away (the object fills most of the 256 px
// crop, as the benchmark's crops do), the query `angle_deg` further about `axis` through the
// object's centre, then rolled by `roll_deg` about its optical axis; reference intrinsics
// CropK(380, 127.5, 127.5), the query's `K_query`. R_gt = R_query R_ref^T.
struct RenderedScene {
  PairInput pair;
  Mat3 R_gt;
};
RenderedScene MakeRenderedScene(const RenderedObject& object, const std::string& id,
                                double angle_deg, const Vec3& axis = Vec3(0.3, 1.0, 0.2),
                                double roll_deg = 0.0,
                                const Mat3& K_query = CropK(400, 125.0, 129.0));

// MakeRenderedScene with each view's depth crop (ViewInput::depth, from the renderer) and mask
// crop (ViewInput::mask: 255 where the depth is non-zero), for the depth methods (zsp).
RenderedScene MakeRenderedDepthScene(const RenderedObject& object, const std::string& id,
                                     double angle_deg, const Vec3& axis = Vec3(0.3, 1.0, 0.2),
                                     double roll_deg = 0.0,
                                     const Mat3& K_query = CropK(400, 125.0, 129.0));

// How often `method` is within 5 degrees at 20 degrees apart: test objects 0-7 (with fine detail)
// about three axes, query intrinsics `K_query` (MakeRenderedScene); printed with `label`.
struct RenderedSample {
  int within = 0, fallbacks = 0, n = 0;
};
RenderedSample MeasureRenderedSample(Method& method, const std::string& label,
                                     const Mat3& K_query = CropK(400, 125.0, 129.0));

}  // namespace grop::testing
