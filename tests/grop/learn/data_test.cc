// Training data (grop/learn/data.h): validation pairs can be turned in-plane like a test list.
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "grop/error.h"
#include "grop/learn/data.h"
#include "grop/learn/tensor.h"
#include "grop/rotation.h"
#include "grop/virtual_camera.h"
#include "methods/ours_test_util.h"
#include "test_util.h"

namespace grop {
namespace {

// Every pair of `list`, in order.
std::vector<size_t> AllPairs(const PairList& list) {
  std::vector<size_t> all(list.pairs.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = i;
  return all;
}

// Small crops, no backgrounds, queries turned with probability `inplane_prob`.
learn::DataOptions SmallTraining(double inplane_prob) {
  learn::DataOptions d;
  d.crop_size = 64;
  d.input_size = 32;
  d.inplane_prob = inplane_prob;
  d.background_prob = 0.0;
  return d;
}

learn::Batch Validation(const PairList& list, bool turn) {
  learn::DataOptions d = SmallTraining(0.0);
  d.augment = false;
  d.inplane_all = turn;
  return learn::PairData(list, d).Make(AllPairs(list), 0);
}

// With inplane_all every query is turned about the camera axis by its own fixed angle, the
// ground truth composed with that turn (R_gt' = Rz(theta) R_gt), and the reference untouched.
TEST(LearnData, ValidationTurnsEveryQueryByAFixedAngle) {
  testing::TempDir tmp;
  const PairList list = testing::BoxPairs(tmp.path(), 2);
  const learn::Batch plain = Validation(list, false), turned = Validation(list, true);
  const learn::Batch again = Validation(list, true);
  EXPECT_TRUE(torch::equal(turned.qry, again.qry));  // the angle is the pair's, not a fresh draw
  EXPECT_TRUE(torch::equal(turned.ref, plain.ref));
  int turned_pairs = 0;
  for (size_t i = 0; i < list.pairs.size(); ++i) {
    // (R_gt travels as float32.)
    EXPECT_LT((learn::TensorToRotation(plain.R_gt[i]) - list.pairs[i].R_gt).norm(), 1e-6) << i;
    const Mat3 z = learn::TensorToRotation(turned.R_gt[i]) * list.pairs[i].R_gt.transpose();
    EXPECT_NEAR(z(2, 2), 1.0, 1e-5) << i;  // a rotation about the camera's z axis
    const double theta = DegFromRad(std::atan2(z(1, 0), z(0, 0)));
    if (std::abs(theta) > 1.0) {
      ++turned_pairs;
      EXPECT_FALSE(torch::equal(turned.qry[i], plain.qry[i])) << i;
    }
  }
  EXPECT_GT(turned_pairs, static_cast<int>(list.pairs.size()) * 9 / 10);
}

// Training turns every query (inplane_prob 1) by at most inplane_max_deg; the turns spread over
// that range, and validation still turns by U(-180, 180) whatever the training bound.
TEST(LearnData, TrainingTurnsStayWithinTheirBound) {
  testing::TempDir tmp;
  const PairList list = testing::BoxPairs(tmp.path(), 2);
  learn::DataOptions d = SmallTraining(1.0);
  d.inplane_max_deg = 45.0;
  const std::vector<size_t> all = AllPairs(list);
  double largest = 0;
  for (int epoch = 0; epoch < 4; ++epoch) {
    const learn::Batch b = learn::PairData(list, d).Make(all, epoch);
    for (size_t i = 0; i < all.size(); ++i) {
      const Mat3 z = learn::TensorToRotation(b.R_gt[i]) * list.pairs[i].R_gt.transpose();
      EXPECT_NEAR(z(2, 2), 1.0, 1e-5) << i;
      const double theta = std::abs(DegFromRad(std::atan2(z(1, 0), z(0, 0))));
      EXPECT_LE(theta, 45.0 + 1e-3) << i;
      largest = std::max(largest, theta);
    }
  }
  EXPECT_GT(largest, 30.0);
  const learn::Batch v = Validation(list, true);
  double val_largest = 0;
  for (size_t i = 0; i < list.pairs.size(); ++i) {
    const Mat3 z = learn::TensorToRotation(v.R_gt[i]) * list.pairs[i].R_gt.transpose();
    val_largest = std::max(val_largest, std::abs(DegFromRad(std::atan2(z(1, 0), z(0, 0)))));
  }
  EXPECT_GT(val_largest, 45.0);
}

// A turn about a principal point far from the object (an object near a real frame's edge, as in
// LM-O) would take it out of the image, which leaves no crop: such a query is left unturned, with
// its ground truth, instead of failing the batch; turns that keep the object are still made.
TEST(LearnData, ATurnThatWouldTakeTheObjectOutOfTheFrameIsNotMade) {
  testing::TempDir tmp;
  PairList list = testing::BoxPairs(tmp.path(), 2);
  for (Pair& p : list.pairs) p.query.K(0, 2) += 150;  // principal point far right of the object
  learn::DataOptions d = SmallTraining(1.0);
  const std::vector<size_t> all = AllPairs(list);
  int unturned = 0, turned = 0;
  for (int epoch = 0; epoch < 3; ++epoch) {
    learn::Batch b;
    ASSERT_NO_THROW(b = learn::PairData(list, d).Make(all, epoch)) << epoch;
    for (size_t i = 0; i < all.size(); ++i) {
      const Mat3 z = learn::TensorToRotation(b.R_gt[i]) * list.pairs[i].R_gt.transpose();
      const double theta = std::abs(DegFromRad(std::atan2(z(1, 0), z(0, 0))));
      (theta < 1e-3 ? unturned : turned) += 1;
      // Kept turns are small: about a point 150 px away, a large one moves the box out.
      EXPECT_LT(theta, 60.0) << i;
    }
  }
  EXPECT_GT(unturned, 0);
  EXPECT_GT(turned, 0);
}

// shared_turn_prob turns both views by one angle: the reference changes, and the ground truth is
// conjugated by that roll (RotZ(phi) R_gt RotZ(phi)^T; no query turn here), so its angle stays.
TEST(LearnData, ASharedTurnConjugatesTheGroundTruth) {
  testing::TempDir tmp;
  const PairList list = testing::BoxPairs(tmp.path(), 2);
  learn::DataOptions d = SmallTraining(0.0);
  const std::vector<size_t> all = AllPairs(list);
  const learn::Batch plain = learn::PairData(list, d).Make(all, 0);
  d.shared_turn_prob = 1.0;
  const learn::Batch shared = learn::PairData(list, d).Make(all, 0);
  int conjugated = 0;
  for (size_t i = 0; i < all.size(); ++i) {
    const Mat3 g = list.pairs[i].R_gt, s = learn::TensorToRotation(shared.R_gt[i]);
    EXPECT_NEAR(RotationAngle(s), RotationAngle(g), 1e-5) << i;
    // s = Rz g Rz^T for some roll: the z axis's image under s is Rz applied to g's.
    const Vec3 a = g * Vec3::UnitZ(), b = s * Vec3::UnitZ();
    EXPECT_NEAR(a.z(), b.z(), 1e-5) << i;
    if (!torch::equal(shared.ref[i], plain.ref[i])) ++conjugated;
  }
  EXPECT_GT(conjugated, static_cast<int>(all.size()) * 9 / 10);
}

// Checks an augmentation that only changes pixels: with `field` set to 1 (from 0, the other
// options as `d`), the training crops change, the ground truths and every other draw (the query's
// turn) stay as they were, the batch is the same whatever the loader threads, and validation is
// untouched. Returns how many of the 2 x pairs views changed.
int ViewsChangedByAPixelAugmentation(const PairList& list, learn::DataOptions d,
                                     double learn::DataOptions::*field) {
  const std::vector<size_t> all = AllPairs(list);
  const learn::Batch plain = learn::PairData(list, d).Make(all, 0);
  d.*field = 1.0;
  const learn::Batch changed_batch = learn::PairData(list, d).Make(all, 0);
  d.threads = 2;
  const learn::Batch changed2 = learn::PairData(list, d).Make(all, 0);
  EXPECT_TRUE(torch::equal(changed_batch.R_gt, plain.R_gt));
  EXPECT_TRUE(torch::equal(changed_batch.ref, changed2.ref));
  EXPECT_TRUE(torch::equal(changed_batch.qry, changed2.qry));
  int changed = 0;
  for (size_t i = 0; i < all.size(); ++i) {
    changed += !torch::equal(changed_batch.ref[i], plain.ref[i]);
    changed += !torch::equal(changed_batch.qry[i], plain.qry[i]);
  }
  d.augment = false;
  const learn::Batch val = learn::PairData(list, d).Make(all, 0);
  d.*field = 0.0;
  EXPECT_TRUE(torch::equal(val.ref, learn::PairData(list, d).Make(all, 0).ref));
  return changed;
}

// occlude_prob pastes another view's object over the views and changes nothing else.
TEST(LearnData, OccludersChangeTheCropsAndNothingElse) {
  testing::TempDir tmp;
  const PairList list = testing::BoxPairs(tmp.path(), 2);
  const int changed =
      ViewsChangedByAPixelAugmentation(list, SmallTraining(0.5), &learn::DataOptions::occlude_prob);
  // Every view gets one; a few may land where the crop shows nothing of it (clipped).
  EXPECT_GT(changed, static_cast<int>(list.pairs.size()) * 2 * 9 / 10);
}

// virtual_camera: each pair's ground truth becomes the rotation between its crops' virtual cameras
// (V_q^T R V_r, V from each crop's box and K; grop/virtual_camera.h), and nothing else changes.
TEST(LearnData, TheVirtualCameraFrameTurnsOnlyTheGroundTruths) {
  testing::TempDir tmp;
  const PairList list = testing::BoxPairs(tmp.path(), 2);
  const std::vector<size_t> all = AllPairs(list);
  learn::DataOptions d = SmallTraining(0.0);
  d.augment = false;
  const learn::Batch plain = learn::PairData(list, d).Make(all, 0);
  d.virtual_camera = true;
  const learn::Batch vc = learn::PairData(list, d).Make(all, 0);
  EXPECT_TRUE(torch::equal(vc.ref, plain.ref));
  EXPECT_TRUE(torch::equal(vc.qry, plain.qry));
  int turned = 0;
  for (size_t i = 0; i < all.size(); ++i) {
    const Pair& p = list.pairs[i];
    auto v = [&](const PairView& view) {
      return CropCentreRotation(CropTransform::FromBox(view.bbox, d.crop_size).CropK(view.K),
                                d.crop_size, d.crop_size);
    };
    const Mat3 want =
        ApparentFromCamera(learn::TensorToRotation(plain.R_gt[i]), v(p.reference), v(p.query));
    EXPECT_LT((learn::TensorToRotation(vc.R_gt[i]) - want).cwiseAbs().maxCoeff(), 1e-5) << i;
    turned += GeodesicAngleDeg(want, learn::TensorToRotation(plain.R_gt[i])) > 0.01;
  }
  EXPECT_GT(turned, 0);  // the boxes are off the principal point
}

// photometric_prob jitters every view's colours (and blurs and noises some) and changes nothing
// else.
TEST(LearnData, PhotometricAugmentationChangesTheCropsAndNothingElse) {
  testing::TempDir tmp;
  const PairList list = testing::BoxPairs(tmp.path(), 2);
  EXPECT_EQ(ViewsChangedByAPixelAugmentation(list, SmallTraining(0.5),
                                             &learn::DataOptions::photometric_prob),
            static_cast<int>(list.pairs.size()) * 2);
}

// The share of a crop's pixels whose colour is `rgb` within 2 grey levels (the crop tensor is
// normalised: (v / 255 - 0.5) / 0.5).
double ShareOfColour(const torch::Tensor& crop, const cv::Vec3b& rgb) {
  torch::Tensor near = torch::ones({crop.size(1), crop.size(2)}, torch::kBool);
  for (int c = 0; c < 3; ++c) {
    const double want = (rgb[c] / 255.0 - 0.5) / 0.5;
    near = near & ((crop[c] - want).abs() < 2.0 / 255.0 / 0.5);
  }
  return near.to(torch::kDouble).mean().item<double>();
}

// With a backgrounds folder, every view (background_prob 1) shows a window of one of its images
// behind the object: with one plain-coloured image, part of each crop is that colour, which the
// views' own black backgrounds never are; deterministic whatever the loader threads; never in
// validation.
TEST(LearnData, ImageBackgroundsShowTheFoldersImagesBehindTheObject) {
  testing::TempDir tmp;
  const PairList list = testing::BoxPairs(tmp.path(), 2);
  const cv::Vec3b rgb(200, 30, 90);
  std::filesystem::create_directories(tmp / "bg");
  cv::imwrite((tmp / "bg" / "plain.png").string(),
              cv::Mat(300, 500, CV_8UC3, cv::Scalar(rgb[2], rgb[1], rgb[0])));  // BGR on disk
  learn::DataOptions d = SmallTraining(0.5);
  const std::vector<size_t> all = AllPairs(list);
  const learn::Batch black = learn::PairData(list, d).Make(all, 0);
  d.background_prob = 1.0;
  d.backgrounds = (tmp / "bg").string();
  const learn::Batch photo = learn::PairData(list, d).Make(all, 0);
  d.threads = 2;
  const learn::Batch photo2 = learn::PairData(list, d).Make(all, 0);
  EXPECT_TRUE(torch::equal(photo.ref, photo2.ref));
  EXPECT_TRUE(torch::equal(photo.qry, photo2.qry));
  d.augment = false;
  const learn::Batch val = learn::PairData(list, d).Make(all, 0);
  for (size_t i = 0; i < all.size(); ++i) {
    EXPECT_GT(ShareOfColour(photo.ref[i], rgb), 0.01) << i;
    EXPECT_GT(ShareOfColour(photo.qry[i], rgb), 0.01) << i;
    EXPECT_EQ(ShareOfColour(black.ref[i], rgb), 0.0) << i;
    EXPECT_EQ(ShareOfColour(val.ref[i], rgb), 0.0) << i;
  }
}

// A background image that cannot be decoded stops the data's construction with its file's name.
TEST(LearnData, AnUnreadableBackgroundImageIsNamed) {
  testing::TempDir tmp;
  const PairList list = testing::BoxPairs(tmp.path(), 1);
  std::filesystem::create_directories(tmp / "bg");
  std::ofstream(tmp / "bg" / "broken.jpg") << "not a jpeg";
  learn::DataOptions d = SmallTraining(0.5);
  d.backgrounds = (tmp / "bg").string();
  d.background_prob = 1.0;  // data that draws none (validation, probability 0) decodes none
  try {
    learn::PairData data(list, d);
    FAIL() << "no error";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("broken.jpg"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace grop
