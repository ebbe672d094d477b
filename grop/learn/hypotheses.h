// The training hypotheses of one pair beyond plain uniform draws: sampled positives, negatives
// near the ground truth and negatives near the batch's other ground truths. Shared by the
// objectives that score rotations against each other, `ours` (methods/ours/method.h) and
// `relpose` (baselines/learned/relpose.h), so that both take the same shortcuts away
// (docs/experiments.md, "Making the learned methods learn"): with uniform negatives alone a
// ground truth drawn from a narrow family (view pairs under 90 degrees, in-plane turns of self
// pairs) is told apart from its negatives by the rotation alone, and the images need not be read.
// No tensors here: rotations are grop::Mat3 (query from reference, as everywhere).
#pragma once

#include <vector>

#include "grop/random.h"
#include "grop/rotation.h"

namespace grop::learn {

struct HypothesisDraw {
  // 0: the exact ground truth is the one positive; k > 0: k rotations within positive_deg of it
  // (RotationsNear) in its place.
  int positive_samples = 0;
  double positive_deg = 15.0;
  // Shares of the m - 1 hypotheses after the ground truth: within near_deg of the ground truth,
  // and each within near_deg of a random one of the batch's other ground truths.
  double near_fraction = 0.0;
  double near_deg = 45.0;
  double peer_fraction = 0.0;

  // The fractions in [0, 1] with near + peer <= 1, near_deg in (0, 180]; std::invalid_argument
  // naming the key otherwise (positive_samples and positive_deg are checked by their owners,
  // whose bounds differ).
  void CheckShares() const;
  // How many hypotheses PairHypotheses returns for a pair among m (with or without peers).
  int Count(int m, bool has_peers) const;
};

// The peers PairHypotheses draws near for pair i of a batch whose ground truths are `gts`: the
// others, or none when peer_fraction is 0.
std::vector<Mat3> BatchPeers(const std::vector<Mat3>& gts, size_t i, const HypothesisDraw& draw);

// The drawn part of one pair's m training hypotheses, in this order and from rng: the ground truth
// (or positive_samples rotations within positive_deg of it), round(near_fraction * (m - 1))
// within near_deg of it, then round(peer_fraction * (m - 1)) each within near_deg of a random one
// of `peers` (none when empty). draw.Count(m, !peers.empty()) rotations, at most m; the caller
// fills the rest with uniform draws.
std::vector<Mat3> PairHypotheses(const Mat3& gt, int m, const HypothesisDraw& draw, Rng& rng,
                                 const std::vector<Mat3>& peers);

}  // namespace grop::learn
