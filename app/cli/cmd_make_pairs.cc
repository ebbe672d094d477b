// grop make-pairs: draws a benchmark's pair list from a dataset by a published protocol.
#include <iostream>
#include <memory>
#include <sstream>

#include "app/cli/commands.h"
#include "grop/datasets.h"
#include "grop/error.h"
#include "grop/pair_list.h"
#include "pairs/capture.h"
#include "pairs/depth.h"
#include "pairs/protocols.h"
#include "pairs/synth.h"

namespace grop::cli {

namespace fs = std::filesystem;

namespace {

struct MakePairsArgs {
  std::string protocol = "synth";
  std::string root, out, split = "test", name, backgrounds;
  uint64_t seed = pairs::kDefaultSeed;
  double max_angle = 90.0, jitter = 0.0;
  std::string jitter_levels;
  int pairs_per_object = 1000, min_visib_px = 25, test_objects = 128, max_pairs = 0;
  std::vector<std::string> objects;
  std::vector<int> scenes;
  bool no_inplane = false, self_pairs_only = false;
  // GROP-Synth
  std::string cache = "data/grop-synth";
  int synth_objects = 0;  // 0: 128 test objects, 512 training objects
  int views = 12, size = 256, threads = 0;
  bool cache_given = false;  // --cache was on the command line (capture: default ROOT/grop)
  // Captures (pairs/capture.h)
  std::string model;
  std::vector<double> region_center, region_box;
  double region_radius = 0, min_inside = 0.5;
  bool no_masks = false;
  // Depth (docs/depth.md): "" none, "dataset" the dataset's own, "model" rendered models (BOP).
  std::string depth, depth_dir;
  double depth_scale = 0.1;  // --depth model: millimetres per PNG step
};

constexpr const char* kDefaultLists = "pairs/lists";
constexpr double kDefaultLevels[] = {0.05, 0.1, 0.15, 0.2, 0.25, 0.3};
constexpr int kMiniPerObject = 4;
// The published sanity list: every test view paired with itself, the query turned in-plane.
constexpr const char* kSanityName = "grop-synth-inplane";

std::vector<double> ParseLevels(const std::string& s) {
  std::vector<double> out;
  std::stringstream ss(s);
  for (std::string tok; std::getline(ss, tok, ',');) {
    try {
      size_t used = 0;
      const double v = std::stod(tok, &used);
      if (used != tok.size() || v < 0 || v > 1) throw std::invalid_argument(tok);
      out.push_back(v);
    } catch (const std::exception&) {
      throw UsageError("--jitter-levels: " + Quoted(tok) + " is not a level in [0, 1]");
    }
  }
  if (out.empty()) throw UsageError("--jitter-levels: no levels given");
  return out;
}

// `out.json` -> `out.jitter-0.05.json`.
fs::path LevelPath(const fs::path& out, double level) {
  char tag[32];
  std::snprintf(tag, sizeof tag, ".jitter-%.2f", level);
  fs::path p = out;
  const std::string stem = p.stem().string();
  return p.replace_filename(stem + tag + p.extension().string());
}

void Write(PairList list, const fs::path& out) {
  // The dataset root is stored relative to the list's folder, so lists can be moved with their
  // data and published.
  const fs::path root = list.dataset.at("root").get<std::string>();
  const fs::path dir = fs::absolute(out).parent_path();
  list.dataset["root"] = fs::absolute(root).lexically_normal().lexically_relative(dir).string();
  if (list.dataset.contains("depth_root"))  // --depth model's folder, likewise
    list.dataset["depth_root"] = fs::absolute(list.dataset["depth_root"].get<std::string>())
                                     .lexically_normal()
                                     .lexically_relative(dir)
                                     .string();
  WritePairList(out, list);
  std::cout << "wrote " << out.string() << ": " << list.pairs.size() << " pairs, "
            << list.Objects().size() << " objects, sha256 " << list.sha256 << "\n";
}

// `out.json` -> `out.depth.json`: the depth-carrying twin of a published list.
fs::path DepthPath(const fs::path& out) {
  fs::path p = out;
  const std::string stem = p.stem().string();
  return p.replace_filename(stem + ".depth" + p.extension().string());
}

// The list with each view's depth from `dataset` (--depth dataset), named NAME-depth.
PairList WithDatasetDepth(PairList list, const Dataset& dataset) {
  pairs::AttachDatasetDepth(list, dataset);
  list.name += "-depth";
  return list;
}

// --depth as asked, on a list drawn from `dataset`.
void AttachRequestedDepth(PairList& list, const Dataset& dataset, const MakePairsArgs& a) {
  if (a.depth.empty()) return;
  if (a.depth == "dataset") {
    pairs::AttachDatasetDepth(list, dataset);
    return;
  }
  pairs::ModelDepthOptions mo;
  mo.out_dir = a.depth_dir.empty()
                   ? fs::path("data") / ((list.name.empty() ? "list" : list.name) + "-model-depth")
                   : fs::path(a.depth_dir);
  mo.depth_scale_mm = a.depth_scale;
  mo.threads = a.threads;
  pairs::AttachModelDepth(list, dataset, mo);
  std::cout << "rendered model depth into " << mo.out_dir.string() << "\n";
}

// Writes the list to --out as asked: one file per --jitter-levels level (OUT.jitter-L.json), or
// the list jittered at --jitter, or as it is.
void WriteRequested(const PairList& list, const MakePairsArgs& a) {
  if (!a.jitter_levels.empty()) {
    for (double level : ParseLevels(a.jitter_levels))
      Write(level == 0 ? list : pairs::JitterVariant(list, level), LevelPath(a.out, level));
    return;
  }
  Write(a.jitter > 0 ? pairs::JitterVariant(list, a.jitter) : list, a.out);
}

// GROP-Synth: renders (or reuses) the split, then the Objaverse rules. With no --out (the
// default benchmark), writes the test list, its jitter variants, the mini list and its variants,
// and the sanity list (self pairs only) and its mini subset into pairs/lists/.
int RunSynth(const MakePairsArgs& a) {
  pairs::SynthOptions so;
  so.cache = a.cache;
  so.split = a.split;
  so.objects = a.synth_objects > 0 ? a.synth_objects : (a.split == "test" ? 128 : 512);
  so.views = a.views;
  so.size = a.size;
  so.seed = a.seed;
  so.threads = a.threads;
  const fs::path root = pairs::EnsureSynthRenders(so);
  const Dataset dataset = LoadRenderFolders(root);
  auto make = [&](bool self_pairs_only, const std::string& name) {
    pairs::ObjaverseOptions o;
    o.protocol = "synth";
    o.split = a.split;
    o.test_objects = -1;  // the folder holds one family
    o.seed = a.seed;
    o.max_angle_deg = a.max_angle;
    o.inplane = !a.no_inplane;
    o.self_pairs_only = self_pairs_only;
    o.backgrounds = a.backgrounds;
    o.max_pairs = a.max_pairs;
    o.name = name;
    PairList list = pairs::MakeObjaversePairs(dataset, o);
    list.protocol["renders"] = {
        {"family", a.split}, {"objects", so.objects},
        {"views", so.views}, {"size", so.size},
        {"seed", so.seed},   {"command", "grop make-pairs (GROP-Synth, pairs/README.md)"}};
    return list;
  };
  const std::string default_name =
      a.self_pairs_only ? std::string(kSanityName) + (a.split == "test" ? "" : "-" + a.split)
                        : "grop-synth-" + a.split;
  PairList list = make(a.self_pairs_only, a.name.empty() ? default_name : a.name);
  if (!a.out.empty()) {
    AttachRequestedDepth(list, dataset, a);
    WriteRequested(list, a);
    return 0;
  }
  if (!a.depth.empty() && a.depth != "dataset")
    throw UsageError("--depth model: GROP-Synth's renders carry the renderer's depth already");
  if (a.split == "train") {
    Write(list, fs::path(a.cache) / (default_name + ".json"));
    return 0;
  }
  const fs::path dir = kDefaultLists;
  const fs::path sanity = dir / (std::string(kSanityName) + ".json");
  // The sanity list and its mini subset (4 pairs of every object, as the mini list).
  // Each published list without depth (its hash unchanged), then its depth-carrying twin
  // NAME.depth.json: the same pairs, with the renderer's depth (docs/depth.md).
  auto write_both = [&](const PairList& l, const fs::path& path) {
    Write(l, path);
    Write(WithDatasetDepth(l, dataset), DepthPath(path));
  };
  auto write_sanity = [&](const PairList& s) {
    write_both(s, sanity);
    write_both(
        pairs::SubsetPerObject(s, kMiniPerObject, a.seed, std::string(kSanityName) + "-mini"),
        dir / (std::string(kSanityName) + "-mini.json"));
  };
  if (a.self_pairs_only) {
    write_sanity(list);
    return 0;
  }
  const fs::path full = dir / "grop-synth-test.json", mini = dir / "grop-synth-mini.json";
  const PairList mini_list =
      pairs::SubsetPerObject(list, kMiniPerObject, a.seed, "grop-synth-mini");
  for (const auto& [base, path] : {std::pair<const PairList*, fs::path>{&list, full},
                                   std::pair<const PairList*, fs::path>{&mini_list, mini}}) {
    write_both(*base, path);
    for (double level : kDefaultLevels)
      Write(pairs::JitterVariant(*base, level), LevelPath(path, level));
  }
  write_sanity(make(true, kSanityName));
  return 0;
}

// A folder of posed photos (COLMAP model or transforms.json): the list, by default into
// ROOT/grop/pairs.json beside the undistorted images (pairs/capture.h, docs/captures.md).
int RunCapture(const MakePairsArgs& a) {
  if (a.root.empty()) throw UsageError("--root is required for protocol capture");
  if (a.self_pairs_only)
    throw UsageError("--self-pairs-only: the capture protocol pairs two different photos");
  if (!a.jitter_levels.empty()) (void)ParseLevels(a.jitter_levels);  // before anything is written
  pairs::CaptureOptions o;
  o.root = a.root;
  o.model = a.model;
  if (a.cache_given) o.cache = a.cache;
  if (!a.region_center.empty()) {
    if (a.region_center.size() != 3) throw UsageError("--region-center takes X,Y,Z");
    o.center = Vec3(a.region_center[0], a.region_center[1], a.region_center[2]);
  }
  o.radius = a.region_radius;
  if (!a.region_box.empty()) {
    if (a.region_box.size() != 6) throw UsageError("--region-box takes X0,Y0,Z0,X1,Y1,Z1");
    o.box.emplace();
    std::copy(a.region_box.begin(), a.region_box.end(), o.box->begin());
  }
  o.use_masks = !a.no_masks;
  o.min_inside = a.min_inside;
  o.seed = a.seed;
  o.max_angle_deg = a.max_angle;
  if (a.max_pairs > 0) {
    o.max_pairs = a.max_pairs;
    o.exact = true;
  }
  o.name = a.name;
  const PairList list = pairs::MakeCapturePairs(o);
  const Json& pr = list.protocol;
  const Json& skipped = pr.at("skipped_views");
  std::cout << "capture: " << pr.at("source").at("format").get<std::string>() << " model "
            << list.dataset.at("model").get<std::string>() << ", " << pr.at("views") << " views, "
            << pr.at("usable_views") << " usable, " << skipped.size() << " skipped";
  for (size_t i = 0; i < skipped.size() && i < 5; ++i)
    std::cout << (i ? "; " : " (") << Printable(skipped[i].at("image").get<std::string>()) << ": "
              << skipped[i].at("why").get<std::string>();
  if (!skipped.empty()) std::cout << (skipped.size() > 5 ? "; ...)" : ")");
  std::cout << ", " << pr.at("undistorted_views") << " undistorted; region "
            << pr.at("region").dump() << "\n";
  MakePairsArgs out = a;
  if (out.out.empty())
    out.out =
        ((a.cache_given ? fs::path(a.cache) : fs::path(a.root) / "grop") / "pairs.json").string();
  WriteRequested(list, out);
  return 0;
}

int RunMakePairs(const MakePairsArgs& a) {
  if (a.protocol == "synth") return RunSynth(a);
  if (a.protocol == "capture" && !a.depth.empty())
    throw UsageError("--depth: the capture protocol has no depth to attach");
  if (a.protocol == "capture") return RunCapture(a);
  if (a.out.empty()) throw UsageError("--out is required (where to write the pair list)");
  if (a.root.empty()) throw UsageError("--root is required for protocol " + a.protocol);
  PairList list;
  if (a.protocol == "linemod" || a.protocol == "lmo") {
    if (a.self_pairs_only)
      throw UsageError("--self-pairs-only: the LINEMOD protocols pair two different images");
    if (DetectDatasetKind(a.root) != "bop")
      throw UsageError("--root " + a.root + " is not a BOP dataset (no camera.json)");
    BopLoadOptions lo;
    lo.root = a.root;
    lo.scenes = a.scenes;
    if (a.protocol == "lmo" && lo.scenes.empty()) lo.scenes = {2};
    pairs::LinemodOptions o;
    o.protocol = a.protocol;
    o.split = a.split;
    o.objects = a.objects;
    for (const auto& name :
         o.objects.empty() ? pairs::LinemodObjects(a.protocol, a.split) : o.objects) {
      const int id = LinemodObjectId(name);
      if (id < 0) throw UsageError("unknown object " + Quoted(name));
      lo.object_ids.push_back(id);
    }
    o.seed = a.seed;
    o.max_angle_deg = a.max_angle;
    o.pairs_per_object = a.pairs_per_object;
    o.min_visib_px = a.min_visib_px;
    o.name = a.name;
    const Dataset dataset = LoadBop(lo);
    list = pairs::MakeLinemodPairs(dataset, o);
    AttachRequestedDepth(list, dataset, a);
  } else if (a.protocol == "objaverse") {
    const std::string kind = DetectDatasetKind(a.root);
    if (kind == "bop")
      throw UsageError("--root " + a.root + " is a BOP dataset: use --protocol linemod");
    const Dataset d = kind == "zero123" ? LoadZero123(a.root) : LoadRenderFolders(a.root);
    pairs::ObjaverseOptions o;
    o.split = a.split;
    o.test_objects = a.test_objects;
    o.seed = a.seed;
    o.max_angle_deg = a.max_angle;
    o.inplane = !a.no_inplane;
    o.self_pairs_only = a.self_pairs_only;
    o.backgrounds = a.backgrounds;
    o.max_pairs = a.max_pairs;
    o.name = a.name;
    list = pairs::MakeObjaversePairs(d, o);
    if (a.depth == "model")
      throw UsageError("--depth model: needs a BOP dataset (models and annotated poses)");
    AttachRequestedDepth(list, d, a);
  } else {
    throw UsageError("unknown protocol \"" + a.protocol +
                     "\" (known: synth, linemod, lmo, objaverse, capture)");
  }
  WriteRequested(list, a);
  return 0;
}

}  // namespace

Command AddMakePairsCommand(CLI::App& app) {
  auto a = std::make_shared<MakePairsArgs>();
  CLI::App* sub = app.add_subcommand(
      "make-pairs",
      "Draw a benchmark's reference/query pair list from a dataset by a published protocol, "
      "from a fixed seed (byte-identical for the same data, protocol and seed)");
  sub->add_option(
         "--protocol", a->protocol,
         "synth (default: the built-in GROP-Synth benchmark) | linemod | lmo | objaverse | "
         "capture (a folder of posed photos: COLMAP model or transforms.json, "
         "docs/captures.md)")
      ->check(CLI::IsMember({"linemod", "lmo", "objaverse", "synth", "capture"}));
  sub->add_option("--root", a->root,
                  "Dataset folder (BOP dataset, Zero123 views, grop render output)");
  sub->add_option("--out", a->out, "Pair list to write (JSON)");
  sub->add_option("--split", a->split, "test (unseen objects) or train")
      ->check(CLI::IsMember({"test", "train"}));
  sub->add_option("--seed", a->seed, "Seed of every draw")->capture_default_str();
  sub->add_option("--name", a->name, "List name (default PROTOCOL-SPLIT)");
  sub->add_option("--max-angle", a->max_angle, "Pairs strictly below this angle, degrees")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 180.0));
  sub->add_option("--jitter", a->jitter, "Box jitter level n (0 = none)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  sub->add_option("--jitter-levels", a->jitter_levels,
                  "Comma-separated levels (e.g. 0,0.05,0.1,0.15,0.2,0.25,0.3): one list per level, "
                  "same pairs, only the boxes change; OUT.jitter-L.json");
  sub->add_option("--objects", a->objects, "LINEMOD: object names (default: the protocol's)")
      ->delimiter(',');
  sub->add_option("--scenes", a->scenes, "BOP: scene ids (default: all; lmo: 2)")->delimiter(',');
  sub->add_option("--pairs-per-object", a->pairs_per_object, "LINEMOD: pairs drawn per object")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sub->add_option("--min-visib-px", a->min_visib_px,
                  "LINEMOD: skip instances with fewer visible pixels")
      ->capture_default_str();
  sub->add_option("--test-objects", a->test_objects,
                  "Objaverse: the last N object folders are the unseen test objects")
      ->capture_default_str();
  sub->add_option("--backgrounds", a->backgrounds,
                  "Objaverse: folder of images for a seeded background per view");
  sub->add_flag("--no-inplane", a->no_inplane, "Objaverse: no random in-plane rotation of queries");
  sub->add_flag("--self-pairs-only", a->self_pairs_only,
                "Objaverse, synth: only each view with itself, the query turned in-plane (the "
                "sanity list; synth default name grop-synth-inplane)");
  sub->add_option("--pairs", a->max_pairs,
                  "Objaverse, synth: draw this many pairs (training lists); capture: this many "
                  "(default: at most 1000)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--depth", a->depth,
                  "Attach each view's depth (docs/depth.md): dataset (a BOP dataset's depth/, a "
                  "render folder's NNN_depth.png) | model (BOP: each object's model rendered at "
                  "its annotated pose; recorded as such in protocol.depth)")
      ->check(CLI::IsMember({"dataset", "model"}));
  sub->add_option("--depth-dir", a->depth_dir,
                  "--depth model: folder for the rendered depth PNGs (default "
                  "data/NAME-model-depth)");
  sub->add_option("--depth-scale", a->depth_scale, "--depth model: millimetres per depth PNG step")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  CLI::Option* cache = sub->add_option("--cache", a->cache,
                                       "Synth: folder of the cached renders (SPLIT/ under it); "
                                       "capture: folder of the undistorted images and the "
                                       "default list (default ROOT/grop)")
                           ->capture_default_str();
  sub->add_option("--model", a->model,
                  "Capture: the COLMAP model folder or transforms.json (default: found under "
                  "--root)");
  sub->add_option("--region-center", a->region_center,
                  "Capture: the object's centre X,Y,Z in the model's world (default: the point "
                  "nearest the cameras' optical axes)")
      ->delimiter(',');
  sub->add_option("--region-radius", a->region_radius,
                  "Capture: the radius of the sphere about --region-center, world units "
                  "(default: its outline spans half the smaller image side in the median view)");
  sub->add_option("--region-box", a->region_box,
                  "Capture: the object as a world-axis box X0,Y0,Z0,X1,Y1,Z1 (instead of a sphere)")
      ->delimiter(',');
  sub->add_flag("--no-masks", a->no_masks, "Capture: ignore the capture's masks");
  sub->add_option("--min-inside", a->min_inside,
                  "Capture: skip a view when less of the region's box is inside the image")
      ->capture_default_str();
  sub->add_option("--synth-objects", a->synth_objects,
                  "Synth: objects of the family (default 128 test, 512 train)");
  sub->add_option("--views", a->views, "Synth: views per object")->capture_default_str();
  sub->add_option("--size", a->size, "Synth: image side, px")->capture_default_str();
  sub->add_option("--threads", a->threads, "Synth: renderer threads (0: all cores)")
      ->capture_default_str();
  return {sub, [a, cache] {
            a->cache_given = cache->count() > 0;
            return RunMakePairs(*a);
          }};
}

}  // namespace grop::cli
