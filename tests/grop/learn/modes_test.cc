// Reading an answer off scored hypotheses (grop/learn/modes.h): the mode's centre and the densest
// mode, shared by `ours` and `relpose`.
#include "grop/learn/modes.h"

#include <gtest/gtest.h>

#include <vector>

#include "grop/learn/tensor.h"
#include "grop/rotation.h"

namespace grop::learn {
namespace {

// A plateau of equal scores from -7 to 13 degrees about z, whose argmax is its first entry: the
// mode mean is its centre, 3 degrees; a higher-scoring rotation beyond mode_deg (another mode)
// does not pull it, and a mode of one rotation is that rotation.
TEST(ModeMean, IsTheCentreOfTheArgmaxsPlateau) {
  std::vector<Mat3> rots;
  std::vector<float> scores;
  for (int d = -7; d <= 13; ++d) {
    rots.push_back(RotZ(RadFromDeg(d)));
    scores.push_back(1.0f);
  }
  for (int d = 20; d <= 60; d += 10) {
    rots.push_back(RotZ(RadFromDeg(d)));
    scores.push_back(-30.0f);  // in the window for mode_deg 90, but with weight e^-31
  }
  rots.push_back(RotX(RadFromDeg(120)));
  scores.push_back(1.0f);
  const torch::Tensor r = RotationsToTensor(rots), s = torch::tensor(scores);
  const Mat3 m = ModeMean(r, s, 0, 30.0);
  EXPECT_LT(GeodesicAngleDeg(m, RotZ(RadFromDeg(3))), 1e-4);
  EXPECT_TRUE(IsRotation(m, 1e-9));
  EXPECT_LT(GeodesicAngleDeg(ModeMean(r, s, 0, 90.0), RotZ(RadFromDeg(3))), 1e-3);
  EXPECT_LT(GeodesicAngleDeg(ModeMean(r, s, static_cast<int64_t>(rots.size()) - 1, 30.0),
                             RotX(RadFromDeg(120))),
            1e-4);
}

// An isolated spike (one rotation about x at logit 3) against a broad mode (eleven rotations
// about z within 10 degrees of 40, each at logit 2): the argmax is the spike, but the broad mode
// holds 11 e^2 = 81 against e^3 = 20 of the mass within 15 degrees, so it is the densest; with
// one candidate the answer is the argmax, and with a ball too small to hold two of the broad
// mode's rotations (0.5 degrees and less) the spike's higher weight wins.
TEST(DensestMode, PrefersTheHeaviestBallToAnIsolatedSpike) {
  std::vector<Mat3> rots = {RotX(RadFromDeg(100))};
  std::vector<float> logits = {3.0f};
  for (int d = 30; d <= 50; d += 2) {
    rots.push_back(RotZ(RadFromDeg(d)));
    logits.push_back(2.0f);
  }
  for (int d = 0; d < 20; ++d) {  // low-scoring background far from both
    rots.push_back(RotY(RadFromDeg(150 - d)));
    logits.push_back(-5.0f);
  }
  const torch::Tensor r = RotationsToTensor(rots), s = torch::tensor(logits);
  const int64_t m = DensestMode(r, s, 15.0, 64);
  EXPECT_LT(GeodesicAngleDeg(TensorToRotation(r[m]), RotZ(RadFromDeg(40))), 10.0 + 1e-6);
  EXPECT_LT(GeodesicAngleDeg(ModeMean(r, s, m, 15.0), RotZ(RadFromDeg(40))), 1e-4);
  EXPECT_EQ(DensestMode(r, s, 15.0, 1), 0);
  EXPECT_EQ(DensestMode(r, s, 0.5, 64), 0);
  // A ball of a ten-thousandth of a degree still holds its own float centre, and the mean of a
  // one-rotation mode is that rotation.
  EXPECT_EQ(DensestMode(r, s, 1e-4, 64), 0);
  EXPECT_LT(GeodesicAngleDeg(ModeMean(r, s, 5, 1e-4), TensorToRotation(r[5])), 1e-3);
}

// Equal masses: the first candidate in descending logit, then the lower index, wins, so that the
// answer does not depend on how a tie happens to be broken by a sort.
TEST(DensestMode, BreaksTiesByLogitThenIndex) {
  const torch::Tensor r =
      RotationsToTensor({RotX(RadFromDeg(90)), RotY(RadFromDeg(90)), RotZ(RadFromDeg(90))});
  EXPECT_EQ(DensestMode(r, torch::tensor({1.0f, 1.0f, 1.0f}), 10.0, 3), 0);
  EXPECT_EQ(DensestMode(r, torch::tensor({1.0f, 2.0f, 2.0f}), 10.0, 3), 1);
}

}  // namespace
}  // namespace grop::learn
