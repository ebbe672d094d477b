#include "grop/pair_stats.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "grop/eval.h"  // Median

namespace grop {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Values {
  std::vector<double> angle, box, visib;
  void Add(const Pair& p) {
    angle.push_back(p.angle_deg);
    for (const PairView* view : {&p.reference, &p.query})
      box.push_back(std::max(view->bbox.w, view->bbox.h));
    visib.push_back(PairVisibleFraction(p));
  }
  PairStats Stats() const {
    return {.pairs = static_cast<int>(angle.size()),
            .median_angle_deg = Median(angle),
            .median_box_px = Median(box),
            .median_visible_fraction = Median(visib)};
  }
};

}  // namespace

double PairVisibleFraction(const Pair& p) {
  double v = 1.0;
  for (const PairView* view : {&p.reference, &p.query}) {
    const auto it = view->extra.find("visib_fract");
    if (it == view->extra.end() || !it->is_number()) return kNaN;
    v = std::min(v, it->get<double>());
  }
  return v;
}

ListStats StatsOf(const PairList& list) {
  std::map<std::string, Values> per_object;
  Values all;
  for (const Pair& p : list.pairs) {
    per_object[p.object].Add(p);
    all.Add(p);
  }
  ListStats s;
  for (const auto& [name, v] : per_object) s.per_object[name] = v.Stats();
  s.all = all.Stats();
  return s;
}

}  // namespace grop
