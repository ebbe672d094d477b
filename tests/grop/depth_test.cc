// Depth in the harness (docs/depth.md): the pair lists' `depth` and `depth_scale`, the depth
// reader, the depth crops a method gets, the renderer's depth through a drawn list, and the exec
// protocol's depth fields with a plugin that reads them (tests/grop/depth_plugin.py), with the
// errors of bad depth input.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <functional>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "grop/datasets.h"
#include "grop/error.h"
#include "grop/files.h"
#include "grop/pair_list.h"
#include "grop/results.h"
#include "grop/view_loader.h"
#include "pairs/depth.h"
#include "pairs/protocols.h"
#include "renderers/mesh_io.h"
#include "renderers/view_folders.h"
#include "run_fixture.h"
#include "test_util.h"

namespace grop {
namespace {

namespace fs = std::filesystem;
using testing::RunGrop;
using testing::TempDir;

std::string PngBytes(const cv::Mat& m) {
  std::vector<uint8_t> buf;
  EXPECT_TRUE(cv::imencode(".png", m, buf));
  return {buf.begin(), buf.end()};
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

// ---- Pair lists ---------------------------------------------------------------------------

PairList TwoPairList() {
  PairList list = testing::MakeSyntheticPairList(2, {"cat"}, 3);
  list.name = "depth-test";
  list.dataset = {{"kind", "bop"}, {"root", "."}};
  return list;
}

TEST(DepthListTest, DepthFieldsRoundTripAndListsWithoutThemKeepTheirHash) {
  PairList list = TwoPairList();
  const std::string bare = SerializePairList(list);
  const std::string bare_sha = list.sha256;
  list.pairs[0].reference.depth = "depth/000001.png";
  list.pairs[0].reference.depth_scale = 0.1;
  const std::string with = SerializePairList(list);
  EXPECT_NE(list.sha256, bare_sha);
  const PairList back = ParsePairList(with, "with.json");
  EXPECT_EQ(back.pairs[0].reference.depth, "depth/000001.png");
  EXPECT_EQ(back.pairs[0].reference.depth_scale, 0.1);
  EXPECT_TRUE(back.pairs[0].query.depth.empty());
  EXPECT_FALSE(back.pairs[0].reference.extra.contains("depth"));
  EXPECT_EQ(bare.find("depth_scale"), std::string::npos);
  EXPECT_EQ(ParsePairList(bare, "bare.json").sha256, bare_sha);
}

TEST(DepthListTest, PublishedListsReadAndHashAsBefore) {
  for (const char* name : {"grop-synth-inplane-mini", "grop-synth-mini", "lmo-mini"}) {
    const fs::path file = fs::path(GROP_SOURCE_DIR) / "pairs/lists" / (std::string(name) + ".json");
    PairList list = ReadPairList(file);
    const std::string stored = list.sha256;
    SerializePairList(list);
    EXPECT_EQ(list.sha256, stored) << name;
    for (const Pair& p : list.pairs) EXPECT_TRUE(p.reference.depth.empty()) << name;
  }
}

TEST(DepthListTest, BadDepthFieldsNameTheField) {
  PairList list = TwoPairList();
  Json doc = Json::parse(SerializePairList(list));
  auto fails = [&](const std::function<void(Json&)>& edit) {
    Json d = doc;
    edit(d["pairs"][1]["query"]);
    return ErrorOf([&] { ParsePairList(d.dump(), "l.json", {.verify_seal = false}); });
  };
  EXPECT_NE(
      fails([](Json& v) { v["depth"] = "d.png"; }).find("pairs[1].query.depth_scale: missing"),
      std::string::npos);
  EXPECT_NE(fails([](Json& v) { v["depth_scale"] = 1.0; }).find("given without a depth image"),
            std::string::npos);
  EXPECT_NE(fails([](Json& v) {
              v["depth"] = "d.png";
              v["depth_scale"] = 0;
            }).find("l.json: pairs[1].query.depth_scale: must be in"),
            std::string::npos);
  EXPECT_NE(fails([](Json& v) {
              v["depth"] = "";
              v["depth_scale"] = 1;
            }).find("pairs[1].query.depth: empty path"),
            std::string::npos);
  EXPECT_NE(fails([](Json& v) {
              v["depth"] = 3;
              v["depth_scale"] = 1;
            }).find("pairs[1].query.depth"),
            std::string::npos);
}

// ---- The reader ---------------------------------------------------------------------------

TEST(DepthReaderTest, SixteenBitMillimetresBecomeMetres) {
  cv::Mat raw(2, 3, CV_16U, cv::Scalar(0));
  raw.at<uint16_t>(0, 1) = 1234;
  raw.at<uint16_t>(1, 2) = 65535;
  const cv::Mat d = DecodeDepthPng(PngBytes(raw), 0.1, {3, 2}, "d.png");
  ASSERT_EQ(d.type(), CV_32FC1);
  EXPECT_FLOAT_EQ(d.at<float>(0, 1), 0.1234f);
  EXPECT_FLOAT_EQ(d.at<float>(1, 2), 6.5535f);
  EXPECT_EQ(d.at<float>(0, 0), 0.0f);
}

TEST(DepthReaderTest, WrongTypeSizeScaleOrBytesNameTheFile) {
  const std::string e8 = ErrorOf(
      [] { DecodeDepthPng(PngBytes(cv::Mat(2, 2, CV_8U, cv::Scalar(1))), 1, {}, "a.png"); });
  EXPECT_NE(e8.find("a.png: a depth image must be 16-bit single-channel"), std::string::npos) << e8;
  EXPECT_NE(e8.find("got 8-bit with 1 channel"), std::string::npos) << e8;
  const std::string rgb = ErrorOf(
      [] { DecodeDepthPng(PngBytes(cv::Mat(2, 2, CV_16UC3, cv::Scalar(1))), 1, {}, "b.png"); });
  EXPECT_NE(rgb.find("b.png: a depth image must be 16-bit single-channel (BOP's convention), got "
                     "16-bit with 3"),
            std::string::npos)
      << rgb;
  const std::string size = ErrorOf([] {
    DecodeDepthPng(PngBytes(cv::Mat(2, 2, CV_16U, cv::Scalar(1))), 1, {640, 480}, "c.png");
  });
  EXPECT_NE(size.find("c.png: depth image is 2x2, its RGB image 640x480"), std::string::npos)
      << size;
  EXPECT_NE(ErrorOf([] {
              DecodeDepthPng("not a png", 1, {}, "d.png");
            }).find("d.png: not a readable depth image"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] {
              DecodeDepthPng(PngBytes(cv::Mat(2, 2, CV_16U, cv::Scalar(1))), 1e9, {}, "e.png");
            }).find("e.png: depth_scale"),
            std::string::npos);
}

// A depth image whose value at source pixel (u, v) is 1 + u + 640 v millimetres (rows 10-91 of the
// box stay below 65536): each crop pixel's depth says which source pixel it came from, which must
// be the nearest to A^-1 (i, j).
TEST(DepthReaderTest, TheDepthCropTakesTheNearestSourcePixelOfTheRgbCrop) {
  TempDir tmp;
  cv::Mat rgb(480, 640, CV_8UC3, cv::Scalar(40, 80, 120));
  cv::imwrite((tmp / "rgb.png").string(), rgb);
  cv::Mat raw(480, 640, CV_16U);
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u)
      raw.at<uint16_t>(v, u) = static_cast<uint16_t>((1 + u + 640 * v) % 65536);
  WriteFileAtomic(tmp / "depth.png", PngBytes(raw));
  PairView view;
  view.image = "rgb.png";
  view.depth = "depth.png";
  view.depth_scale = 1.0;
  view.K << 570, 0, 319.5, 0, 570, 239.5, 0, 0, 1;
  view.bbox = {100.25, 10.5, 81, 81};  // upsampled 256/81: several crop pixels per source pixel
  ViewInputOptions o;
  o.depth = true;
  const ViewInput in = MakeViewInput(tmp.path(), view, o);
  ASSERT_EQ(in.depth.type(), CV_32FC1);
  ASSERT_EQ(in.depth.size(), cv::Size(256, 256));
  const CropTransform t = CropTransform::FromBox(view.bbox, 256);
  int checked = 0;
  for (int j = 0; j < 256; ++j)
    for (int i = 0; i < 256; ++i) {
      const float z = in.depth.at<float>(j, i);
      if (z == 0) continue;
      const Vec2 src = t.ToImage(Vec2(i, j));
      const long code = std::lround(z * 1000.0) - 1;
      const long u = code % 640, v = code / 640;
      EXPECT_LE(std::abs(src.x() - u), 0.5 + 1e-6) << i << "," << j;
      EXPECT_LE(std::abs(src.y() - v), 0.5 + 1e-6) << i << "," << j;
      ++checked;
    }
  EXPECT_GT(checked, 20000);
  // Not asked for: nothing read (a missing file is no error).
  view.depth = "missing.png";
  EXPECT_TRUE(MakeViewInput(tmp.path(), view, 256, false).depth.empty());
  o.depth = true;
  EXPECT_NE(ErrorOf([&] {
              MakeViewInput(tmp.path(), view, o);
            }).find("missing.png: depth image missing or unreadable"),
            std::string::npos);
}

// ---- The renderer's depth through a drawn list ----------------------------------------------

// Renders two procedural test objects, draws the Objaverse-rule list with the renderer's depth
// (make-pairs --depth dataset) and lifts every depth crop pixel to the object frame: the points
// must lie on the normalised object (inside its unit cube, reaching its faces), which window
// depth or a wrong scale would not, and the turned queries' depth must be turned with the image.
TEST(DepthRenderTest, ListedRendererDepthLiftsOntoTheObject) {
  TempDir tmp;
  render::RenderJob job;
  job.objects = render::ProceduralObjects(render::Split::kTest, 2);
  job.out_dir = tmp / "renders";
  job.views = 3;
  job.size = 128;
  render::RenderViewFolders(job);
  const Dataset d = LoadRenderFolders(tmp / "renders");
  ASSERT_FALSE(d.views.empty());
  for (const DatasetView& v : d.views) {
    EXPECT_FALSE(v.depth.empty());
    EXPECT_GT(v.depth_scale_mm, 0);
  }
  pairs::ObjaverseOptions po;
  po.protocol = "synth";
  po.test_objects = -1;
  PairList list = pairs::MakeObjaversePairs(d, po);
  SerializePairList(list);
  const std::string bare_sha = list.sha256;
  pairs::AttachDatasetDepth(list, d);
  EXPECT_EQ(list.protocol["depth"]["source"], "renderer");
  SerializePairList(list);
  EXPECT_NE(list.sha256, bare_sha);
  ViewInputOptions o;
  o.depth = o.mask = true;
  int turned = 0;
  for (const Pair& p : list.pairs)
    for (const PairView* v : {&p.reference, &p.query}) {
      const ViewInput in = MakeViewInput(d.root, *v, o);
      ASSERT_FALSE(in.depth.empty());
      ASSERT_FALSE(in.mask.empty());
      const auto& tj = v->extra.at("t");
      const Vec3 t(tj[0].get<double>(), tj[1].get<double>(), tj[2].get<double>());
      // t is the dataset's; GROP-Synth's cameras look at the object's centre (t along z), which
      // the in-plane turn of a query leaves where it is.
      const Mat3 Kinv = in.K_crop.inverse();
      double lo = 1e9, hi = -1e9;
      int n = 0, off_mask = 0;
      for (int y = 0; y < in.depth.rows; ++y)
        for (int x = 0; x < in.depth.cols; ++x) {
          const float z = in.depth.at<float>(y, x);
          if (z <= 0) continue;
          off_mask += in.mask.at<uint8_t>(y, x) == 0;
          // Metres read back as object units (1 object unit = 1 m).
          const Vec3 X = v->R.transpose() * (z * (Kinv * Vec3(x, y, 1)) - t);
          lo = std::min(lo, X.minCoeff());
          hi = std::max(hi, X.maxCoeff());
          ++n;
        }
      ASSERT_GT(n, 100) << p.id;
      EXPECT_EQ(off_mask, 0) << p.id;
      // Inside the unit cube (0.5 + the quantisation, 1e-4 units, and a crop pixel's footprint).
      EXPECT_GE(lo, -0.52) << p.id;
      EXPECT_LE(hi, 0.52) << p.id;
      EXPECT_GT(hi - lo, 0.5) << p.id;
      turned += v->inplane_deg != 0;
    }
  EXPECT_GT(turned, 0);
}

// Model depth for a BOP dataset without depth/ (make-pairs --depth model): each view's depth crop,
// lifted with K_crop and taken back to the object frame with the annotated pose, lies on the
// model (inside its bounds); the list's protocol says the depth is the model's.
TEST(DepthRenderTest, ModelDepthOfLmoMiniLiesOnTheModels) {
  const fs::path data = testing::SharedDataDir();
  if (data.empty()) GTEST_SKIP() << "../shared/data is absent";
  TempDir tmp;
  BopLoadOptions lo;
  lo.root = data / "lmo-mini";
  lo.scenes = {2};
  lo.object_ids = {6, 9};  // cat, duck
  const Dataset d = LoadBop(lo);
  for (const DatasetView& v : d.views) EXPECT_TRUE(v.depth.empty()) << "lmo-mini has depth now?";
  pairs::LinemodOptions po;
  po.protocol = "lmo";
  po.objects = {"cat", "duck"};
  po.pairs_per_object = 4;
  PairList list = pairs::MakeLinemodPairs(d, po);
  EXPECT_NE(ErrorOf([&] { pairs::AttachDatasetDepth(list, d); }).find("use --depth model"),
            std::string::npos);
  pairs::ModelDepthOptions mo;
  mo.out_dir = tmp / "depth";
  mo.threads = 2;
  pairs::AttachModelDepth(list, d, mo);
  EXPECT_EQ(list.protocol["depth"]["source"], "model");
  std::map<std::string, std::pair<render::Vec3f, render::Vec3f>> bounds;
  for (const std::string& name : {std::string("cat"), std::string("duck")}) {
    char file[32];
    std::snprintf(file, sizeof file, "obj_%06d.ply", LinemodObjectId(name));
    render::Vec3f lo3, hi3;
    render::LoadMesh(lo.root / "models" / file).mesh.Bounds(&lo3, &hi3);
    bounds[name] = {lo3, hi3};
  }
  ViewInputOptions o;
  o.depth = true;
  for (const Pair& p : list.pairs)
    for (const PairView* v : {&p.reference, &p.query}) {
      EXPECT_EQ(v->depth_scale, 0.1);
      PairView at = *v;  // as the runner resolves it: relative to dataset.depth_root
      at.depth = (fs::path(list.dataset.at("depth_root").get<std::string>()) / v->depth).string();
      EXPECT_TRUE(fs::is_regular_file(at.depth)) << at.depth;
      const ViewInput in = MakeViewInput(d.root, at, o);
      ASSERT_FALSE(in.depth.empty()) << p.id;
      const auto& tj = v->extra.at("t");
      const Vec3 t(tj[0].get<double>(), tj[1].get<double>(), tj[2].get<double>());
      const auto& [blo, bhi] = bounds.at(p.object);
      int n = 0, outside = 0;
      const Mat3 Kinv = in.K_crop.inverse();
      for (int y = 0; y < in.depth.rows; ++y)
        for (int x = 0; x < in.depth.cols; ++x) {
          const float z = in.depth.at<float>(y, x);
          if (z <= 0) continue;
          const Vec3 X = v->R.transpose() * (1000.0 * z * (Kinv * Vec3(x, y, 1)) - t);
          ++n;
          for (int k = 0; k < 3; ++k) outside += X[k] < blo[k] - 2.0 || X[k] > bhi[k] + 2.0;
        }
      EXPECT_GT(n, 1000) << p.id;
      EXPECT_EQ(outside, 0) << p.id;
    }
}

// The same through the command line: make-pairs --depth model writes the depth beside the list
// (dataset.depth_root relative to the list's folder) and a run that asks for depth finds it.
TEST(DepthRenderTest, MakePairsDepthModelRunsThroughGropRun) {
  const fs::path data = testing::SharedDataDir();
  if (data.empty()) GTEST_SKIP() << "../shared/data is absent";
  TempDir tmp;
  auto mk = RunGrop({"make-pairs", "--protocol", "lmo", "--root", (data / "lmo-mini").string(),
                     "--pairs-per-object", "2", "--out", (tmp / "lists/l.json").string(), "--depth",
                     "model", "--depth-dir", (tmp / "md").string()});
  ASSERT_EQ(mk.exit_code, 0) << mk.err;
  const PairList list = ReadPairList(tmp / "lists/l.json");
  EXPECT_EQ(list.dataset.at("depth_root"), "../md");
  EXPECT_EQ(list.protocol.at("depth").at("source"), "model");
  // Without --depth: the same pairs (ids, views, boxes), only the depth fields differ.
  mk = RunGrop({"make-pairs", "--protocol", "lmo", "--root", (data / "lmo-mini").string(),
                "--pairs-per-object", "2", "--out", (tmp / "lists/bare.json").string()});
  ASSERT_EQ(mk.exit_code, 0) << mk.err;
  PairList bare = ReadPairList(tmp / "lists/bare.json"), stripped = list;
  for (Pair& p : stripped.pairs)
    for (PairView* v : {&p.reference, &p.query}) v->depth.clear(), v->depth_scale = 0;
  SerializePairList(stripped);
  EXPECT_EQ(stripped.sha256, bare.sha256);
  const auto r = RunGrop({"run", "--method", "exec", "--set",
                          "cmd=python3 " GROP_SOURCE_DIR "/tests/grop/depth_plugin.py", "--set",
                          "depth=true", "--pairs", (tmp / "lists/l.json").string(), "--out",
                          (tmp / "r.csv").string(), "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rows = ReadResults(tmp / "r.csv").rows;
  ASSERT_EQ(rows.size(), list.pairs.size());
  for (const auto& row : rows) {
    EXPECT_EQ(row.status, Status::kOk) << row.message;
    EXPECT_GT(row.score, 0.5) << row.message;  // LM-O objects are about a metre away
  }
}

// ---- The exec protocol and bad depth through `grop run` ------------------------------------

class DepthRun : public ::testing::Test {
 protected:
  // The runnable list of run_fixture.h with a depth image per view: 640x480, 16-bit, value
  // 1000 + 10 * (index of the image) mm at scale 1 in a disc, 0 elsewhere.
  void SetUp() override {
    list_ = testing::WriteRunnablePairList(tmp_.path(), 6);
    std::map<std::string, int> index;
    for (Pair& p : list_.pairs)
      for (PairView* v : {&p.reference, &p.query}) {
        const int k = index.emplace(v->image, static_cast<int>(index.size())).first->second;
        v->depth = "depth/" + std::to_string(k) + ".png";
        v->depth_scale = 1.0;
        cv::Mat raw(480, 640, CV_16U, cv::Scalar(0));
        cv::circle(raw, {320, 240}, 200, cv::Scalar(1000 + 10 * k), -1);
        fs::create_directories(tmp_ / "depth");
        WriteFileAtomic(tmp_ / v->depth, PngBytes(raw));
      }
    WritePairList(tmp_ / "depth.json", list_);
  }
  testing::ProcessResult Run(const std::string& list, bool depth, const std::string& extra = "") {
    std::vector<std::string> args = {"run",
                                     "--method",
                                     "exec",
                                     "--set",
                                     "cmd=python3 " GROP_SOURCE_DIR "/tests/grop/depth_plugin.py",
                                     "--set",
                                     std::string("depth=") + (depth ? "true" : "false"),
                                     "--pairs",
                                     (tmp_ / list).string(),
                                     "--out",
                                     (tmp_ / "r.csv").string(),
                                     "--threads",
                                     "1",
                                     "--quiet"};
    if (!extra.empty()) args.push_back(extra);
    fs::remove(tmp_ / "r.csv");
    fs::remove(tmp_ / "r.json");
    return RunGrop(args);
  }
  std::map<std::string, ResultRow> Rows() {
    std::map<std::string, ResultRow> m;
    for (const auto& r : ReadResults(tmp_ / "r.csv").rows) m[r.pair_id] = r;
    return m;
  }
  TempDir tmp_;
  PairList list_;
};

TEST_F(DepthRun, APluginThatAsksReadsEachViewsDepthCrop) {
  const auto r = Run("depth.json", true);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rows = Rows();
  ASSERT_EQ(rows.size(), 6u);
  ViewInputOptions o;
  o.depth = true;
  for (const Pair& p : list_.pairs) {
    const ResultRow& row = rows.at(p.id);
    ASSERT_EQ(row.status, Status::kOk) << row.message;
    const ViewInput in = MakeViewInput(tmp_.path(), p.reference, o);
    const cv::Mat nz = in.depth > 0;
    const double mean = cv::mean(in.depth, nz)[0];
    EXPECT_NEAR(row.score, mean, 1e-6) << p.id;
    EXPECT_NE(row.message.find("reference depth " + std::to_string(cv::countNonZero(nz))),
              std::string::npos)
        << row.message;
    EXPECT_NE(row.message.find("mask -1"), std::string::npos) << row.message;  // no masks listed
  }
}

// The SDK's side: a C++ plugin with wants_depth gets the same crops as the exec plugin reads.
TEST_F(DepthRun, ACppPluginThatAsksGetsTheSameDepthCrops) {
  ASSERT_EQ(Run("depth.json", true).exit_code, 0);
  const auto exec_rows = Rows();
  fs::remove(tmp_ / "r.csv");
  fs::remove(tmp_ / "r.json");
  const auto r = RunGrop({"run", "--plugin", GROP_DEPTH_PROBE_PLUGIN, "--method", "depth-probe",
                          "--pairs", (tmp_ / "depth.json").string(), "--out",
                          (tmp_ / "r.csv").string(), "--threads", "2"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rows = Rows();
  ASSERT_EQ(rows.size(), 6u);
  for (const auto& [id, row] : rows) {
    EXPECT_EQ(row.status, Status::kOk) << row.message;
    EXPECT_NEAR(row.score, exec_rows.at(id).score, 1e-6) << id;
    EXPECT_EQ(row.message, exec_rows.at(id).message) << id;
  }
}

TEST_F(DepthRun, AListWithoutDepthGivesNullAndAMethodThatDoesNotAskReadsNone) {
  // The bare list: the plugin is told there is no depth.
  ASSERT_EQ(Run("pairs.json", true).exit_code, 0);
  for (const auto& [id, row] : Rows()) EXPECT_EQ(row.message, "no depth") << id;
  // Not asked: the depth files are not read at all (all of them removed here).
  fs::remove_all(tmp_ / "depth");
  const auto r = Run("depth.json", false);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(Rows().size(), 6u);
}

TEST_F(DepthRun, BadDepthStopsTheRunWithOneLineNamingTheFileAndKeepsTheRows) {
  // The first pair (after the first) with a view whose depth no earlier pair uses: with one
  // thread the rows before it are written, then the run stops on that file.
  std::string bad;
  size_t kept = 0;
  std::set<std::string> used;
  for (size_t i = 0; i < list_.pairs.size() && bad.empty(); ++i) {
    for (const PairView* v : {&list_.pairs[i].reference, &list_.pairs[i].query})
      if (i > 0 && bad.empty() && !used.count(v->depth)) bad = v->depth, kept = i;
    used.insert(list_.pairs[i].reference.depth);
    used.insert(list_.pairs[i].query.depth);
  }
  ASSERT_FALSE(bad.empty());
  struct Case {
    cv::Mat image;  // empty: the file is removed
    std::string want;
  };
  const std::vector<Case> cases = {
      {cv::Mat(), "depth image missing or unreadable"},
      {cv::Mat(480, 640, CV_8U, cv::Scalar(1)), "must be 16-bit single-channel"},
      {cv::Mat(240, 320, CV_16U, cv::Scalar(1)), "depth image is 320x240, its RGB image 640x480"},
  };
  for (const Case& c : cases) {
    fs::remove(tmp_ / bad);
    if (!c.image.empty()) WriteFileAtomic(tmp_ / bad, PngBytes(c.image));
    const auto r = Run("depth.json", true);
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_EQ(testing::CountLines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(tmp_.path().string()), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(bad + ": "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(c.want), std::string::npos) << r.err;
    EXPECT_EQ(Rows().size(), kept) << r.err;
  }
  // A list naming depth without its scale is refused before any pair runs.
  Json doc = Json::parse(ReadFile(tmp_ / "depth.json"));
  doc["pairs"][0]["reference"].erase("depth_scale");
  testing::WriteText(tmp_ / "noscale.json", doc.dump());
  const auto r = Run("noscale.json", true);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("pairs[0].reference.depth_scale: missing"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace grop
