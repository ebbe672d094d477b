// Pair lists: the benchmark itself (DESIGN.md, "Contracts"). Format `grop-pairs`, version 1.
//
// One JSON object:
//   format "grop-pairs", version 1, name, dataset {kind, root, ...}, protocol {...every parameter},
//   averaging "per-object" | "pooled", count, sha256, pairs [...]
// Each pair: id (unique string), object, reference and query views, R_gt, angle_deg.
// Each view: image (path relative to the dataset root), K (9 numbers, row-major, centre pixel
//   convention of crop.h), R (object-to-camera, OpenCV axes, after any in-plane rotation), bbox
//   [x, y, w, h] (edge coordinates, the box that is cropped as it is: squared and jittered
//   already), inplane_deg (in-plane rotation applied to that image, degrees: the image was turned
//   about its centre so that camera-frame points moved by RotZ(inplane), i.e. from +x towards +y,
//   which is clockwise on screen with y down; R includes it).
// Optional depth (docs/depth.md): `depth` (a 16-bit single-channel PNG of the view's image size,
//   relative to the dataset root) with `depth_scale` (BOP's convention: millimetres per PNG step,
//   so camera z in mm = value * depth_scale; 0 = no surface). Both or neither; a list without
//   them reads, writes and hashes exactly as before. The header's `protocol.depth` says where the
//   depth came from (`renderer`, `sensor`, `model`), so that a reader knows whose depth it is.
// R_gt = R_query * R_reference^T ("query from reference"); angle_deg = its rotation angle.
// Unknown fields of a pair or view are kept as they are (`extra`): loaders use them (mask paths,
// backgrounds) and round trips preserve them.
//
// The hash: SHA-256 of CanonicalJson(pairs) (json_fields.h): keys sorted, no whitespace, every
// number as a double in Python's repr() form. In Python:
//   json.dumps(pairs_with_every_number_as_float, sort_keys=True, separators=(",", ":"),
//              ensure_ascii=False)
// (examples/foreign_list.py does this). `grop pairs seal` is the reference implementation.
#pragma once

#include <filesystem>
#include <string>
#include <unordered_map>
#include <vector>

#include "grop/crop.h"
#include "grop/json_fields.h"
#include "grop/rotation.h"

namespace grop {

inline constexpr const char* kPairsFormat = "grop-pairs";
inline constexpr int kPairsVersion = 1;
// The depth scales a view may give, millimetres per PNG step (BOP ships 1, 0.1 and 0.05).
inline constexpr double kMinDepthScaleMm = 1e-6;
inline constexpr double kMaxDepthScaleMm = 1e3;

struct PairView {
  std::string image;
  Mat3 K = Mat3::Identity();
  Mat3 R = Mat3::Identity();  // R_cam_from_obj
  Box bbox;
  double inplane_deg = 0.0;
  std::string depth;         // depth PNG relative to the dataset root, "" = none
  double depth_scale = 0.0;  // millimetres per depth PNG step (> 0 when `depth` is set)
  Json extra = Json::object();
};

struct Pair {
  std::string id;
  std::string object;
  PairView reference, query;
  Mat3 R_gt = Mat3::Identity();  // R_query * R_reference^T
  double angle_deg = 0.0;
  Json extra = Json::object();
};

enum class Averaging { kPerObject, kPooled };
const char* AveragingName(Averaging a);

struct PairList {
  std::string name;
  Json dataset = Json::object();   // at least {kind, root}
  Json protocol = Json::object();  // every parameter that made the list
  Averaging averaging = Averaging::kPooled;
  std::vector<Pair> pairs;
  std::string sha256;            // of the pairs, as stored in / computed for the file
  Json extra = Json::object();   // unknown header fields, kept
  std::filesystem::path source;  // the file it was read from, if any

  // Index of a pair by id, or -1. Built lazily; call Reindex() after editing `pairs`.
  int IndexOf(const std::string& id) const;
  void Reindex() const;
  // Object names in sorted order.
  std::vector<std::string> Objects() const;

 private:
  mutable std::unordered_map<std::string, int> index_;
  mutable bool indexed_ = false;
};

// Builds a pair's derived fields from its views: R_gt and angle_deg.
void FinalizePair(Pair& p);

Json PairsToJson(const std::vector<Pair>& pairs);
// Canonical SHA-256 of a `pairs` JSON array (see the header comment).
std::string CanonicalPairsSha256(const Json& pairs_array);

struct PairListReadOptions {
  // false for `grop pairs seal`: count and sha256 may be missing or stale (they are recomputed).
  bool verify_seal = true;
};

// Parses and validates; every problem throws FormatError naming the file and the field.
// With verify_seal, a stored sha256 or count that does not match the pairs is refused, with both
// hashes in the message.
PairList ParsePairList(std::string_view text, const std::string& file,
                       const PairListReadOptions& options = {});
PairList ReadPairList(const std::filesystem::path& path, const PairListReadOptions& options = {});

// Serialises with count and sha256 filled in (and updates list.sha256). Header fields one per
// line, one pair per line: readable, diff-friendly, byte-identical for the same content.
std::string SerializePairList(PairList& list);
void WritePairList(const std::filesystem::path& path, PairList& list);  // atomic

}  // namespace grop
