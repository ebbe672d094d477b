#include "grop/pair_stats.h"

#include <gtest/gtest.h>

#include <cmath>

#include "test_util.h"

namespace grop {
namespace {

using testing::MakeSyntheticPairList;

// Two objects of 3 and 2 pairs with chosen angles, boxes and visible fractions: each object's
// medians are its own pairs' (the middle one; the mean of the middle two for an even count),
// the box over both views, the visible fraction the pair's less visible view's.
TEST(PairStats, EachObjectsMediansAreOfItsOwnPairsAndViews) {
  PairList list = MakeSyntheticPairList(5, {"cat", "duck"}, 1, Averaging::kPerObject);
  const char* objects[] = {"cat", "cat", "cat", "duck", "duck"};
  const double angles[] = {10, 50, 20, 80, 40};
  const double ref_side[] = {60, 70, 100, 30, 40};
  const double qry_side[] = {64, 66, 90, 20, 50};
  const double ref_visib[] = {1.0, 0.2, 0.9, 0.5, 0.7};
  const double qry_visib[] = {0.4, 0.8, 0.95, 0.6, 0.1};
  for (int i = 0; i < 5; ++i) {
    Pair& p = list.pairs[i];
    p.object = objects[i];
    p.angle_deg = angles[i];
    p.reference.bbox = {0, 0, ref_side[i], ref_side[i] / 2};  // the longer side counts
    p.query.bbox = {0, 0, qry_side[i] / 2, qry_side[i]};
    p.reference.extra["visib_fract"] = ref_visib[i];
    p.query.extra["visib_fract"] = qry_visib[i];
  }
  const ListStats s = StatsOf(list);
  ASSERT_EQ(s.per_object.size(), 2u);
  const PairStats& cat = s.per_object.at("cat");
  EXPECT_EQ(cat.pairs, 3);
  EXPECT_DOUBLE_EQ(cat.median_angle_deg, 20);
  EXPECT_DOUBLE_EQ(cat.median_box_px, 0.5 * (66 + 70));  // of 60 64 66 70 90 100
  EXPECT_DOUBLE_EQ(cat.median_visible_fraction, 0.4);    // of 0.4 0.2 0.9
  const PairStats& duck = s.per_object.at("duck");
  EXPECT_EQ(duck.pairs, 2);
  EXPECT_DOUBLE_EQ(duck.median_angle_deg, 60);
  EXPECT_DOUBLE_EQ(duck.median_box_px, 35);             // of 20 30 40 50
  EXPECT_DOUBLE_EQ(duck.median_visible_fraction, 0.3);  // of 0.5 0.1
  EXPECT_EQ(s.all.pairs, 5);
  EXPECT_DOUBLE_EQ(s.all.median_angle_deg, 40);
  EXPECT_DOUBLE_EQ(s.all.median_visible_fraction, 0.4);  // of 0.4 0.2 0.9 0.5 0.1
}

// A list of renders records no visible fraction: that median is NaN (printed "-"), the others
// are there; one view without it is enough to make its pair's NaN.
TEST(PairStats, WithoutVisibleFractionsThatMedianIsMissingAndTheOthersAreNot) {
  PairList list = MakeSyntheticPairList(4, {"cat"}, 2, Averaging::kPooled);
  list.pairs[0].reference.extra["visib_fract"] = 0.5;
  EXPECT_TRUE(std::isnan(PairVisibleFraction(list.pairs[0])));
  const ListStats s = StatsOf(list);
  EXPECT_TRUE(std::isnan(s.all.median_visible_fraction));
  EXPECT_TRUE(std::isfinite(s.all.median_angle_deg));
  EXPECT_GT(s.all.median_box_px, 0);
  EXPECT_EQ(s.all.pairs, 4);
}

}  // namespace
}  // namespace grop
