// What a pair list holds, object by object: the quantities `grop pairs info` prints and the
// reports bin by. They read the list alone (no image is opened).
#pragma once

#include <map>
#include <string>

#include "grop/pair_list.h"

namespace grop {

// A pair's visible fraction: the smaller of its two views' "visib_fract" (BOP's fraction of the
// object's projected area that is not occluded, which the lmo lists record per view), or NaN
// when a view does not record it (renders: the object is always whole).
double PairVisibleFraction(const Pair& p);

// Medians over one object's pairs (or the whole list's). NaN where there is nothing to take
// the median of: median_visible_fraction when any of the pairs lacks it.
struct PairStats {
  int pairs = 0;
  double median_angle_deg = 0;  // the ground truth's rotation angle
  double median_box_px = 0;     // the cropped box's longer side (bbox: squared already), pixels
                                // of the source image, over both views of every pair
  double median_visible_fraction = 0;  // PairVisibleFraction
};

// By object name (sorted), and the whole list.
struct ListStats {
  std::map<std::string, PairStats> per_object;
  PairStats all;
};
ListStats StatsOf(const PairList& list);

}  // namespace grop
