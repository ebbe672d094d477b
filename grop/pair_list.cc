#include "grop/pair_list.h"

#include <algorithm>
#include <set>
#include <sstream>

#include "grop/error.h"
#include "grop/files.h"
#include "grop/sha256.h"

namespace grop {

namespace {

// Tolerances for consistency checks, chosen so that lists written by other tools with 6 decimals
// pass, while real mistakes (a transposed R_gt, degrees in radians) do not.
constexpr double kRotationTol = 1e-3;
constexpr double kGtTolDeg = 0.01;

Json ViewToJson(const PairView& v) {
  Json j = v.extra;
  j["image"] = v.image;
  j["K"] = JsonFromMat3(v.K);
  j["R"] = JsonFromMat3(v.R);
  j["bbox"] = {v.bbox.x, v.bbox.y, v.bbox.w, v.bbox.h};
  j["inplane_deg"] = v.inplane_deg;
  if (!v.depth.empty()) {  // only then: lists without depth keep their bytes and hashes
    j["depth"] = v.depth;
    j["depth_scale"] = v.depth_scale;
  }
  return j;
}

Json PairToJson(const Pair& p) {
  Json j = p.extra;
  j["id"] = p.id;
  j["object"] = p.object;
  j["reference"] = ViewToJson(p.reference);
  j["query"] = ViewToJson(p.query);
  j["R_gt"] = JsonFromMat3(p.R_gt);
  j["angle_deg"] = p.angle_deg;
  return j;
}

void CheckRotation(const JsonIn& in, const Mat3& r, const std::string& path) {
  std::string why;
  if (!IsRotation(r, kRotationTol, &why)) in.Fail(path, "not a rotation: " + why);
}

PairView ParseView(const JsonIn& in, const Json& j, const std::string& path) {
  in.Object(j, path);
  PairView v;
  v.image = in.String(in.Get(j, "image", path), path + ".image");
  if (v.image.empty()) in.Fail(path + ".image", "empty path");
  v.K = in.Mat3At(in.Get(j, "K", path), path + ".K");
  if (!(v.K(0, 0) > 0 && v.K(1, 1) > 0) || v.K(2, 0) != 0 || v.K(2, 1) != 0 || v.K(2, 2) != 1)
    in.Fail(path + ".K", "not an intrinsics matrix (need fx, fy > 0 and last row 0 0 1)");
  v.R = in.Mat3At(in.Get(j, "R", path), path + ".R");
  CheckRotation(in, v.R, path + ".R");
  const auto b = in.Numbers(in.Get(j, "bbox", path), 4, path + ".bbox");
  v.bbox = {b[0], b[1], b[2], b[3]};
  if (!(v.bbox.w > 0 && v.bbox.h > 0)) in.Fail(path + ".bbox", "width and height must be > 0");
  if (const Json* ip = in.Find(j, "inplane_deg", path))
    v.inplane_deg = in.Number(*ip, path + ".inplane_deg");
  const Json* depth = in.Find(j, "depth", path);
  const Json* depth_scale = in.Find(j, "depth_scale", path);
  if (depth) {
    v.depth = in.String(*depth, path + ".depth");
    if (v.depth.empty()) in.Fail(path + ".depth", "empty path");
    if (!depth_scale)
      in.Fail(path + ".depth_scale",
              "missing: a view naming a depth image must give its scale "
              "(millimetres per PNG step)");
    v.depth_scale = in.Number(*depth_scale, path + ".depth_scale");
    if (!(v.depth_scale >= kMinDepthScaleMm && v.depth_scale <= kMaxDepthScaleMm))
      in.Fail(path + ".depth_scale", "must be in [1e-06, 1000] millimetres per PNG step");
  } else if (depth_scale) {
    in.Fail(path + ".depth_scale", "given without a depth image (\"depth\")");
  }
  for (auto it = j.begin(); it != j.end(); ++it) {
    static const std::set<std::string> known = {"image",       "K",     "R",          "bbox",
                                                "inplane_deg", "depth", "depth_scale"};
    if (!known.count(it.key())) v.extra[it.key()] = it.value();
  }
  return v;
}

Pair ParsePair(const JsonIn& in, const Json& j, const std::string& path) {
  in.Object(j, path);
  Pair p;
  p.id = in.String(in.Get(j, "id", path), path + ".id");
  if (p.id.empty()) in.Fail(path + ".id", "empty id");
  if (p.id.find_first_of(",\"\n\r") != std::string::npos)
    in.Fail(path + ".id", "an id may not contain commas, quotes or line breaks");
  p.object = in.String(in.Get(j, "object", path), path + ".object");
  p.reference = ParseView(in, in.Get(j, "reference", path), path + ".reference");
  p.query = ParseView(in, in.Get(j, "query", path), path + ".query");
  p.R_gt = in.Mat3At(in.Get(j, "R_gt", path), path + ".R_gt");
  CheckRotation(in, p.R_gt, path + ".R_gt");
  p.angle_deg = in.Number(in.Get(j, "angle_deg", path), path + ".angle_deg");
  const Mat3 expected = p.query.R * p.reference.R.transpose();
  const double off = GeodesicAngleDeg(expected, p.R_gt);
  if (off > kGtTolDeg) {
    std::ostringstream s;
    s << "does not equal query.R * reference.R^T (off by " << off << " deg)";
    in.Fail(path + ".R_gt", s.str());
  }
  const double angle = DegFromRad(RotationAngle(p.R_gt));
  if (std::abs(angle - p.angle_deg) > kGtTolDeg) {
    std::ostringstream s;
    s << p.angle_deg << " is not the angle of R_gt (" << angle << " deg)";
    in.Fail(path + ".angle_deg", s.str());
  }
  for (auto it = j.begin(); it != j.end(); ++it) {
    static const std::set<std::string> known = {"id",    "object", "reference",
                                                "query", "R_gt",   "angle_deg"};
    if (!known.count(it.key())) p.extra[it.key()] = it.value();
  }
  return p;
}

}  // namespace

const char* AveragingName(Averaging a) {
  return a == Averaging::kPerObject ? "per-object" : "pooled";
}

int PairList::IndexOf(const std::string& id) const {
  if (!indexed_) Reindex();
  auto it = index_.find(id);
  return it == index_.end() ? -1 : it->second;
}

void PairList::Reindex() const {
  index_.clear();
  index_.reserve(pairs.size());
  for (size_t i = 0; i < pairs.size(); ++i) index_.emplace(pairs[i].id, static_cast<int>(i));
  indexed_ = true;
}

std::vector<std::string> PairList::Objects() const {
  std::set<std::string> s;
  for (const auto& p : pairs) s.insert(p.object);
  return {s.begin(), s.end()};
}

void FinalizePair(Pair& p) {
  p.R_gt = p.query.R * p.reference.R.transpose();
  p.angle_deg = DegFromRad(RotationAngle(p.R_gt));
}

Json PairsToJson(const std::vector<Pair>& pairs) {
  Json a = Json::array();
  for (const auto& p : pairs) a.push_back(PairToJson(p));
  return a;
}

std::string CanonicalPairsSha256(const Json& pairs_array) {
  return Sha256Hex(CanonicalJson(pairs_array));
}

PairList ParsePairList(std::string_view text, const std::string& file,
                       const PairListReadOptions& options) {
  JsonIn in(file);
  const Json doc = in.Parse(text);
  in.Object(doc, "");
  PairList list;
  const std::string format = in.String(in.Get(doc, "format", ""), "format");
  if (format != kPairsFormat)
    in.Fail("format", "expected " + Quoted(std::string(kPairsFormat)) + ", got " + Quoted(format));
  const int64_t version = in.Integer(in.Get(doc, "version", ""), "version");
  if (version != kPairsVersion)
    in.Fail("version", "unsupported version " + std::to_string(version) +
                           " (this GROP reads version " + std::to_string(kPairsVersion) + ")");
  list.name = in.String(in.Get(doc, "name", ""), "name");
  list.dataset = in.Object(in.Get(doc, "dataset", ""), "dataset");
  in.String(in.Get(list.dataset, "kind", "dataset"), "dataset.kind");
  in.String(in.Get(list.dataset, "root", "dataset"), "dataset.root");
  list.protocol = in.Object(in.Get(doc, "protocol", ""), "protocol");
  const std::string averaging = in.String(in.Get(doc, "averaging", ""), "averaging");
  if (averaging == "per-object")
    list.averaging = Averaging::kPerObject;
  else if (averaging == "pooled")
    list.averaging = Averaging::kPooled;
  else
    in.Fail("averaging", "expected \"per-object\" or \"pooled\", got " + Quoted(averaging));

  const Json& pairs = in.Array(in.Get(doc, "pairs", ""), "pairs");
  list.pairs.reserve(pairs.size());
  std::unordered_map<std::string, size_t> seen;
  for (size_t i = 0; i < pairs.size(); ++i) {
    const std::string path = "pairs[" + std::to_string(i) + "]";
    list.pairs.push_back(ParsePair(in, pairs[i], path));
    auto [it, fresh] = seen.emplace(list.pairs.back().id, i);
    if (!fresh)
      in.Fail(path + ".id", "duplicate id " + Quoted(it->first) + " (also pairs[" +
                                std::to_string(it->second) + "])");
  }

  const std::string computed = CanonicalPairsSha256(pairs);
  list.sha256 = computed;
  if (options.verify_seal) {
    const int64_t count = in.Integer(in.Get(doc, "count", ""), "count");
    if (count != static_cast<int64_t>(pairs.size()))
      in.Fail("count", std::to_string(count) + " but the list holds " +
                           std::to_string(pairs.size()) + " pairs");
    const std::string stored = in.String(in.Get(doc, "sha256", ""), "sha256");
    if (stored != computed)
      in.Fail("sha256", "stored hash " + stored + " does not match the pairs (computed " +
                            computed + "); the list was edited: re-seal it with `grop pairs seal`");
  }
  for (auto it = doc.begin(); it != doc.end(); ++it) {
    static const std::set<std::string> known = {"format",  "version",  "name",
                                                "dataset", "protocol", "averaging",
                                                "count",   "sha256",   "pairs"};
    if (!known.count(it.key())) list.extra[it.key()] = it.value();
  }
  list.Reindex();
  return list;
}

PairList ReadPairList(const std::filesystem::path& path, const PairListReadOptions& options) {
  PairList list = ParsePairList(ReadFile(path), path.string(), options);
  list.source = path;
  return list;
}

std::string SerializePairList(PairList& list) {
  const Json pairs = PairsToJson(list.pairs);
  list.sha256 = CanonicalPairsSha256(pairs);
  // Header in a fixed, readable order; nlohmann::json sorts keys within nested objects.
  std::ostringstream s;
  auto field = [&](const char* key, const Json& v, bool last = false) {
    s << "  " << Json(key).dump() << ": " << v.dump() << (last ? "\n" : ",\n");
  };
  s << "{\n";
  field("format", kPairsFormat);
  field("version", kPairsVersion);
  field("name", list.name);
  field("dataset", list.dataset);
  field("protocol", list.protocol);
  field("averaging", AveragingName(list.averaging));
  for (auto it = list.extra.begin(); it != list.extra.end(); ++it) field(it.key().c_str(), *it);
  field("count", pairs.size());
  field("sha256", list.sha256);
  s << "  \"pairs\": [";
  for (size_t i = 0; i < pairs.size(); ++i) s << (i ? ",\n    " : "\n    ") << pairs[i].dump();
  s << (pairs.empty() ? "]\n" : "\n  ]\n") << "}\n";
  return s.str();
}

void WritePairList(const std::filesystem::path& path, PairList& list) {
  WriteFileAtomic(path, SerializePairList(list));
}

}  // namespace grop
