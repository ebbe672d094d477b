// Tests of the report's gallery (reports/gallery.h): the drawn axes' geometry, the choice of pairs,
// the page and its tiles, and bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <regex>
#include <set>

#include "grop/error.h"
#include "grop/files.h"
#include "grop/results.h"
#include "grop/view_loader.h"
#include "reports/gallery.h"
#include "reports/inputs.h"
#include "reports/report.h"
#include "run_fixture.h"
#include "test_util.h"

namespace grop::reports {
namespace {

namespace fs = std::filesystem;
using testing::MakeSyntheticPairList;
using testing::ReadTree;
using testing::RunGrop;
using testing::TempDir;
using testing::WriteRunnablePairList;

// A results file whose prediction for pair i is err_deg[i] degrees off its ground truth, with
// its provenance naming the list.
fs::path WriteErrors(const fs::path& dir, const std::string& method, const PairList& list,
                     const fs::path& list_path, const std::vector<double>& err_deg) {
  const fs::path path = dir / (method + ".csv");
  {
    ResultsAppender out(path);
    for (size_t i = 0; i < err_deg.size(); ++i) {
      ResultRow row;
      row.pair_id = list.pairs[i].id;
      row.R = list.pairs[i].R_gt * RotY(RadFromDeg(err_deg[i]));
      row.time_s = 0.5;
      out.Append(row);
    }
  }
  const Json prov = {
      {"method", {{"name", method}, {"options", Json::object()}}},
      {"pairs", {{"name", list.name}, {"sha256", list.sha256}, {"path", fs::absolute(list_path)}}}};
  WriteFileAtomic(ProvenancePath(path), prov.dump(2));
  return path;
}

ReportOptions Quick(int gallery = 0, int size = 64) {
  ReportOptions o;
  o.bootstrap = 10;
  o.plots = false;
  o.gallery = gallery;
  o.gallery_size = size;
  return o;
}

// One channel: the largest of the three.
cv::Mat Channels(const cv::Mat& rgb) {
  std::vector<cv::Mat> c;
  cv::split(rgb, c);
  return cv::max(cv::max(c[0], c[1]), c[2]);
}

// The pixels where `b` differs from `a`.
std::vector<Vec2> Changed(const cv::Mat& a, const cv::Mat& b) {
  std::vector<Vec2> out;
  for (int y = 0; y < a.rows; ++y)
    for (int x = 0; x < a.cols; ++x)
      if (a.at<cv::Vec3b>(y, x) != b.at<cv::Vec3b>(y, x)) out.emplace_back(x, y);
  return out;
}

double Wrap180(double deg) {
  while (deg <= -180) deg += 360;
  while (deg > 180) deg -= 360;
  return deg;
}

double ImageAngleDeg(const Vec2& v) {
  return DegFromRad(std::atan2(v.y(), v.x()));
}

// A self pair (query = reference) predicted as the identity: its axes are the ground truth's,
// point for point, and every pixel the prediction draws lies on the ground truth's arrows; a
// prediction 40 degrees off draws pixels well away from them.
TEST(Gallery, IdentityPredictionOnASelfPairCoincidesWithTheGroundTruth) {
  TempDir dir;
  PairList list = WriteRunnablePairList(dir.path(), 2);
  Pair p = list.pairs[0];
  p.query = p.reference;
  FinalizePair(p);
  ASSERT_NEAR(p.angle_deg, 0, 1e-9);
  for (const bool with_t : {false, true}) {
    if (with_t) {  // a centre 2 units deep, a few pixels off the box centre
      const Box& b = p.query.bbox;
      const Vec3 t = 2.0 * p.query.K.inverse() * Vec3(b.cx() + 4.5, b.cy() - 3.5, 1.0);
      p.query.extra["t"] = {t.x(), t.y(), t.z()};
    }
    const int panel = 128;
    const GalleryCrop crop = MakeGalleryCrop(DatasetRoot(list), p.query, panel);
    const AxisArrows gt = ProjectAxes(p.query.R, crop.centre, crop.K, panel);
    const AxisArrows pred =
        ProjectAxes(Mat3::Identity() * p.reference.R, crop.centre, crop.K, panel);
    EXPECT_EQ(pred.origin, gt.origin);
    for (int k = 0; k < 3; ++k) EXPECT_EQ(pred.tips[k], gt.tips[k]) << "axis " << k;

    cv::Mat with_gt = crop.image.clone();
    DrawAxes(with_gt, gt, AxisStyle::kGroundTruth, panel);
    // The ground truth's pixels, grown by 3: the prediction's round line ends (its outline is 3
    // pixels wide) and their anti-aliased fringe reach past the corners of the ground truth's
    // arrow heads, which have the same points; the dashes' gaps are 3 pixels at this size.
    cv::Mat diff;
    cv::absdiff(with_gt, crop.image, diff);
    cv::Mat gt_mask = Channels(diff) > 0;
    cv::dilate(gt_mask, gt_mask, cv::getStructuringElement(cv::MORPH_RECT, {7, 7}));
    cv::Mat both = with_gt.clone();
    DrawAxes(both, pred, AxisStyle::kPrediction, panel);
    const auto drawn = Changed(with_gt, both);
    ASSERT_GT(drawn.size(), 20u) << "the prediction draws nothing";
    for (const Vec2& px : drawn)
      ASSERT_NE(gt_mask.at<uchar>(int(px.y()), int(px.x())), 0) << px.transpose();

    const AxisArrows off =
        ProjectAxes(RotY(RadFromDeg(40)) * p.reference.R, crop.centre, crop.K, panel);
    cv::Mat wrong = with_gt.clone();
    DrawAxes(wrong, off, AxisStyle::kPrediction, panel);
    int outside = 0;
    for (const Vec2& px : Changed(with_gt, wrong))
      outside += gt_mask.at<uchar>(int(px.y()), int(px.x())) == 0;
    EXPECT_GT(outside, 20);
  }
}

// R_query = RotZ(theta) R_reference, a turn about the optical axis: with the object's centre on
// it, the projected x axis turns by theta in the image (clockwise on screen, y down), its length
// unchanged; whether the centre comes from the view's t or from a box centred on the principal
// point.
TEST(Gallery, ARotationAboutTheOpticalAxisTurnsTheProjectedXAxisByThatAngle) {
  PairView view;
  view.K << 600, 0, 319.5, 0, 600, 239.5, 0, 0, 1;
  view.R = RotX(0.5) * RotY(-0.7) * RotZ(0.2);
  view.bbox = {270, 190, 100, 100};  // centre (320, 240) in edge coordinates: (319.5, 239.5)
  PairView with_t = view;
  with_t.extra["t"] = {0.0, 0.0, 3.0};
  for (const PairView* v : {&view, &with_t}) {
    const Vec3 c = ObjectCentre(*v);
    EXPECT_NEAR(c.x(), 0, 1e-12);
    EXPECT_NEAR(c.y(), 0, 1e-12);
    // The crop's intrinsics, as the gallery's panels have them.
    const Mat3 K = CropTransform::FromBox(v->bbox, 256).CropK(v->K);
    const AxisArrows base = ProjectAxes(v->R, c, K, 256);
    EXPECT_NEAR(base.origin.x(), 127.5, 1e-9);
    EXPECT_NEAR(base.origin.y(), 127.5, 1e-9);
    const Vec2 x0 = base.tips[0] - base.origin;
    for (const double theta : {15.0, 90.0, -60.0, 170.0, -179.0}) {
      const AxisArrows turned = ProjectAxes(RotZ(RadFromDeg(theta)) * v->R, c, K, 256);
      const Vec2 x1 = turned.tips[0] - turned.origin;
      EXPECT_NEAR(Wrap180(ImageAngleDeg(x1) - ImageAngleDeg(x0)), theta, 1e-9) << theta;
      EXPECT_NEAR(x1.norm(), x0.norm(), 1e-9);
    }
  }
}

// The arrows start at the object's centre: the view's translation, turned by the view's in-plane
// rotation as make-pairs turned the image and R; else (no t, or one behind the camera) the ray
// through the box centre.
TEST(Gallery, TheObjectCentreIsTheTranslationTurnedInPlaneElseTheBoxCentre) {
  PairView v;
  v.K << 572.4, 0, 325.3, 0, 573.6, 242.0, 0, 0, 1;
  v.bbox = {100, 80, 60, 40};
  auto pixel = [&](const Vec3& c) {
    const Vec3 p = v.K * c;
    return Vec2(p.x() / p.z(), p.y() / p.z());
  };
  EXPECT_NEAR((pixel(ObjectCentre(v)) - Vec2(129.5, 99.5)).norm(), 0, 1e-9);
  v.extra["t"] = {0.1, -0.05, -1.0};  // behind the camera: not used
  EXPECT_NEAR((pixel(ObjectCentre(v)) - Vec2(129.5, 99.5)).norm(), 0, 1e-9);
  v.extra["t"] = {0.1, -0.05, 1.5};
  EXPECT_NEAR((ObjectCentre(v) - Vec3(0.1, -0.05, 1.5)).norm(), 0, 1e-12);
  v.K(1, 1) = v.K(0, 0);  // the in-plane turn needs fx = fy (view_loader.h)
  v.inplane_deg = 30;
  // RotateInplane moves (du, dv) from the principal point to (c du - s dv, s du + c dv).
  const Vec2 before = pixel(Vec3(0.1, -0.05, 1.5));
  const Vec2 pp(v.K(0, 2), v.K(1, 2)), d = before - pp;
  const double c = std::cos(RadFromDeg(30)), s = std::sin(RadFromDeg(30));
  const Vec2 expected = pp + Vec2(c * d.x() - s * d.y(), s * d.x() + c * d.y());
  EXPECT_NEAR((pixel(ObjectCentre(v)) - expected).norm(), 0, 1e-9);
}

// The gallery's crops are the runner's: at the run's crop side the panel is MakeViewInput's crop,
// byte for byte, with its intrinsics; a smaller panel is that crop resized, its intrinsics scaled
// about pixel centres.
TEST(Gallery, CropsAreTheRunnersCrops) {
  TempDir dir;
  const PairList list = WriteRunnablePairList(dir.path(), 2);
  const PairView& v = list.pairs[1].query;
  const ViewInput in = MakeViewInput(DatasetRoot(list), v, 256, false);
  const GalleryCrop g = MakeGalleryCrop(DatasetRoot(list), v, 256);
  ASSERT_EQ(g.image.size(), in.crop.size());
  EXPECT_EQ(cv::norm(g.image, in.crop, cv::NORM_INF), 0);
  EXPECT_EQ(g.K, in.K_crop);
  // A run given another crop side (the baselines' crop_size option) is shown its own crop.
  const GalleryCrop small = MakeGalleryCrop(DatasetRoot(list), v, 96, 96);
  EXPECT_EQ(
      cv::norm(small.image, MakeViewInput(DatasetRoot(list), v, 96, false).crop, cv::NORM_INF), 0);
  const GalleryCrop half = MakeGalleryCrop(DatasetRoot(list), v, 128);
  EXPECT_EQ(half.image.cols, 128);
  const Vec3 c = half.centre;
  const Vec3 p256 = in.K_crop * c, p128 = half.K * c;
  EXPECT_NEAR(p128.x() / p128.z(), (p256.x() / p256.z() + 0.5) / 2 - 0.5, 1e-9);
  EXPECT_NEAR(p128.y() / p128.z(), (p256.y() / p256.z() + 0.5) / 2 - 0.5, 1e-9);
}

// Crafted errors: each method's best, median and worst pairs by error, ties by pair id (not by
// position in the list), and the pairs whose errors spread the most; the same whatever the order
// of the inputs; never more pairs than the list has.
TEST(Gallery, SelectionIsDeterministicAndPicksTheBestMedianWorstAndMostDisputedPairs) {
  TempDir dir;
  PairList list = MakeSyntheticPairList(7, {"a"}, 5);
  const std::vector<std::string> ids = {"g", "f", "e", "d", "c", "b", "a"};
  // Every pair the same views, so equal errors are equal to the bit (ties), as a method that
  // predicts the same rotation for two pairs of one geometry makes them.
  for (size_t i = 0; i < ids.size(); ++i) {
    list.pairs[i].reference = list.pairs[0].reference;
    list.pairs[i].query = list.pairs[0].query;
    FinalizePair(list.pairs[i]);
    list.pairs[i].id = ids[i];
  }
  list.name = "crafted";
  const fs::path lp = dir / "crafted.json";
  WritePairList(lp, list);
  list = ReadPairList(lp);
  //                      pair:  0   1   2   3   4   5   6
  const std::vector<double> a = {30, 10, 10, 50, 20, 40, 5};
  const std::vector<double> b = {100, 20, 20, 20, 20, 20, 20};
  const fs::path fa = WriteErrors(dir.path(), "alpha", list, lp, a);
  const fs::path fb = WriteErrors(dir.path(), "beta", list, lp, b);
  auto categories = [&](const std::vector<fs::path>& files, int n) {
    const Report r = BuildReport(LoadInputs(files, {}), Quick());
    std::map<std::string, std::vector<int>> by;  // "method kind" -> pairs
    for (const GalleryCategory& c : SelectGalleryPairs(r, r.sections.at(0), n))
      by[(c.run >= 0 ? r.inputs.runs[c.run].method + " " : std::string()) + c.kind] = c.pairs;
    return by;
  };
  const auto got = categories({fa, fb}, 2);
  const std::map<std::string, std::vector<int>> want = {
      // alpha sorted: 6 (5), 2 (10, "e"), 1 (10, "f"), 4, 0, 5, 3; the median two from (7-2)/2.
      {"alpha best", {6, 2}},
      {"alpha median", {1, 4}},
      {"alpha worst", {3, 5}},
      // beta: 100 on pair 0, 20 on the rest, ordered by id: "a" (6), "b" (5), ... "f" (1).
      {"beta best", {6, 5}},
      {"beta median", {4, 3}},
      {"beta worst", {0, 6}},
      // spreads 70, 10, 10, 30, 0, 20, 15.
      {"disagreement", {0, 3}},
  };
  EXPECT_EQ(got, want);
  EXPECT_EQ(categories({fb, fa}, 2), want);
  for (const auto& [kind, pairs] : categories({fa, fb}, 50)) EXPECT_EQ(pairs.size(), 7u) << kind;
  const auto one = categories({fa}, 1);
  EXPECT_EQ(one.size(), 3u);  // a single method: nothing to disagree on
  EXPECT_EQ(one.at("alpha median"), std::vector<int>{4});
}

struct Fixture {
  TempDir dir;
  PairList list;
  fs::path list_path;
  std::vector<fs::path> results;
  explicit Fixture(int pairs) {
    list = WriteRunnablePairList(dir.path(), pairs);
    list_path = dir / "pairs.json";
    std::vector<double> a, b;
    for (int i = 0; i < pairs; ++i) {
      a.push_back(5 + 17 * ((i * 5) % pairs));
      b.push_back(60 - 7 * i);
    }
    results = {WriteErrors(dir.path(), "alpha", list, list_path, a),
               WriteErrors(dir.path(), "beta", list, list_path, b)};
  }
  std::vector<std::string> Report(const fs::path& out, std::vector<std::string> extra) const {
    std::vector<std::string> args = {"report", "--no-plots", "--bootstrap", "10",
                                     "--out",  out.string(), "--results"};
    for (const fs::path& r : results) args.push_back(r.string());
    args.insert(args.end(), extra.begin(), extra.end());
    return args;
  }
};

// The page shows every tile and only tiles that exist, each at its own size; index.html links the
// page; two runs (inputs in another order) write the same bytes.
TEST(Gallery, ThePageLinksEveryTileAndRerunsWriteIdenticalFiles) {
  Fixture f(6);
  const fs::path out1 = f.dir / "out1", out2 = f.dir / "out2";
  const auto r1 = RunGrop(f.Report(out1, {"--gallery", "1", "--gallery-size", "64"}));
  ASSERT_EQ(r1.exit_code, 0) << r1.err;
  auto args2 = f.Report(out2, {"--gallery", "1", "--gallery-size", "64"});
  std::reverse(args2.end() - 6, args2.end() - 4);  // the two results files, swapped
  const auto r2 = RunGrop(args2);
  ASSERT_EQ(r2.exit_code, 0) << r2.err;
  EXPECT_EQ(ReadTree(out1), ReadTree(out2));

  const std::string page = ReadFile(out1 / "gallery.html");
  std::set<std::string> linked;
  const std::regex img(R"re(<img src="([^"]+)" width="(\d+)" height="(\d+)")re");
  for (auto it = std::sregex_iterator(page.begin(), page.end(), img); it != std::sregex_iterator();
       ++it) {
    const std::string file = (*it)[1];
    linked.insert(file);
    const cv::Mat tile = cv::imread((out1 / file).string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(tile.empty()) << file;
    EXPECT_EQ(tile.cols, std::stoi((*it)[2])) << file;
    EXPECT_EQ(tile.rows, std::stoi((*it)[3])) << file;
    EXPECT_EQ(tile.channels(), 3);
  }
  std::set<std::string> tiles;
  for (const auto& e : fs::recursive_directory_iterator(out1 / "gallery"))
    if (e.is_regular_file()) tiles.insert(fs::relative(e.path(), out1).string());
  EXPECT_EQ(linked, tiles);
  // 2 methods x 3 categories + the disagreement, one pair each, 6 pairs in all: at most 6 tiles,
  // and at least the two methods' best and worst, which differ here.
  EXPECT_GE(tiles.size(), 3u);
  EXPECT_LE(tiles.size(), 6u);
  // Panels: reference, query, one per method, each 64 wide with a 2-pixel gap.
  const cv::Mat any = cv::imread((out1 / *tiles.begin()).string());
  EXPECT_EQ(any.cols, 4 * 64 + 5 * 2);
  EXPECT_NE(ReadFile(out1 / "index.html").find("<a href=\"gallery.html\">Gallery</a>"),
            std::string::npos);
  for (const char* label :
       {"Best pairs of alpha", "Median pairs of beta", "Worst pairs of beta", "disagree most"})
    EXPECT_NE(page.find(label), std::string::npos) << label;

  // In a real browser every tile decodes (skipped without chromium).
  for (const char* chromium : {"/usr/bin/chromium", "/usr/bin/chromium-browser"}) {
    if (!fs::exists(chromium)) continue;
    const fs::path dom = f.dir / "dom.html";
    const std::string cmd =
        std::string(chromium) +
        " --headless --no-sandbox --disable-gpu --disable-background-networking "
        "--disable-component-update --disable-sync --no-first-run --virtual-time-budget=5000 "
        "--user-data-dir=" +
        (f.dir / "profile").string() + " --dump-dom 'file://" + (out1 / "gallery.html").string() +
        "' > '" + dom.string() + "' 2> /dev/null";
    ASSERT_EQ(std::system(cmd.c_str()), 0);
    const std::string d = ReadFile(dom);
    // Each tile is shown once per category that chose its pair: 7 categories, one pair each.
    EXPECT_NE(d.find("data-images-total=\"7\""), std::string::npos) << d.substr(0, 300);
    EXPECT_NE(d.find("data-images-loaded=\"7\""), std::string::npos);
    break;
  }

  // Without --gallery: no page, no tiles, no link.
  const fs::path plain = f.dir / "plain";
  ASSERT_EQ(RunGrop(f.Report(plain, {})).exit_code, 0);
  EXPECT_FALSE(fs::exists(plain / "gallery.html"));
  EXPECT_FALSE(fs::exists(plain / "gallery"));
  EXPECT_EQ(ReadFile(plain / "index.html").find("gallery.html"), std::string::npos);
}

bool EmptyOrMissing(const fs::path& dir) {
  return !fs::exists(dir) || fs::is_empty(dir);
}

// A gallery size below 1 (exit 2), a missing image (exit 1, naming it) and results made on another
// list (exit 1): one line each, and nothing written.
TEST(Gallery, BadInputFailsWithOneLineAndWritesNothing) {
  Fixture f(3);
  for (const char* bad : {"0", "-2"}) {
    const fs::path out = f.dir / (std::string("size") + bad);
    const auto r = RunGrop(f.Report(out, {"--gallery", bad}));
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(testing::CountLines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(std::string("--gallery ") + bad), std::string::npos) << r.err;
    EXPECT_TRUE(EmptyOrMissing(out));
  }
  {
    const fs::path out = f.dir / "panel";
    const auto r = RunGrop(f.Report(out, {"--gallery", "1", "--gallery-size", "8"}));
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find("--gallery-size 8"), std::string::npos) << r.err;
    EXPECT_TRUE(EmptyOrMissing(out));
  }
  {
    // 3 pairs, 3 per category: every pair is drawn, so every image is needed.
    const fs::path image = f.dir / f.list.pairs[2].query.image;
    ASSERT_TRUE(fs::remove(image));
    const fs::path out = f.dir / "missing";
    const auto r = RunGrop(f.Report(out, {"--gallery", "3"}));
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_EQ(testing::CountLines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(f.list.pairs[2].query.image), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("gallery of \"synthetic-test\", pair \""), std::string::npos) << r.err;
    EXPECT_TRUE(EmptyOrMissing(out));
    // Without the gallery the report needs no image.
    EXPECT_EQ(RunGrop(f.Report(f.dir / "no-gallery", {})).exit_code, 0);
  }
  {
    // Results whose provenance names another list than the one at its path.
    const PairList other = MakeSyntheticPairList(3, {"cat"}, 99);
    Json prov = Json::parse(ReadFile(ProvenancePath(f.results[0])));
    prov["pairs"]["sha256"] = other.sha256;
    WriteFileAtomic(ProvenancePath(f.results[0]), prov.dump());
    const fs::path out = f.dir / "other";
    const auto r = RunGrop(f.Report(out, {"--gallery", "1"}));
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_EQ(testing::CountLines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find("another pair list"), std::string::npos) << r.err;
    EXPECT_TRUE(EmptyOrMissing(out));
  }
}

// A published gallery (reports/leaderboard/gallery-NAME/: gallery.html and gallery/) is what
// `grop report --gallery N --gallery-size S` makes of its published results, byte for byte, as
// docs/gallery.md's commands made it. Skipped when the list's images are absent (the LM-O images
// are in ../shared/data; the GROP-Synth renders in data/grop-synth/, made by grop make-pairs).
void ExpectPublishedGallery(const std::string& list_name, const fs::path& results_dir,
                            const std::string& folder, int n, int size) {
  const fs::path root = GROP_SOURCE_DIR;
  const fs::path list_path = root / "pairs/lists" / (list_name + ".json");
  const PairList list = ReadPairList(list_path);
  const fs::path probe = DatasetRoot(list) / list.pairs.at(0).reference.image;
  if (!fs::exists(probe)) GTEST_SKIP() << probe << " is absent: the gallery needs the images";
  std::vector<std::string> args = {
      "report",    "--pairs",         list_path.string(), "--no-plots",         "--bootstrap", "10",
      "--gallery", std::to_string(n), "--gallery-size",   std::to_string(size), "--results"};
  std::vector<std::string> csvs;
  for (const auto& e : fs::directory_iterator(root / results_dir))
    if (e.path().extension() == ".csv") csvs.push_back(e.path().string());
  std::sort(csvs.begin(), csvs.end());
  ASSERT_FALSE(csvs.empty());
  args.insert(args.end(), csvs.begin(), csvs.end());
  TempDir tmp;
  args.insert(args.end(), {"--out", tmp.path().string()});
  const auto r = RunGrop(args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto gallery_files = [](const fs::path& dir) {
    std::map<std::string, std::string> out;
    for (const auto& [rel, bytes] : ReadTree(dir))
      if (rel == "gallery.html" || rel.rfind("gallery/", 0) == 0) out[rel] = bytes;
    return out;
  };
  const auto made = gallery_files(tmp.path());
  const auto published = gallery_files(root / "reports/leaderboard" / folder);
  ASSERT_GT(made.size(), 1u);
  std::set<std::string> names_made, names_published;
  for (const auto& [rel, bytes] : made) names_made.insert(rel);
  for (const auto& [rel, bytes] : published) names_published.insert(rel);
  ASSERT_EQ(names_made, names_published) << folder << " has other files than grop report makes";
  for (const auto& [rel, bytes] : made)
    EXPECT_TRUE(bytes == published.at(rel)) << folder << "/" << rel << " differs from what the "
                                            << "published results give (docs/gallery.md)";
}

TEST(PublishedGallery, TheLmoGalleryIsWhatItsPublishedResultsGive) {
  ExpectPublishedGallery("lmo-mini", "reports/leaderboard/lmo-mini", "gallery-lmo-mini", 1, 128);
}

TEST(PublishedGallery, TheGropSynthMiniGalleryIsWhatItsPublishedResultsGive) {
  ExpectPublishedGallery("grop-synth-mini", "reports/leaderboard/gallery-grop-synth-mini/results",
                         "gallery-grop-synth-mini", 2, 128);
}

}  // namespace
}  // namespace grop::reports
