// The training hypotheses' draw shared by ours and relpose (grop/learn/hypotheses.h).
#include "grop/learn/hypotheses.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace grop::learn {
namespace {

// The drawn part comes in its documented order: the sampled positives within positive_deg, the
// near negatives within near_deg of the ground truth, then the peer negatives each within
// near_deg of one of the peers; Count() says how many, and the peer share is dropped without
// peers.
TEST(PairHypotheses, ComeInOrderWithinTheirRadiiAndAsManyAsCountSays) {
  HypothesisDraw d;
  d.positive_samples = 4;
  d.positive_deg = 10;
  d.near_fraction = 0.25;
  d.near_deg = 30;
  d.peer_fraction = 0.5;
  const Mat3 gt = RotX(0.5) * RotZ(2.0);
  const std::vector<Mat3> peers = {RotY(-1.2), RotZ(0.4)};
  Rng rng(7, "draw");
  const std::vector<Mat3> h = PairHypotheses(gt, 65, d, rng, peers);
  ASSERT_EQ(static_cast<int>(h.size()), d.Count(65, true));
  ASSERT_EQ(h.size(), 4u + 16u + 32u);
  for (int i = 0; i < 4; ++i) EXPECT_LT(GeodesicAngleDeg(h[i], gt), 10.0 + 1e-9) << i;
  for (int i = 4; i < 20; ++i) EXPECT_LE(GeodesicAngleDeg(h[i], gt), 30.0 + 1e-9) << i;
  for (int i = 20; i < 52; ++i)
    EXPECT_LE(std::min(GeodesicAngleDeg(h[i], peers[0]), GeodesicAngleDeg(h[i], peers[1])),
              30.0 + 1e-9)
        << i;

  Rng again(7, "draw");
  EXPECT_EQ(PairHypotheses(gt, 65, d, again, {}).size(), 20u);
  EXPECT_EQ(d.Count(65, false), 20);

  // The exact ground truth when no positives are sampled; never more than m.
  HypothesisDraw plain;
  Rng r2(7, "draw");
  EXPECT_EQ(PairHypotheses(gt, 8, plain, r2, peers), std::vector<Mat3>{gt});
  HypothesisDraw all;
  all.positive_samples = 3;
  all.near_fraction = 1.0;
  Rng r3(7, "draw");
  EXPECT_EQ(PairHypotheses(gt, 8, all, r3, {}).size(), 8u);
  EXPECT_EQ(all.Count(8, false), 8);
}

TEST(PairHypotheses, SharesOutOfRangeAreRefusedByName) {
  const auto message = [](HypothesisDraw d) {
    try {
      d.CheckShares();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  HypothesisDraw d;
  EXPECT_EQ(message(d), "accepted");
  d.near_fraction = 1.5;
  EXPECT_EQ(message(d), "near_fraction must be in [0, 1]");
  d.near_fraction = 0.6;
  d.peer_fraction = 0.6;
  EXPECT_EQ(message(d), "peer_fraction must be in [0, 1 - near_fraction]");
  d.peer_fraction = 0.2;
  d.near_deg = 0;
  EXPECT_EQ(message(d), "near_deg must be in (0, 180]");
}

}  // namespace
}  // namespace grop::learn
