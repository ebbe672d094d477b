#include "baselines/learned/turn_back.h"

#include <opencv2/imgproc.hpp>

#include "grop/view_loader.h"

namespace grop::baselines {

std::vector<OptionSpec> TurnBackOptions::Specs() const {
  return {OptionSpec::Int("turn_back", passes,
                          "test-time passes that turn the query crop back by the answer's "
                          "in-plane angle and predict again (0: off)",
                          0, 8),
          OptionSpec::Double("turn_back_spread", spread_deg,
                             "with turn_back, also turn the query back by the angle -+ this "
                             "many degrees and answer the chordal mean of the answers (0: off)",
                             0, 90),
          OptionSpec::Int("turn_back_turns", turns,
                          "with turn_back_spread, the turned queries of a pass, evenly spaced "
                          "from -spread to +spread (an odd count includes the answer's own "
                          "angle; ignored without a spread)",
                          1, 9)};
}

TurnBackOptions TurnBackOptions::Read(const Options& o) {
  TurnBackOptions t;
  t.passes = static_cast<int>(o.Int("turn_back"));
  t.spread_deg = o.Double("turn_back_spread");
  t.turns = static_cast<int>(o.Int("turn_back_turns"));
  return t;
}

std::vector<double> TurnBackOffsetsDeg(double spread_deg, int turns) {
  if (spread_deg <= 0 || turns <= 1) return {0.0};
  // -spread + 2 spread i / (turns - 1): exactly -spread, 0 and +spread for 3 turns (and for the
  // middle one of any odd count), so that 3 turns answer bit for bit what they did before.
  std::vector<double> d;
  for (int i = 0; i < turns; ++i) d.push_back(-spread_deg + 2.0 * spread_deg * i / (turns - 1));
  return d;
}

cv::Mat TurnCropAboutCentre(const cv::Mat& crop, double deg) {
  // The centre in pixel-centre coordinates (as warpAffine's): (size - 1) / 2.
  Mat3 k = Mat3::Identity();
  k(0, 2) = (crop.cols - 1) / 2.0;
  k(1, 2) = (crop.rows - 1) / 2.0;
  return RotateInplane(crop, k, deg, cv::INTER_LINEAR);
}

Mat3 RefineByTurningBack(const cv::Mat& query_crop, Mat3 R, int passes,
                         const std::function<Mat3(const cv::Mat& query_crop)>& predict,
                         double spread_deg, int turns) {
  // The answer for the query turned back by a, turned forward again. The return type is Mat3,
  // not deduced: `auto` would return Eigen's product expression, which refers to the two
  // temporary operands after they are destroyed (an ASan stack-buffer-underflow in CI).
  const auto turned_answer = [&](double a) -> Mat3 {
    return RotZ(a) * predict(TurnCropAboutCentre(query_crop, -DegFromRad(a)));
  };
  for (int i = 0; i < passes; ++i) {
    const double phi = NearestInplaneAngle(R);
    if (spread_deg <= 0 || turns <= 1) {
      R = turned_answer(phi);
      continue;
    }
    // The chordal mean of the answers for the query turned back by phi + d, d from -spread to
    // +spread. (One call after the other: the operands of + are evaluated in no fixed order.)
    Mat3 sum = Mat3::Zero();
    for (double d : TurnBackOffsetsDeg(spread_deg, turns))
      sum += turned_answer(phi + RadFromDeg(d));
    R = NearestRotation(sum);
  }
  return R;
}

Mat3 RefineByTurningBack(const cv::Mat& query_crop, const Mat3& R, const TurnBackOptions& options,
                         const std::function<Mat3(const cv::Mat& query_crop)>& predict) {
  return RefineByTurningBack(query_crop, R, options.passes, predict, options.spread_deg,
                             options.turns);
}

}  // namespace grop::baselines
