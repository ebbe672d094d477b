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

namespace {

// The three parts of a pair's drawn hypotheses among m, before the cap at m.
struct Parts {
  int first, near, peer;
};

Parts PartsOf(const HypothesisDraw& d, int m, bool has_peers) {
  return {d.positive_samples > 0 ? std::min(d.positive_samples, m) : 1,
          static_cast<int>(std::lround(d.near_fraction * (m - 1))),
          has_peers ? static_cast<int>(std::lround(d.peer_fraction * (m - 1))) : 0};
}

}  // namespace

int HypothesisDraw::Count(int m, bool has_peers) const {
  const Parts p = PartsOf(*this, m, has_peers);
  return std::min(m, p.first + p.near + p.peer);
}

std::vector<Mat3> BatchPeers(const std::vector<Mat3>& gts, size_t i, const HypothesisDraw& draw) {
  std::vector<Mat3> peers;
  if (draw.peer_fraction > 0)
    for (size_t j = 0; j < gts.size(); ++j)
      if (j != i) peers.push_back(gts[j]);
  return peers;
}

std::vector<Mat3> PairHypotheses(const Mat3& gt, int m, const HypothesisDraw& draw, Rng& rng,
                                 const std::vector<Mat3>& peers) {
  const Parts parts = PartsOf(draw, m, !peers.empty());
  const int total = draw.Count(m, !peers.empty());
  std::vector<Mat3> h;
  h.reserve(parts.first + parts.near);
  if (draw.positive_samples > 0) {
    const std::vector<Mat3> p = RotationsNear(gt, parts.first, draw.positive_deg, rng);
    h.insert(h.end(), p.begin(), p.end());
  } else {
    h.push_back(gt);
  }
  if (parts.near > 0) {
    const std::vector<Mat3> n = RotationsNear(gt, parts.near, draw.near_deg, rng);
    h.insert(h.end(), n.begin(), n.end());
  }
  while (static_cast<int>(h.size()) < total) {
    const Mat3& p = peers[rng.Below(peers.size())];
    h.push_back(RotationsNear(p, 1, draw.near_deg, rng).front());
  }
  // The positives and near ones alone can exceed m (near_fraction 1 after k > 1 positives): cut
  // to m (ours' earlier copy of this draw returned them all, and its loss failed on the shape).
  if (static_cast<int>(h.size()) > m) h.resize(m);
  return h;
}

}  // namespace grop::learn
