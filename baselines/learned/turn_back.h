// Test-time in-plane refinement for the learned baselines that read a pair of crops (`relpose`,
// `regress`; option `turn_back`): the answer R for a query is refined by turning the query crop
// back about its centre by R's in-plane angle phi (grop::NearestInplaneAngle) and predicting
// again on the nearly unturned pair, `passes` times. Why: XFeat's descriptors follow a turn of
// the image of about +-45 degrees only, so the correspondence field (pair_encoder.h) is sharpest
// near one of its quarter turns; a query turned back by its own estimated angle sits at the
// unturned block, where the match is cleanest. (It is the idea of iterative pose refinement, e.g.
// DeepIM, Li et al. ECCV 2018, applied to the one degree of freedom an image warp undoes exactly.)
//
// Frames: turning a crop about its centre by deg moves camera-frame points by RotZ(deg). A turn is
// rigid in the image, so it equals the list's own turn about the principal point followed by a
// crop re-centred on the object (grop::RotateInplane, view_loader.h). The turned-back query's
// ground truth is RotZ(-phi) R_gt, so its answer R2 gives RotZ(phi) R2. Each pass turns the
// original crop (one interpolation, not one per pass).
#pragma once

#include <functional>

#include <opencv2/core.hpp>

#include <vector>

#include "grop/method.h"
#include "grop/rotation.h"

namespace grop::baselines {

// The three options of the methods that offer the turn-back: `turn_back` (passes; 0: off),
// `turn_back_spread` (degrees; 0: off) and `turn_back_turns` (turned queries a pass makes with a
// spread; ignored without one). One reader and one spec list, so that every method spells and
// bounds them alike.
struct TurnBackOptions {
  int passes = 0;
  double spread_deg = 0.0;
  int turns = 3;

  // The three option specs, with this object's values as their defaults.
  std::vector<OptionSpec> Specs() const;
  // The values of a method's options (made from Specs()).
  static TurnBackOptions Read(const Options& o);
};

// The turns of one pass relative to its angle phi, degrees: `turns` angles evenly spaced from
// -spread to +spread ({-spread, 0, +spread} for 3), or {0} when spread_deg <= 0 or turns <= 1
// (RefineByTurningBack's ensemble, and relpose's turn_back_fuse=energy).
std::vector<double> TurnBackOffsetsDeg(double spread_deg, int turns = 3);

// The crop (CV_8UC3, square) turned by `deg` degrees about its centre, bilinear, zero outside.
cv::Mat TurnCropAboutCentre(const cv::Mat& crop, double deg);

// R refined `passes` times (0: R itself); `predict` answers a query crop against the fixed
// reference, query from reference.
// With spread_deg > 0 each pass is a test-time ensemble: the query turned back by phi + d for each
// of TurnBackOffsetsDeg(spread_deg, turns) (phi - spread, phi, phi + spread for 3 turns), each
// answer composed with its own turn, and the chordal mean of them (NearestRotation of their sum):
// it averages out answers that vary with small changes of the crop.
Mat3 RefineByTurningBack(const cv::Mat& query_crop, Mat3 R, int passes,
                         const std::function<Mat3(const cv::Mat& query_crop)>& predict,
                         double spread_deg = 0.0, int turns = 3);
// The same with a method's options.
Mat3 RefineByTurningBack(const cv::Mat& query_crop, const Mat3& R, const TurnBackOptions& options,
                         const std::function<Mat3(const cv::Mat& query_crop)>& predict);

}  // namespace grop::baselines
