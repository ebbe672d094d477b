// The shipped `ours` weights (methods/weights/ours-grop-synth/) do what they were shipped for:
// on the easiest case, a rendered unseen test object whose query is its reference view turned
// about the optical axis, they recover the turn. The README measures 95.5% Acc@15 on the sanity
// mini list with the defaults (50,000 hypotheses); here 24 turns spread over the circle on six
// test objects, with 5,000 hypotheses to keep the test short, must be within 15 degrees on at
// least two thirds of the pairs (the first budget's weights, at the identity's level, got about
// one in ten). A weights file that loads but was broken in training or shipping fails this.
#include <gtest/gtest.h>

#include "baselines/rendered_views.h"
#include "grop/error.h"
#include "grop/virtual_camera.h"
#include "methods/ours/method.h"

namespace grop::ours {
namespace {

TEST(OursShippedWeights, RecoverInPlaneTurnsOfUnseenObjects) {
  Options opts("ours", OursMethodInfo().options);
  opts.Set("hypotheses", 5000);
  auto method = CreateOursMethod(opts);  // the shipped weights
  int within = 0, n = 0;
  for (int64_t object = 0; object < 6; ++object) {
    const testing::RenderedObject obj(object, /*fine_detail=*/false);
    for (const double roll : {-150.0, -60.0, 35.0, 120.0}) {
      const testing::RenderedScene s = testing::MakeRenderedScene(
          obj, "turn-" + std::to_string(object) + "-" + std::to_string(roll), 0.0,
          Vec3(0.3, 1.0, 0.2), roll, testing::CropK(380, 127.5, 127.5));
      const double err = GeodesicAngleDeg(method->Predict(s.pair).R, s.R_gt);
      within += err < 15.0;
      ++n;
      std::printf("object %lld turn %+.0f: error %.1f deg\n", static_cast<long long>(object), roll,
                  err);
    }
  }
  EXPECT_GE(3 * within, 2 * n) << within << " of " << n << " within 15 degrees";
}

// max_deg is a prior on the list's pairs: every answer lies within it of the identity, with the
// test-time turns too (the hypotheses are drawn about each turn, so that the undone turn lands in
// the ball); the fixed sets, which cover all of SO(3), refuse it.
TEST(OursShippedWeights, MaxDegKeepsEveryAnswerWithinThatAngleOfTheIdentity) {
  const testing::RenderedObject obj(2, /*fine_detail=*/false);
  for (const int turns : {1, 4}) {
    Options opts("ours", OursMethodInfo().options);
    opts.Set("hypotheses", 2000);
    opts.Set("turns", turns);
    opts.Set("max_deg", 25.0);
    auto method = CreateOursMethod(opts);
    for (const double roll : {-120.0, 0.0, 90.0}) {
      const testing::RenderedScene s =
          testing::MakeRenderedScene(obj, "max-deg-" + std::to_string(roll), 0.0,
                                     Vec3(0.3, 1.0, 0.2), roll, testing::CropK(380, 127.5, 127.5));
      EXPECT_LE(GeodesicAngleDeg(method->Predict(s.pair).R, Mat3::Identity()), 25.0 + 1e-6)
          << "turns " << turns << ", roll " << roll;
    }
  }
  Options fib("ours", OursMethodInfo().options);
  fib.Set("search", "fibonacci");
  fib.Set("max_deg", 90.0);
  EXPECT_THROW(CreateOursMethod(fib), UsageError);
}

// virtual_camera=true turns the same answer into the cameras' rotation (grop/virtual_camera.h),
// here for crops whose principal points lie far off their centres (objects off the optical axis:
// the crops' intrinsics say so; the answer's turn is what changes, the crops are the same).
TEST(OursShippedWeights, TheVirtualCameraTurnsTheAnswerIntoTheCamerasRotation) {
  const testing::RenderedObject obj(3, /*fine_detail=*/false);
  PairInput pair =
      testing::MakeRenderedScene(obj, "virtual-camera", 0.0, Vec3(0.3, 1.0, 0.2), 40.0).pair;
  pair.reference.K_crop = testing::CropK(380, -60.0, 300.0);
  pair.query.K_crop = testing::CropK(380, 300.0, -40.0);
  Options opts("ours", OursMethodInfo().options);
  opts.Set("hypotheses", 2000);
  const Mat3 plain = CreateOursMethod(opts)->Predict(pair).R;
  opts.Set("virtual_camera", true);
  const Mat3 vc = CreateOursMethod(opts)->Predict(pair).R;
  EXPECT_LT((vc - CameraFromCrops(plain, pair)).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_GT(GeodesicAngleDeg(vc, plain), 10.0);
}

// mode_deg reads the answer off every turn's pooled hypotheses: with a ball too small to hold two
// of them each ball's mass is its own weight, so the densest mode is the argmax over all turns
// and the answer is the default's (to float rounding: the mode's mean is projected onto SO(3),
// the argmax is the float hypothesis as drawn); a wide ball moves it, to a rotation near a high score (the
// densest region of 2,000 hypotheses holds the argmax's neighbourhood on this easy pair); and the
// coarse-to-fine search, which keeps no scored set, refuses it.
TEST(OursShippedWeights, ModeDegReadsTheAnswerOffThePooledTurns) {
  const testing::RenderedObject obj(1, /*fine_detail=*/false);
  const testing::RenderedScene s = testing::MakeRenderedScene(
      obj, "mode-deg", 0.0, Vec3(0.3, 1.0, 0.2), 100.0, testing::CropK(380, 127.5, 127.5));
  Options opts("ours", OursMethodInfo().options);
  opts.Set("hypotheses", 2000);
  const Prediction argmax = CreateOursMethod(opts)->Predict(s.pair);
  opts.Set("mode_deg", 1e-4);
  const Prediction tiny = CreateOursMethod(opts)->Predict(s.pair);
  EXPECT_LT(GeodesicAngleDeg(tiny.R, argmax.R), 0.05);
  EXPECT_NEAR(tiny.score, argmax.score, 1e-5);
  opts.Set("mode_deg", 30.0);
  const Prediction wide = CreateOursMethod(opts)->Predict(s.pair);
  EXPECT_TRUE(IsRotation(wide.R, 1e-9));
  EXPECT_GT(GeodesicAngleDeg(wide.R, argmax.R), 1e-3);
  EXPECT_LT(GeodesicAngleDeg(wide.R, s.R_gt), 30.0);
  Options c2f("ours", OursMethodInfo().options);
  c2f.Set("search", "coarse-to-fine");
  c2f.Set("mode_deg", 15.0);
  EXPECT_THROW(CreateOursMethod(c2f), UsageError);
}

}  // namespace
}  // namespace grop::ours
