#include "pairs/protocols.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "grop/error.h"
#include "grop/random.h"
#include "grop/view_loader.h"

namespace grop::pairs {

namespace fs = std::filesystem;

namespace {

std::string LevelTag(double level) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", level);
  return b;
}

Json BoxJson(const Box& b) {
  return {b.x, b.y, b.w, b.h};
}

std::string ObjectList(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

// The visibility mask of a view (non-zero = object), from its mask file or the image's alpha.
cv::Mat LoadMask(const fs::path& root, const DatasetView& v) {
  if (!v.mask.empty()) {
    cv::Mat m = cv::imread((root / v.mask).string(), cv::IMREAD_GRAYSCALE);
    if (m.empty()) throw IoError((root / v.mask).string() + ": missing or unreadable mask");
    return m;
  }
  cv::Mat img = cv::imread((root / v.image).string(), cv::IMREAD_UNCHANGED);
  if (img.empty()) throw IoError((root / v.image).string() + ": missing or unreadable image");
  if (img.channels() != 4)
    throw FormatError((root / v.image).string(), "",
                      "has no alpha channel and the view has no mask file: cannot find the box");
  cv::Mat a;
  cv::extractChannel(img, a, 3);
  if (a.depth() != CV_8U) a.convertTo(a, CV_8U, 1.0 / 257.0);
  return a;
}

std::vector<std::string> ImagesUnder(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    if (ext == ".jpg" || ext == ".jpeg" || ext == ".png") out.push_back(e.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

std::vector<std::pair<size_t, size_t>> PairsBelowAngle(const std::vector<Mat3>& rotations,
                                                       double max_angle_deg, bool self_pairs) {
  const double max_rad = RadFromDeg(max_angle_deg);
  std::vector<std::pair<size_t, size_t>> out;
  for (size_t i = 0; i < rotations.size(); ++i)
    for (size_t j = 0; j < rotations.size(); ++j)
      if ((self_pairs || i != j) && GeodesicAngle(rotations[i], rotations[j]) < max_rad)
        out.emplace_back(i, j);
  return out;
}

std::vector<size_t> DrawIndices(size_t n, size_t k, Rng& rng) {
  std::vector<size_t> idx(n);
  for (size_t i = 0; i < n; ++i) idx[i] = i;
  for (size_t i = 0; i < k; ++i) std::swap(idx[i], idx[i + rng.Below(n - i)]);
  idx.resize(k);
  std::sort(idx.begin(), idx.end());
  return idx;
}

PairView MakePairView(const DatasetView& v, const Box& object_box) {
  PairView out;
  out.image = v.image;
  out.K = v.K;
  out.R = v.R;
  out.bbox = SquareBox(object_box, v.width, v.height);
  out.extra["image_size"] = {v.width, v.height};
  out.extra["object_bbox"] = BoxJson(object_box);
  out.extra["t"] = {v.t.x(), v.t.y(), v.t.z()};
  if (!v.mask.empty()) out.extra["mask"] = v.mask;
  return out;
}

void JitterPair(Pair& p, double level, uint64_t seed) {
  if (level <= 0) return;
  for (auto [view, role] : {std::pair{&p.reference, "reference"}, std::pair{&p.query, "query"}}) {
    const auto& size = view->extra.at("image_size");
    Rng rng(seed, "jitter/" + p.id + "/" + role);
    view->bbox = JitterBox(view->bbox, level, size.at(0).get<int>(), size.at(1).get<int>(), rng);
  }
}

std::vector<std::string> LinemodObjects(const std::string& protocol, const std::string& split) {
  if (split == "train") {
    if (protocol == "lmo") return {"ape", "can", "eggbox", "glue", "holepuncher"};
    return {"ape", "can", "eggbox", "glue", "holepuncher", "iron", "lamp", "phone"};
  }
  if (protocol == "lmo") return {"cat", "driller", "duck"};
  return {"cat", "benchvise", "camera", "driller", "duck"};
}

PairList MakeLinemodPairs(const Dataset& d, const LinemodOptions& o) {
  if (o.split != "test" && o.split != "train")
    throw UsageError("--split must be test or train, got " + Quoted(o.split));
  const std::vector<std::string> objects =
      o.objects.empty() ? LinemodObjects(o.protocol, o.split) : o.objects;
  PairList list;
  list.name = o.name.empty() ? o.protocol + "-" + o.split : o.name;
  list.dataset = {{"kind", d.kind}, {"root", d.root.string()}, {"source", d.info}};
  list.averaging = Averaging::kPerObject;
  list.protocol = {{"name", o.protocol},
                   {"split", o.split},
                   {"objects", objects},
                   {"seed", o.seed},
                   {"max_angle_deg", o.max_angle_deg},
                   {"angle_for_selection", "in-plane-free (ZXZ first angle removed)"},
                   {"self_pairs", false},
                   {"pairs_per_object", o.pairs_per_object},
                   {"min_visib_px", o.min_visib_px},
                   {"box", "bbox_visib, squared about its centre, clipped"},
                   {"jitter", o.jitter},
                   {"crop_size", o.crop_size}};
  for (const auto& object : objects) {
    if (std::find(d.objects.begin(), d.objects.end(), object) == d.objects.end())
      throw UsageError(d.root.string() + ": object \"" + object +
                       "\" is not in the dataset (it has: " + ObjectList(d.objects) + ")");
    std::vector<const DatasetView*> views;
    for (const auto& v : d.views)
      if (v.object == object && v.bbox && v.px_count_visib >= o.min_visib_px) views.push_back(&v);
    std::vector<Mat3> free;
    for (const auto* v : views) free.push_back(RemoveInplaneRotation(v->R));
    const auto cand = PairsBelowAngle(free, o.max_angle_deg, /*self_pairs=*/false);
    if (static_cast<int>(cand.size()) < o.pairs_per_object)
      throw UsageError(
          d.root.string() + ": object " + Quoted(object) + " has only " +
          std::to_string(cand.size()) + " candidate pairs (" + std::to_string(views.size()) +
          " usable views) but " + std::to_string(o.pairs_per_object) +
          " were asked for; use --pairs-per-object " + std::to_string(cand.size()) + " or fewer");
    Rng rng(o.seed, o.protocol + "/draw/" + object);
    for (size_t k : DrawIndices(cand.size(), o.pairs_per_object, rng)) {
      const DatasetView& r = *views[cand[k].first];
      const DatasetView& q = *views[cand[k].second];
      Pair p;
      p.id = object + ":" + r.key + ":" + q.key;
      p.object = object;
      p.reference = MakePairView(r, *r.bbox);
      p.query = MakePairView(q, *q.bbox);
      p.reference.extra["visib_fract"] = r.visib_fract;
      p.query.extra["visib_fract"] = q.visib_fract;
      FinalizePair(p);
      JitterPair(p, o.jitter, o.seed);
      list.pairs.push_back(std::move(p));
    }
  }
  list.Reindex();
  return list;
}

PairList MakeObjaversePairs(const Dataset& d, const ObjaverseOptions& o) {
  if (o.split != "test" && o.split != "train")
    throw UsageError("--split must be test or train, got " + Quoted(o.split));
  std::vector<std::string> objects;
  const int n = static_cast<int>(d.objects.size());
  if (o.test_objects < 0) {
    objects = d.objects;
  } else {
    if (n < o.test_objects || (o.split == "train" && n == o.test_objects))
      throw UsageError(d.root.string() + ": has " + std::to_string(n) +
                       " object folders; the last --test-objects " +
                       std::to_string(o.test_objects) + " are the test objects, leaving " +
                       (n < o.test_objects ? "too few" : "none for training"));
    if (o.split == "test")
      objects.assign(d.objects.end() - o.test_objects, d.objects.end());
    else
      objects.assign(d.objects.begin(), d.objects.end() - o.test_objects);
  }
  const bool inplane = o.inplane && o.split == "test";
  std::vector<std::string> backgrounds;
  if (!o.backgrounds.empty()) {
    if (!fs::is_directory(o.backgrounds))
      throw UsageError("--backgrounds: no such folder: " + o.backgrounds);
    backgrounds = ImagesUnder(o.backgrounds);
    if (backgrounds.empty()) throw UsageError("--backgrounds: no images in " + o.backgrounds);
  }

  PairList list;
  list.name = o.name.empty() ? o.protocol + "-" + o.split : o.name;
  list.dataset = {{"kind", d.kind}, {"root", d.root.string()}};
  list.averaging = Averaging::kPooled;
  list.protocol = {{"name", o.protocol},
                   {"split", o.split},
                   {"test_objects", o.test_objects},
                   {"objects", objects.size()},
                   {"seed", o.seed},
                   {"max_angle_deg", o.max_angle_deg},
                   {"angle_for_selection", "full rotations"},
                   {"self_pairs", true},
                   {"inplane_query_deg", inplane ? Json({-180, 180}) : Json(nullptr)},
                   {"backgrounds", o.backgrounds.empty() ? Json(nullptr) : Json(o.backgrounds)},
                   {"background_count", backgrounds.size()},
                   {"max_pairs", o.max_pairs},
                   {"box", "from the mask (after in-plane rotation), squared, clipped"},
                   {"jitter", o.jitter},
                   {"crop_size", o.crop_size}};
  // Only when set, so that the lists made without it keep their bytes.
  if (o.self_pairs_only) list.protocol["self_pairs_only"] = true;
  int skipped_empty = 0;
  for (const auto& object : objects) {
    std::vector<const DatasetView*> views;
    for (const auto& v : d.views)
      if (v.object == object) views.push_back(&v);
    std::vector<cv::Mat> masks;
    for (const auto* v : views) masks.push_back(LoadMask(d.root, *v));
    std::vector<Mat3> rotations;
    for (const auto* v : views) rotations.push_back(v->R);
    for (const auto& [i, j] : PairsBelowAngle(rotations, o.max_angle_deg, /*self_pairs=*/true)) {
      if (o.self_pairs_only && j != i) continue;
      const DatasetView &r = *views[i], &q = *views[j];
      const std::string id = object + ":" + r.key + ":" + q.key;
      double theta = 0;
      if (inplane) {
        if (std::abs(q.K(0, 0) - q.K(1, 1)) > 1e-9 * q.K(0, 0) || q.K(0, 1) != 0)
          throw FormatError(d.root.string(), q.image,
                            "in-plane rotation needs fx = fy and no skew");
        Rng rng(o.seed, "inplane/" + id);
        theta = rng.Uniform(-180.0, 180.0);
      }
      const auto rbox = MaskBoundingBox(masks[i]);
      const cv::Mat qmask =
          theta == 0 ? masks[j] : RotateInplane(masks[j], q.K, theta, cv::INTER_NEAREST);
      const auto qbox = MaskBoundingBox(qmask);
      if (!rbox || !qbox) {
        ++skipped_empty;
        continue;
      }
      Pair p;
      p.id = id;
      p.object = object;
      p.reference = MakePairView(r, *rbox);
      p.query = MakePairView(q, *qbox);
      p.query.inplane_deg = theta;
      p.query.R = RotZ(RadFromDeg(theta)) * q.R;
      if (!backgrounds.empty()) {
        for (auto [view, role] :
             {std::pair{&p.reference, "reference"}, std::pair{&p.query, "query"}}) {
          Rng rng(o.seed, "background/" + id + "/" + role);
          const fs::path bg = backgrounds[rng.Below(backgrounds.size())];
          view->extra["background"] = {
              {"image", fs::absolute(bg).lexically_relative(fs::absolute(d.root)).string()}};
        }
      }
      FinalizePair(p);
      list.pairs.push_back(std::move(p));
    }
  }
  list.protocol["skipped_empty_mask"] = skipped_empty;
  if (o.max_pairs > 0) {
    if (static_cast<size_t>(o.max_pairs) > list.pairs.size())
      throw UsageError(d.root.string() + ": " + std::to_string(o.max_pairs) +
                       " pairs were asked for but only " + std::to_string(list.pairs.size()) +
                       " exist");
    Rng rng(o.seed, o.protocol + "/draw/" + o.split);
    std::vector<Pair> drawn;
    for (size_t k : DrawIndices(list.pairs.size(), o.max_pairs, rng))
      drawn.push_back(list.pairs[k]);
    list.pairs = std::move(drawn);
  }
  for (auto& p : list.pairs) JitterPair(p, o.jitter, o.seed);
  list.Reindex();
  return list;
}

PairList JitterVariant(const PairList& base, double level) {
  if (base.protocol.value("jitter", 0.0) != 0.0)
    throw UsageError("list \"" + base.name +
                     "\" is already jittered; derive variants from the "
                     "un-jittered list");
  PairList out = base;
  const uint64_t seed = base.protocol.value("seed", kDefaultSeed);
  out.name = base.name + "-jitter" + LevelTag(level);
  out.protocol["jitter"] = level;
  for (auto& p : out.pairs) {
    if (!p.reference.extra.contains("image_size") || !p.query.extra.contains("image_size"))
      throw FormatError(base.source.string(), "pairs[].*.image_size",
                        "missing: the list was not made by grop make-pairs, cannot jitter");
    JitterPair(p, level, seed);
  }
  out.Reindex();
  return out;
}

PairList SubsetPerObject(const PairList& base, int per_object, uint64_t seed,
                         const std::string& name) {
  std::map<std::string, std::vector<size_t>> by_object;
  for (size_t i = 0; i < base.pairs.size(); ++i) by_object[base.pairs[i].object].push_back(i);
  std::vector<size_t> keep;
  for (const auto& [object, idx] : by_object) {
    Rng rng(seed, "subset/" + object);
    const size_t k = std::min<size_t>(per_object, idx.size());
    for (size_t j : DrawIndices(idx.size(), k, rng)) keep.push_back(idx[j]);
  }
  std::sort(keep.begin(), keep.end());
  PairList out = base;
  out.name = name;
  out.pairs.clear();
  for (size_t i : keep) out.pairs.push_back(base.pairs[i]);
  out.protocol["subset"] = {{"of", base.name},
                            {"of_sha256", CanonicalPairsSha256(PairsToJson(base.pairs))},
                            {"per_object", per_object},
                            {"seed", seed}};
  out.Reindex();
  return out;
}

}  // namespace grop::pairs
