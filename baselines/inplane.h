// `inplane`: a non-learned 2D search for the rotation about the camera's optical axis. The
// reference crop is turned in-plane over a grid of angles and compared with the query crop; the
// answer is R = RotZ(theta) of the most similar angle (OpenCV camera axes, "query from
// reference"). It cannot see out-of-plane rotation: it is the floor a 3D method must beat on
// benchmarks whose queries carry a random in-plane turn (the Objaverse protocol), and exact on the
// sanity list whose query is the reference view itself turned (pairs/README.md).
//
// Geometry. A camera rolled about its optical axis by RotZ(theta) moves pixels by the similarity
// K_q RotZ(theta) K_r^-1; the crops (crop.h) are a scale and a shift of the full image, so in crop
// pixels the turn is still a rotation by theta (image y down: the same sense as
// grop::RotateInplane), a scale and a shift. The reference crop is mapped to the query crop by
//   p_query = k R2(theta) (p_ref - c_ref) + c_query,   R2(theta) = [cos -sin; sin cos],
// with the pivots c and the scale k chosen by `pivot` and `scale`:
// - pivot=centroid (default): c = the centroid of each crop's content mask (image_mask.h). The
//   centroid moves with the content, so for a turned view it is exact whatever box the crop was
//   cut from (the query's box is taken from the turned mask, so its centre is not the turned
//   reference's box centre); it also absorbs the object's offset from the optical axis between
//   two different views. pivot=principal: c = each crop's principal point (K_crop), the pure
//   rotation model K_q RotZ K_r^-1, exact only when the object is centred on the optical axis.
// - scale=area (default): k = sqrt(content area of the query / of the reference), which
//   absorbs the crop's resizing of boxes that change with the turn and with distance.
//   scale=focal: k = f_query / f_ref of the crops' intrinsics (the pure rotation model);
//   scale=none: k = 1.
//
// Similarity of the reference warped at theta (subscript r) with the query (q), on grey images
// g in [0, 1], their gradients (Sobel) and soft content masks m, at the working resolution
// `size` x `size` (INTER_AREA from the crop):
//   grey = normalised cross-correlation of g_r and g_q weighted by m_r m_q (texture where both
//          have content);
//   grad = sum(R2 grad g_r . grad g_q) / sqrt(sum |grad g_r|^2 sum |grad g_q|^2) (gradient
//          vectors turned with the image; silhouette edges on black backgrounds included);
//   iou  = sum min(m_r, m_q) / sum max(m_r, m_q) (shape);
//   similarity = (w_grey grey + w_grad grad + w_iou iou) / (w_grey + w_grad + w_iou).
// Search: a coarse grid of 360 / step_deg angles (0 included), then around the `refine_top` best
// local maxima every refine_deg out to the neighbouring grid angles, then a parabola through the
// best angle and its two refine_deg neighbours (sub-grid angle, at most refine_deg / 2 away).
// Score = the best similarity evaluated. A crop with no content, or with no grey-level edge at
// all (a blank crop), gives the identity with status fallback and a message.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "grop/method.h"

namespace grop::baselines {

struct InplaneOptions {
  double step_deg = 5.0;           // coarse grid spacing, degrees
  double refine_deg = 1.0;         // refinement spacing, degrees, at most step_deg (equal: none)
  int refine_top = 3;              // coarse local maxima refined
  int size = 64;                   // working resolution, pixels (the crop is resized to it)
  double w_grey = 1.0;             // weight of the grey-level correlation
  double w_grad = 1.0;             // weight of the gradient correlation
  double w_iou = 1.0;              // weight of the content masks' IoU
  std::string pivot = "centroid";  // centroid | principal
  std::string scale = "area";      // area | focal | none
  int mask_margin = 0;             // content mask shrunk by this many crop pixels

  void Check() const;  // throws UsageError
};

// The search on one pair, split so that each view is prepared once.
class InplaneSearch {
 public:
  explicit InplaneSearch(const InplaneOptions& options);

  // A crop at the working resolution.
  struct View {
    cv::Mat planes;         // CV_32FC4: grey, d/dx, d/dy, content mask (working pixels)
    cv::Point2d centroid;   // of the content mask, working pixels (centre convention)
    cv::Point2d principal;  // K_crop's principal point, working pixels
    double focal = 0;       // K_crop's fx, working pixels (0: unusable)
    double area = 0;        // content, working pixels
    double edges = 0;       // sum of squared gradients
  };
  View Prepare(const cv::Mat& rgb, const Mat3& K_crop) const;
  // Similarity of `ref` turned by `deg` degrees with `query` (in [-1, 1]).
  double Similarity(const View& ref, const View& query, double deg) const;

  struct Result {
    double deg = 0;       // in (-180, 180]
    double score = 0;     // the best similarity evaluated
    int evaluations = 0;  // similarities computed
  };
  Result Search(const View& ref, const View& query) const;
  // Why the pair cannot be searched ("" when it can).
  static std::string Unusable(const View& ref, const View& query);

  const InplaneOptions& options() const { return options_; }

 private:
  InplaneOptions options_;
};

class InplaneMethod : public Method {
 public:
  explicit InplaneMethod(const Options& options);
  Prediction Predict(const PairInput& pair) override;

 private:
  InplaneSearch search_;
  bool virtual_camera_;  // grop/virtual_camera.h
};

// Name "inplane"; options: step_deg, refine_deg, refine_top, size, w_grey, w_grad, w_iou, pivot,
// scale, mask_margin, virtual_camera, crop_size.
MethodInfo InplaneMethodInfo();
InplaneOptions InplaneOptionsFrom(const Options& options);

}  // namespace grop::baselines
