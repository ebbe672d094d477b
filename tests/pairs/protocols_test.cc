#include "pairs/protocols.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "grop/error.h"
#include "grop/files.h"
#include "grop/random.h"
#include "test_util.h"

namespace grop::pairs {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

Dataset LmoMini() {
  BopLoadOptions o;
  o.root = testing::SharedDataDir() / "lmo-mini";
  o.scenes = {2};
  return LoadBop(o);
}

// In-plane-free rotation written out independently of the library: R = Rz(a) Rx(b) Rz(c) with
// b = acos(R22), c = atan2(R20, R21); the in-plane-free rotation is Rx(b) Rz(c).
Mat3 FreeOf(const Mat3& r) {
  const double b = std::acos(std::clamp(r(2, 2), -1.0, 1.0)), c = std::atan2(r(2, 0), r(2, 1));
  Mat3 rx, rz;
  rx << 1, 0, 0, 0, std::cos(b), -std::sin(b), 0, std::sin(b), std::cos(b);
  rz << std::cos(c), -std::sin(c), 0, std::sin(c), std::cos(c), 0, 0, 0, 1;
  return rx * rz;
}

TEST(LinemodProtocol, LmoPairsFollowTheRules) {
  if (testing::SharedDataDir().empty()) GTEST_SKIP() << "../shared/data is absent";
  const Dataset d = LmoMini();
  LinemodOptions o;
  o.protocol = "lmo";
  o.pairs_per_object = 100;
  const PairList list = MakeLinemodPairs(d, o);
  EXPECT_EQ(list.averaging, Averaging::kPerObject);
  std::map<std::string, int> per_object;
  for (const auto& p : list.pairs) {
    ++per_object[p.object];
    const double a = DegFromRad(std::acos(std::clamp(
        ((FreeOf(p.reference.R).transpose() * FreeOf(p.query.R)).trace() - 1) / 2, -1.0, 1.0)));
    EXPECT_LT(a, 90.0) << p.id;
    EXPECT_NE(p.reference.image + p.reference.extra.dump(), p.query.image + p.query.extra.dump());
    // Ground truth from the full rotations.
    EXPECT_LT((p.R_gt - p.query.R * p.reference.R.transpose()).cwiseAbs().maxCoeff(), 1e-12);
    // Boxes: the square of the visible box, clipped to the image.
    const Box& b = p.query.bbox;
    const bool at_border = b.x == 0 || b.y == 0 || b.x + b.w == 640 || b.y + b.h == 480;
    if (!at_border) {
      EXPECT_NEAR(b.w, b.h, 1e-9) << p.id;
    }
    EXPECT_LE(p.query.bbox.x + p.query.bbox.w, 640.0);
  }
  EXPECT_EQ(per_object,
            (std::map<std::string, int>{{"cat", 100}, {"driller", 100}, {"duck", 100}}));
  // Some ground-truth angles exceed 90: selection ignores in-plane angles (PROTOCOL.md).
  double max_gt = 0;
  for (const auto& p : list.pairs) max_gt = std::max(max_gt, p.angle_deg);
  EXPECT_GT(max_gt, 90.0);
}

TEST(LinemodProtocol, SameSeedSameBytesAndAnotherSeedAnotherDraw) {
  if (testing::SharedDataDir().empty()) GTEST_SKIP() << "../shared/data is absent";
  const Dataset d = LmoMini();
  LinemodOptions o;
  o.protocol = "lmo";
  o.pairs_per_object = 40;
  PairList a = MakeLinemodPairs(d, o), b = MakeLinemodPairs(d, o);
  EXPECT_EQ(SerializePairList(a), SerializePairList(b));
  o.seed = 1;
  PairList c = MakeLinemodPairs(d, o);
  EXPECT_NE(SerializePairList(c), SerializePairList(a));
  int shared = 0;
  for (const auto& p : c.pairs) shared += a.IndexOf(p.id) >= 0;
  EXPECT_LT(shared, 120);
}

TEST(LinemodProtocol, ErrorsSayWhatIsWrong) {
  if (testing::SharedDataDir().empty()) GTEST_SKIP() << "../shared/data is absent";
  const Dataset d = LmoMini();
  LinemodOptions o;
  o.protocol = "lmo";
  o.pairs_per_object = 100000;
  try {
    MakeLinemodPairs(d, o);
    ADD_FAILURE();
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("has only"), std::string::npos) << e.what();
  }
  o.pairs_per_object = 10;
  o.objects = {"benchvise"};
  EXPECT_THROW(MakeLinemodPairs(d, o), UsageError);
}

TEST(JitterVariants, ShareIdsAndGroundTruthAndDifferOnlyInBoxes) {
  if (testing::SharedDataDir().empty()) GTEST_SKIP() << "../shared/data is absent";
  LinemodOptions o;
  o.protocol = "lmo";
  o.pairs_per_object = 30;
  const PairList base = MakeLinemodPairs(LmoMini(), o);
  const PairList j1 = JitterVariant(base, 0.1), j3 = JitterVariant(base, 0.3);
  ASSERT_EQ(j1.pairs.size(), base.pairs.size());
  int moved = 0;
  for (size_t i = 0; i < base.pairs.size(); ++i) {
    const Pair &b = base.pairs[i], &p = j3.pairs[i];
    EXPECT_EQ(p.id, b.id);
    EXPECT_EQ(p.R_gt, b.R_gt);
    EXPECT_EQ(p.reference.R, b.reference.R);
    EXPECT_EQ(p.query.image, b.query.image);
    moved += !(p.query.bbox == b.query.bbox);
    // The same uniforms at every level: a larger level moves the centre further.
    const double d1 = std::hypot(j1.pairs[i].query.bbox.cx() - b.query.bbox.cx(),
                                 j1.pairs[i].query.bbox.cy() - b.query.bbox.cy());
    const double d3 =
        std::hypot(p.query.bbox.cx() - b.query.bbox.cx(), p.query.bbox.cy() - b.query.bbox.cy());
    EXPECT_LE(d1, d3 + 1.0) << b.id;  // up to clipping
  }
  EXPECT_GT(moved, static_cast<int>(base.pairs.size()) * 9 / 10);
  EXPECT_EQ(j3.protocol["jitter"], 0.3);
  EXPECT_THROW(JitterVariant(j3, 0.1), UsageError);
}

// A view folder as `grop render` writes it: RGBA images of a textured cube, views.json.
void WriteRenderFolder(const fs::path& dir, int views, uint64_t seed) {
  fs::create_directories(dir);
  Rng rng(seed);
  Mat3 K;
  K << 140, 0, 63.5, 0, 140, 63.5, 0, 0, 1;
  Json vs = Json::array();
  for (int v = 0; v < views; ++v) {
    const Mat3 R = RandomRotation(rng);
    const Vec3 t(0, 0, 2);
    cv::Mat img(128, 128, CV_8UC4, cv::Scalar(0, 0, 0, 0));
    std::vector<cv::Point> hull;
    for (int k = 0; k < 8; ++k) {
      const Vec3 p((k & 1) ? 0.3 : -0.3, (k & 2) ? 0.2 : -0.2, (k & 4) ? 0.25 : -0.25);
      const Vec3 c = K * (R * p + t);
      hull.emplace_back(cvRound(c.x() / c.z()), cvRound(c.y() / c.z()));
    }
    std::vector<cv::Point> h;
    cv::convexHull(hull, h);
    cv::fillConvexPoly(img, h, cv::Scalar(50, 100, 200, 255));
    char name[16];
    std::snprintf(name, sizeof name, "%03d.png", v);
    cv::imwrite((dir / name).string(), img);
    vs.push_back(
        {{"image", name}, {"K", JsonFromMat3(K)}, {"R", JsonFromMat3(R)}, {"t", {0, 0, 2}}});
  }
  testing::WriteText(
      dir / "views.json",
      Json({{"views", vs}, {"normalization", {{"scale", 1}, {"center", {0, 0, 0}}}}}).dump());
}

TEST(ObjaverseProtocol, PairsSplitsInplaneAndBoxes) {
  TempDir tmp;
  for (int o = 0; o < 5; ++o) WriteRenderFolder(tmp / ("obj" + std::to_string(o)), 8, 10 + o);
  const Dataset d = LoadRenderFolders(tmp.path());
  ASSERT_EQ(d.objects.size(), 5u);
  ObjaverseOptions o;
  o.test_objects = 2;
  const PairList list = MakeObjaversePairs(d, o);
  EXPECT_EQ(list.averaging, Averaging::kPooled);
  EXPECT_EQ(list.Objects(), (std::vector<std::string>{"obj3", "obj4"}));  // the last two
  int self = 0, rotated = 0;
  for (const auto& p : list.pairs) {
    const Mat3 q_before = RotZ(RadFromDeg(p.query.inplane_deg)).transpose() * p.query.R;
    EXPECT_LT(GeodesicAngleDeg(p.reference.R, q_before), 90.0);
    self += p.reference.image == p.query.image;
    rotated += p.query.inplane_deg != 0;
    EXPECT_GE(p.query.inplane_deg, -180);
    EXPECT_LT(p.query.inplane_deg, 180);
    // The query's box encloses the rotated object: its projected cube centre lies inside.
    const Vec3 c = p.query.K * (p.query.R * Vec3::Zero() +
                                RotZ(RadFromDeg(p.query.inplane_deg)) * Vec3(0, 0, 2));
    EXPECT_GT(c.x() / c.z() + 0.5, p.query.bbox.x) << p.id;
    EXPECT_LT(c.x() / c.z() + 0.5, p.query.bbox.x + p.query.bbox.w) << p.id;
  }
  EXPECT_EQ(self, 16);  // every view with itself, 8 per object
  EXPECT_EQ(rotated, static_cast<int>(list.pairs.size()));
  o.split = "train";
  o.max_pairs = 20;
  const PairList train = MakeObjaversePairs(d, o);
  EXPECT_EQ(train.pairs.size(), 20u);
  for (const auto& p : train.pairs) {
    EXPECT_EQ(p.query.inplane_deg, 0.0);
    EXPECT_TRUE(p.object == "obj0" || p.object == "obj1" || p.object == "obj2");
  }
  o.max_pairs = 100000;
  EXPECT_THROW(MakeObjaversePairs(d, o), UsageError);
}

TEST(ObjaverseProtocol, BackgroundsAreSeededPerPair) {
  TempDir tmp;
  for (int o = 0; o < 2; ++o) WriteRenderFolder(tmp / "data" / ("obj" + std::to_string(o)), 4, o);
  fs::create_directories(tmp / "bg");
  for (int i = 0; i < 5; ++i)
    cv::imwrite((tmp / "bg" / (std::to_string(i) + ".jpg")).string(),
                cv::Mat(64, 64, CV_8UC3, cv::Scalar(i * 40, 20, 200 - i * 30)));
  ObjaverseOptions o;
  o.test_objects = -1;
  o.backgrounds = (tmp / "bg").string();
  const Dataset d = LoadRenderFolders(tmp / "data");
  PairList a = MakeObjaversePairs(d, o), b = MakeObjaversePairs(d, o);
  EXPECT_EQ(SerializePairList(a), SerializePairList(b));
  std::set<std::string> used;
  for (const auto& p : a.pairs) {
    const std::string bg = p.query.extra.at("background").at("image");
    EXPECT_TRUE(fs::exists(d.root / bg)) << bg;
    used.insert(bg);
  }
  EXPECT_GT(used.size(), 2u);
}

// The sanity lists' rule (self_pairs_only): each view with itself, the query turned in-plane, so
// the ground truth is the turn itself.
void ExpectTurnedSelfPairs(const PairList& list) {
  for (const auto& p : list.pairs) {
    EXPECT_EQ(p.reference.image, p.query.image) << p.id;
    const Mat3 q_before = RotZ(RadFromDeg(p.query.inplane_deg)).transpose() * p.query.R;
    EXPECT_LT((q_before - p.reference.R).cwiseAbs().maxCoeff(), 1e-9) << p.id;
    EXPECT_LT((p.R_gt - RotZ(RadFromDeg(p.query.inplane_deg))).cwiseAbs().maxCoeff(), 1e-9) << p.id;
    EXPECT_NEAR(p.angle_deg, std::abs(p.query.inplane_deg), 1e-9) << p.id;
    EXPECT_EQ(p.reference.inplane_deg, 0.0);
    EXPECT_GE(p.query.inplane_deg, -180);
    EXPECT_LT(p.query.inplane_deg, 180);
  }
}

TEST(ObjaverseProtocol, SelfPairsOnlyPairsEachViewWithItselfTurnedInPlane) {
  TempDir tmp;
  for (int o = 0; o < 3; ++o) WriteRenderFolder(tmp / ("obj" + std::to_string(o)), 6, 20 + o);
  const Dataset d = LoadRenderFolders(tmp.path());
  ObjaverseOptions o;
  o.test_objects = -1;
  const PairList full = MakeObjaversePairs(d, o);
  o.self_pairs_only = true;
  const PairList sanity = MakeObjaversePairs(d, o);
  ASSERT_EQ(sanity.pairs.size(), 18u);  // 3 objects x 6 views
  ExpectTurnedSelfPairs(sanity);
  EXPECT_EQ(sanity.protocol.at("self_pairs_only"), true);
  // Lists made without the option do not carry the field (their bytes are unchanged).
  EXPECT_FALSE(full.protocol.contains("self_pairs_only"));
  // The same pairs as the full list's self pairs: same angles, boxes and views.
  int turned = 0;
  for (const auto& p : sanity.pairs) {
    const int i = full.IndexOf(p.id);
    ASSERT_GE(i, 0) << p.id;
    EXPECT_EQ(PairsToJson({p}), PairsToJson({full.pairs[i]})) << p.id;
    turned += std::abs(p.query.inplane_deg) > 1;
  }
  EXPECT_GE(turned, 16);
}

TEST(ObjaverseProtocol, SelfPairsOnlyIsSeeded) {
  TempDir tmp;
  for (int o = 0; o < 2; ++o) WriteRenderFolder(tmp / ("obj" + std::to_string(o)), 5, 30 + o);
  const Dataset d = LoadRenderFolders(tmp.path());
  ObjaverseOptions o;
  o.test_objects = -1;
  o.self_pairs_only = true;
  PairList a = MakeObjaversePairs(d, o), b = MakeObjaversePairs(d, o);
  const std::string text = SerializePairList(a);
  EXPECT_EQ(text, SerializePairList(b));
  EXPECT_EQ(a.sha256, b.sha256);
  o.seed = 1;
  PairList c = MakeObjaversePairs(d, o);
  EXPECT_NE(SerializePairList(c), text);
  EXPECT_NE(c.sha256, a.sha256);
  ASSERT_EQ(c.pairs.size(), a.pairs.size());
  int differ = 0;
  for (size_t i = 0; i < a.pairs.size(); ++i)
    differ += a.pairs[i].query.inplane_deg != c.pairs[i].query.inplane_deg;
  EXPECT_EQ(differ, static_cast<int>(a.pairs.size()));
  ExpectTurnedSelfPairs(c);
}

// The published sanity list (`grop make-pairs` writes it; pairs/README.md has its hash).
TEST(ObjaverseProtocol, PublishedSanityListIsTurnedSelfPairsOfEveryTestView) {
  const fs::path file = fs::path(GROP_SOURCE_DIR) / "pairs/lists/grop-synth-inplane.json";
  if (!fs::exists(file)) GTEST_SKIP() << file << " is absent (grop make-pairs writes it)";
  const PairList list = ReadPairList(file);
  EXPECT_EQ(list.pairs.size(), 1536u);
  EXPECT_EQ(list.Objects().size(), 128u);
  EXPECT_EQ(list.protocol.at("self_pairs_only"), true);
  EXPECT_EQ(list.protocol.at("seed"), 0);
  ExpectTurnedSelfPairs(list);
}

TEST(Subset, KeepsEveryObjectAndIsSeeded) {
  const PairList base = testing::MakeSyntheticPairList(300, {"a", "b", "c"}, 1);
  const PairList s = SubsetPerObject(base, 4, 7, "mini");
  EXPECT_EQ(s.pairs.size(), 12u);
  EXPECT_EQ(s.Objects().size(), 3u);
  PairList s2 = SubsetPerObject(base, 4, 7, "mini");
  PairList s1 = s;
  EXPECT_EQ(SerializePairList(s1), SerializePairList(s2));
}

}  // namespace
}  // namespace grop::pairs
