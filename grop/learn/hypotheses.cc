#include "grop/learn/hypotheses.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace grop::learn {

void HypothesisDraw::CheckShares() const {
  if (!(near_fraction >= 0 && near_fraction <= 1))
    throw std::invalid_argument("near_fraction must be in [0, 1]");
  if (!(peer_fraction >= 0 && peer_fraction <= 1 && near_fraction + peer_fraction <= 1))
    throw std::invalid_argument("peer_fraction must be in [0, 1 - near_fraction]");
  if (!(near_deg > 0 && near_deg <= 180))
    throw std::invalid_argument("near_deg must be in (0, 180]");
}

int HypothesisDraw::Count(int m, bool has_peers) const {
  const int first = positive_samples > 0 ? std::min(positive_samples, m) : 1;
  const int near = static_cast<int>(std::lround(near_fraction * (m - 1)));
  const int peer = has_peers ? static_cast<int>(std::lround(peer_fraction * (m - 1))) : 0;
  return std::min(m, first + near + peer);
}

std::vector<Mat3> PairHypotheses(const Mat3& gt, int m, const HypothesisDraw& draw, Rng& rng,
                                 const std::vector<Mat3>& peers) {
  const int total = draw.Count(m, !peers.empty());
  std::vector<Mat3> h;
  h.reserve(total);
  if (draw.positive_samples > 0) {
    const std::vector<Mat3> p =
        RotationsNear(gt, std::min(draw.positive_samples, m), draw.positive_deg, rng);
    h.insert(h.end(), p.begin(), p.end());
  } else {
    h.push_back(gt);
  }
  const int near = static_cast<int>(std::lround(draw.near_fraction * (m - 1)));
  if (near > 0) {
    const std::vector<Mat3> n = RotationsNear(gt, near, draw.near_deg, rng);
    h.insert(h.end(), n.begin(), n.end());
  }
  while (static_cast<int>(h.size()) < total) {
    const Mat3& p = peers[rng.Below(peers.size())];
    h.push_back(RotationsNear(p, 1, draw.near_deg, rng).front());
  }
  // near alone can exceed m (near_fraction 1 after k positives): as before, at most m.
  if (static_cast<int>(h.size()) > m) h.resize(m);
  return h;
}

}  // namespace grop::learn
