// The capture protocol (pairs/capture.h) on captures rendered by GROP's renderer and written as
// COLMAP (text, binary) and transforms.json: the lists' ground truth against the renders' poses,
// undistortion against the pinhole renders, and bad input.
#include "pairs/capture.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "capture_test_util.h"
#include "grop/error.h"
#include "grop/files.h"
#include "test_util.h"

namespace grop::pairs {
namespace {

namespace fs = std::filesystem;
using grop::testing::TempDir;
using grop::testing::WriteText;
using testing::RenderCapture;
using testing::RenderedCapture;

const RenderedCapture& Capture() {
  static const RenderedCapture c = RenderCapture();
  return c;
}

const std::vector<double> kDist = {-0.35, 0.1, 0.004, -0.003};

size_t IndexOf(const RenderedCapture& c, const std::string& name) {
  return std::find(c.names.begin(), c.names.end(), name) - c.names.begin();
}

double MaxAbs(const Mat3& a, const Mat3& b) {
  return (a - b).cwiseAbs().maxCoeff();
}

// Every pair's views and ground truth are the renders' (image names are the pair id's parts).
void ExpectRenderPoses(const PairList& list, const RenderedCapture& c, double tol) {
  ASSERT_FALSE(list.pairs.empty());
  for (const Pair& p : list.pairs) {
    const std::string rest = p.id.substr(p.object.size() + 1);
    const std::string rn = rest.substr(0, rest.find(':')), qn = rest.substr(rest.find(':') + 1);
    // The names are the model's: "000.png" (COLMAP), "images/000.png" (transforms.json).
    const size_t r = IndexOf(c, fs::path(rn).filename().string());
    const size_t q = IndexOf(c, fs::path(qn).filename().string());
    ASSERT_LT(r, c.names.size()) << p.id;
    ASSERT_LT(q, c.names.size()) << p.id;
    EXPECT_NE(r, q);
    EXPECT_LT(MaxAbs(p.reference.R, c.R[r]), tol) << p.id;
    EXPECT_LT(MaxAbs(p.query.R, c.R[q]), tol) << p.id;
    EXPECT_LT(MaxAbs(p.R_gt, c.R[q] * c.R[r].transpose()), tol) << p.id;
    EXPECT_LT(MaxAbs(p.reference.K, c.K), 1e-9) << p.id;
    EXPECT_LT(GeodesicAngleDeg(c.R[q], c.R[r]), 90.0) << p.id;
    // The box: around the object (the origin projects inside it).
    const Vec3 o = c.K * c.t[q];
    const double u = o.x() / o.z() + 0.5, v = o.y() / o.z() + 0.5;
    EXPECT_GT(u, p.query.bbox.x) << p.id;
    EXPECT_LT(u, p.query.bbox.x + p.query.bbox.w) << p.id;
    EXPECT_GT(v, p.query.bbox.y) << p.id;
    EXPECT_LT(v, p.query.bbox.y + p.query.bbox.h) << p.id;
  }
}

TEST(CaptureProtocol, ColmapTextListHasTheRendersPoses) {
  TempDir dir;
  testing::WriteImages(Capture(), dir.path());
  testing::WriteColmapText(Capture(), dir / "sparse/0");
  CaptureOptions o;
  o.root = dir.path();
  const PairList list = MakeCapturePairs(o);
  ExpectRenderPoses(list, Capture(), 1e-12);
  EXPECT_EQ(list.protocol.at("source").at("format"), "colmap-text");
  EXPECT_EQ(list.protocol.at("region").at("kind"), "sphere");
  // The cameras all look at the origin: the point nearest their axes is it.
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(list.protocol.at("region").at("center")[i].get<double>(), 0.0, 1e-9);
  // Pinhole: the original images, no cache.
  EXPECT_EQ(list.pairs[0].reference.image.substr(0, 7), "images/");
  EXPECT_FALSE(fs::exists(dir / "grop"));
  // Every ordered pair of different views below 90 degrees (fewer than 1000).
  int expected = 0;
  for (size_t i = 0; i < Capture().R.size(); ++i)
    for (size_t j = 0; j < Capture().R.size(); ++j)
      expected += i != j && GeodesicAngleDeg(Capture().R[i], Capture().R[j]) < 90;
  EXPECT_EQ(static_cast<int>(list.pairs.size()), expected);
}

TEST(CaptureProtocol, TransformsJsonListHasTheRendersPoses) {
  TempDir dir;
  testing::WriteImages(Capture(), dir.path());
  testing::WriteTransformsJson(Capture(), dir / "transforms.json");
  CaptureOptions o;
  o.root = dir.path();
  const PairList list = MakeCapturePairs(o);
  ExpectRenderPoses(list, Capture(), 1e-12);
  EXPECT_EQ(list.protocol.at("source").at("format"), "nerf-transforms");
}

TEST(CaptureProtocol, ColmapBinaryAndTextGiveTheSameList) {
  TempDir dir;
  testing::WriteImages(Capture(), dir.path());
  testing::WriteColmapText(Capture(), dir / "text");
  testing::WriteColmapBinary(Capture(), dir / "bin");
  CaptureOptions o;
  o.root = dir.path();
  o.model = "text";
  PairList text = MakeCapturePairs(o);
  o.model = "bin";
  PairList bin = MakeCapturePairs(o);
  ExpectRenderPoses(bin, Capture(), 1e-12);
  SerializePairList(text);
  SerializePairList(bin);
  EXPECT_EQ(text.sha256, bin.sha256);
  EXPECT_EQ(text.protocol.at("source").at("format"), "colmap-text");
  EXPECT_EQ(bin.protocol.at("source").at("format"), "colmap-binary");
  // --model may name one of the model's files.
  o.model = "text/images.txt";
  PairList by_file = MakeCapturePairs(o);
  SerializePairList(by_file);
  EXPECT_EQ(by_file.sha256, text.sha256);
}

TEST(CaptureProtocol, SameInputSameBytesAndSeedDrawsTheSubset) {
  TempDir dir;
  testing::WriteImages(Capture(), dir.path());
  testing::WriteColmapBinary(Capture(), dir / "sparse/0");
  CaptureOptions o;
  o.root = dir.path();
  PairList a = MakeCapturePairs(o), b = MakeCapturePairs(o);
  EXPECT_EQ(SerializePairList(a), SerializePairList(b));
  o.max_pairs = 3;
  PairList s1 = MakeCapturePairs(o);
  ASSERT_EQ(s1.pairs.size(), 3u);
  for (const Pair& p : s1.pairs) EXPECT_GE(a.IndexOf(p.id), 0) << p.id;
  o.exact = true;
  o.max_pairs = 100000;
  EXPECT_THROW(MakeCapturePairs(o), UsageError);
}

TEST(CaptureProtocol, UndistortionBringsTheDistortedRendersBack) {
  TempDir dir;
  // Closer, so that the object reaches where the distortion moves pixels by a few.
  static const RenderedCapture c = RenderCapture(6, 96, 72, 1.5);
  testing::WriteImages(c, dir.path(), kDist);
  testing::WriteColmapText(c, dir / "sparse/0", kDist);
  CaptureOptions o;
  o.root = dir.path();
  const PairList list = MakeCapturePairs(o);
  ExpectRenderPoses(list, c, 1e-12);
  EXPECT_EQ(list.protocol.at("undistorted_views"), c.names.size());
  // Each view's image is the undistorted one in the cache, close to the pinhole render; the
  // distorted original is much further from it.
  for (const Pair& p : list.pairs) {
    const size_t q = IndexOf(c, fs::path(p.query.image).filename().string());
    ASSERT_LT(q, c.names.size()) << p.query.image;
    EXPECT_EQ(p.query.image, "grop/undistorted/" + c.names[q]);
    EXPECT_EQ(p.query.extra.value("source_image", ""), "images/" + c.names[q]);
    const cv::Mat und = cv::imread((dir / p.query.image).string(), cv::IMREAD_COLOR);
    const cv::Mat dis = cv::imread((dir / "images" / c.names[q]).string(), cv::IMREAD_COLOR);
    ASSERT_EQ(und.size(), c.images[q].size());
    // Blurred (two resamplings blur the texture; the distortion moves it), inside a margin (the
    // corners of the undistorted image see beyond the distorted one).
    const cv::Rect inner(c.width / 8, c.height / 8, c.width * 3 / 4, c.height * 3 / 4);
    const auto blurred = [&](const cv::Mat& m) {
      cv::Mat b, g;
      cv::cvtColor(m, g, cv::COLOR_BGR2GRAY);
      cv::GaussianBlur(g, b, cv::Size(7, 7), 2.0);
      b.convertTo(b, CV_32F);
      return cv::Mat(b(inner));
    };
    const cv::Mat ref = blurred(c.images[q]);
    const double e_und = cv::norm(blurred(und), ref, cv::NORM_L1) / ref.total();
    const double e_dis = cv::norm(blurred(dis), ref, cv::NORM_L1) / ref.total();
    EXPECT_LT(e_und, 1.0) << p.query.image;
    EXPECT_GT(e_dis, 3 * e_und) << p.query.image;
  }
}

TEST(CaptureProtocol, RerunReusesTheUndistortedImagesAndWritesTheSameBytes) {
  TempDir dir;
  testing::WriteImages(Capture(), dir.path(), kDist);
  testing::WriteTransformsJson(Capture(), dir / "transforms.json", kDist);
  CaptureOptions o;
  o.root = dir.path();
  PairList a = MakeCapturePairs(o);
  const auto before = grop::testing::ReadTree(dir / "grop");
  // transforms.json's names are its file paths: images/NAME.
  const fs::path one = dir / "grop/undistorted/images" / Capture().names[0];
  const auto t0 = fs::last_write_time(one);
  PairList b = MakeCapturePairs(o);
  EXPECT_EQ(SerializePairList(a), SerializePairList(b));
  EXPECT_EQ(grop::testing::ReadTree(dir / "grop"), before);
  EXPECT_EQ(fs::last_write_time(one), t0);  // reused, not written again
  // A changed source image is undistorted again.
  cv::Mat img = cv::imread((dir / "images" / Capture().names[0]).string());
  img(cv::Rect(40, 30, 8, 8)) = cv::Scalar(1, 2, 3);
  cv::imwrite((dir / "images" / Capture().names[0]).string(), img);
  MakeCapturePairs(o);
  EXPECT_NE(ReadFile(one), before.at("undistorted/images/" + Capture().names[0]));
}

TEST(CaptureProtocol, UndistortedImagesOfPathsOutsideTheRootStayInTheCache) {
  TempDir dir;
  const fs::path root = dir / "cap";
  testing::WriteImages(Capture(), dir / "elsewhere", kDist);
  testing::WriteTransformsJson(Capture(), root / "transforms.json", kDist);
  Json doc = Json::parse(ReadFile(root / "transforms.json"));
  for (auto& f : doc["frames"])
    f["file_path"] = "../elsewhere/" + f["file_path"].get<std::string>();
  WriteText(root / "transforms.json", doc.dump());
  CaptureOptions o;
  o.root = root;
  const PairList list = MakeCapturePairs(o);
  EXPECT_EQ(list.pairs[0].reference.image.substr(0, 26), "grop/undistorted/__/elsewh");
  EXPECT_EQ(list.pairs[0].reference.extra.at("source_image").get<std::string>().substr(0, 13),
            "../elsewhere/");
  // Every image file is the capture's own or under the cache.
  for (const auto& e : fs::recursive_directory_iterator(dir.path())) {
    const std::string p = e.path().string();
    if (e.path().extension() == ".png") {
      EXPECT_TRUE(p.find("/cap/grop/undistorted/") != std::string::npos ||
                  p.find("/elsewhere/images/") != std::string::npos)
          << p;
    }
  }
}

TEST(CaptureProtocol, RegionFromOptionsAndMasks) {
  TempDir dir;
  const RenderedCapture& c = Capture();
  testing::WriteImages(c, dir.path());
  testing::WriteColmapText(c, dir / "sparse/0");
  CaptureOptions o;
  o.root = dir.path();
  o.box = std::array<double, 6>{-0.5, -0.5, -0.5, 0.5, 0.5, 0.5};
  const PairList boxed = MakeCapturePairs(o);
  EXPECT_EQ(boxed.protocol.at("region").at("kind"), "box");
  // The unit box holds the object: its projection holds the mask's box.
  fs::create_directories(dir / "masks");
  for (size_t i = 0; i < c.names.size(); ++i)
    cv::imwrite((dir / "masks" / c.names[i]).string(), c.masks[i]);
  o.box.reset();
  const PairList masked = MakeCapturePairs(o);
  EXPECT_EQ(masked.protocol.at("region").at("kind"), "masks");
  ASSERT_EQ(masked.pairs.size(), boxed.pairs.size());
  for (size_t i = 0; i < masked.pairs.size(); ++i) {
    const Box m = *MaskBoundingBox(c.masks[IndexOf(c, masked.pairs[i].query.image.substr(7))]);
    const Box& b = masked.pairs[i].query.bbox;
    EXPECT_EQ(b, SquareBox(m, c.width, c.height)) << masked.pairs[i].id;
    const Box big = boxed.pairs[i].query.extra.contains("object_bbox")
                        ? Box{boxed.pairs[i].query.extra["object_bbox"][0].get<double>(),
                              boxed.pairs[i].query.extra["object_bbox"][1].get<double>(),
                              boxed.pairs[i].query.extra["object_bbox"][2].get<double>(),
                              boxed.pairs[i].query.extra["object_bbox"][3].get<double>()}
                        : Box{};
    EXPECT_LE(big.x, m.x + 1e-9);
    EXPECT_LE(big.y, m.y + 1e-9);
    EXPECT_GE(big.x + big.w, m.x + m.w - 1e-9);
    EXPECT_GE(big.y + big.h, m.y + m.h - 1e-9);
  }
  // A sphere that only some views see: the others are skipped and named.
  o.use_masks = false;
  o.center = Vec3(0, 0, 0);
  o.radius = 0.3;
  EXPECT_EQ(MakeCapturePairs(o).protocol.at("skipped_views").size(), 0u);
  // The views that see less than half of a sphere's box at (0, 0, h), for the first h (upwards
  // from the object) where some views do and at least two do not.
  o.radius = 0.3;
  std::vector<std::string> expected;
  for (double h = 0.5; h < 3 && (expected.empty() || expected.size() + 2 > c.names.size());
       h += 0.05) {
    o.center = Vec3(0, 0, h);
    expected.clear();
    for (size_t i = 0; i < c.names.size(); ++i) {
      const Vec3 C = -c.R[i].transpose() * c.t[i];
      const auto b = ProjectSphere(c.K, c.R[i], C, *o.center, o.radius);
      const Box in = b ? ClipBox(*b, c.width, c.height) : Box{};
      if (!b || in.w * in.h < 0.5 * b->w * b->h) expected.push_back(c.names[i]);
    }
  }
  ASSERT_FALSE(expected.empty());
  o.max_angle_deg = 180;  // the views left may be far apart
  const PairList some = MakeCapturePairs(o);
  std::vector<std::string> named;
  for (const auto& s : some.protocol.at("skipped_views")) named.push_back(s.at("image"));
  EXPECT_EQ(named, expected);
  EXPECT_EQ(some.protocol.at("usable_views").get<size_t>(), c.names.size() - expected.size());
}

TEST(CaptureProtocol, ProjectedSphereTouchesItsOutline) {
  Mat3 K;
  K << 100, 0, 40, 0, 120, 30, 0, 0, 1;
  const Mat3 R = RotY(0.3) * RotX(-0.2);
  const Vec3 C(0.2, -0.1, -0.5), centre(0.3, 0.4, 4.0);
  const double r = 0.7;
  const auto box = ProjectSphere(K, R, C, centre, r);
  ASSERT_TRUE(box);
  // Sampled points of the sphere project inside the box, and some reach each side.
  double u0 = 1e9, u1 = -1e9, v0 = 1e9, v1 = -1e9;
  for (int i = 0; i < 200000; ++i) {
    const double z = 1 - 2 * (i + 0.5) / 200000, ph = i * 2.399963229728653;
    const Vec3 d(std::sqrt(1 - z * z) * std::cos(ph), std::sqrt(1 - z * z) * std::sin(ph), z);
    const Vec3 x = K * (R * (centre + r * d - C));
    u0 = std::min(u0, x.x() / x.z() + 0.5);
    u1 = std::max(u1, x.x() / x.z() + 0.5);
    v0 = std::min(v0, x.y() / x.z() + 0.5);
    v1 = std::max(v1, x.y() / x.z() + 0.5);
  }
  EXPECT_NEAR(box->x, u0, 0.05);
  EXPECT_NEAR(box->x + box->w, u1, 0.05);
  EXPECT_NEAR(box->y, v0, 0.05);
  EXPECT_NEAR(box->y + box->h, v1, 0.05);
  EXPECT_LE(box->x, u0);
  EXPECT_GE(box->x + box->w, u1);
  // Behind the camera, or around it: no box.
  EXPECT_FALSE(ProjectSphere(K, R, C, C + R.transpose() * Vec3(0, 0, -3), r));
  EXPECT_FALSE(ProjectSphere(K, R, C, C, r));
}

// ---- bad input: one clear line naming the file and the frame ----

std::string ErrorOf(const CaptureOptions& o) {
  try {
    MakeCapturePairs(o);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(CaptureErrors, MissingImageNamesTheFileAndTheFrame) {
  TempDir dir;
  testing::WriteImages(Capture(), dir.path());
  testing::WriteColmapText(Capture(), dir / "sparse/0");
  fs::remove(dir / "images" / Capture().names[2]);
  CaptureOptions o;
  o.root = dir.path();
  EXPECT_THROW(MakeCapturePairs(o), FormatError);
  const std::string e = ErrorOf(o);
  EXPECT_NE(e.find("images.txt"), std::string::npos) << e;
  EXPECT_NE(e.find("(" + Capture().names[2] + ")"), std::string::npos) << e;
  EXPECT_NE(e.find("is missing"), std::string::npos) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos) << e;
}

TEST(CaptureErrors, PoseThatIsNotRigidIsRefused) {
  TempDir dir;
  testing::WriteImages(Capture(), dir.path());
  testing::WriteTransformsJson(Capture(), dir / "transforms.json");
  Json doc = Json::parse(ReadFile(dir / "transforms.json"));
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k)
      doc["frames"][1]["transform_matrix"][r][k] =
          doc["frames"][1]["transform_matrix"][r][k].get<double>() * 1.5;
  WriteText(dir / "transforms.json", doc.dump());
  CaptureOptions o;
  o.root = dir.path();
  EXPECT_THROW(MakeCapturePairs(o), FormatError);
  const std::string e = ErrorOf(o);
  EXPECT_NE(e.find("transforms.json: frames[1] (images/001.png)"), std::string::npos) << e;
  EXPECT_NE(e.find("not a rigid motion"), std::string::npos) << e;
}

TEST(CaptureErrors, UnknownCameraModelIsNamed) {
  TempDir dir;
  testing::WriteImages(Capture(), dir.path());
  testing::WriteColmapText(Capture(), dir / "sparse/0");
  std::string cams = ReadFile(dir / "sparse/0/cameras.txt");
  cams.replace(cams.find("PINHOLE"), 7, "SUPER_LENS");
  WriteText(dir / "sparse/0/cameras.txt", cams);
  CaptureOptions o;
  o.root = dir.path();
  const std::string e = ErrorOf(o);
  EXPECT_NE(e.find("cameras.txt: line 4: camera 1: unknown camera model \"SUPER_LENS\""),
            std::string::npos)
      << e;
  cams.replace(cams.find("SUPER_LENS"), 10, "OPENCV_FISHEYE");
  WriteText(dir / "sparse/0/cameras.txt", cams);
  EXPECT_NE(ErrorOf(o).find("camera model OPENCV_FISHEYE is not supported"), std::string::npos)
      << ErrorOf(o);
}

TEST(CaptureErrors, TransformsWithoutIntrinsicsIsRefused) {
  TempDir dir;
  testing::WriteImages(Capture(), dir.path());
  testing::WriteTransformsJson(Capture(), dir / "transforms.json");
  Json doc = Json::parse(ReadFile(dir / "transforms.json"));
  doc.erase("fl_x");
  doc.erase("fl_y");
  WriteText(dir / "transforms.json", doc.dump());
  CaptureOptions o;
  o.root = dir.path();
  const std::string e = ErrorOf(o);
  EXPECT_NE(e.find("transforms.json: frames[0] (images/000.png): no intrinsics"), std::string::npos)
      << e;
  // camera_angle_x alone is enough (fl_y = fl_x).
  doc["camera_angle_x"] = 2 * std::atan(0.5 * Capture().width / Capture().K(0, 0));
  WriteText(dir / "transforms.json", doc.dump());
  const PairList list = MakeCapturePairs(o);
  EXPECT_NEAR(list.pairs[0].query.K(0, 0), Capture().K(0, 0), 1e-9);
  EXPECT_NEAR(list.pairs[0].query.K(1, 1), Capture().K(0, 0), 1e-9);
}

TEST(CaptureErrors, RegionOutsideEveryViewIsRefused) {
  TempDir dir;
  testing::WriteImages(Capture(), dir.path());
  testing::WriteColmapText(Capture(), dir / "sparse/0");
  CaptureOptions o;
  o.root = dir.path();
  o.center = Vec3(0, 0, 100);
  o.radius = 1;
  EXPECT_THROW(MakeCapturePairs(o), UsageError);
  const std::string e = ErrorOf(o);
  EXPECT_NE(e.find("images.txt"), std::string::npos) << e;
  EXPECT_NE(e.find("falls outside every view, e.g. line"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(dir / "grop"));
}

TEST(CaptureErrors, MaskMissingForOneFrameIsNamed) {
  TempDir dir;
  testing::WriteImages(Capture(), dir.path());
  testing::WriteColmapText(Capture(), dir / "sparse/0");
  fs::create_directories(dir / "masks");
  for (size_t i = 0; i + 1 < Capture().names.size(); ++i)
    cv::imwrite((dir / "masks" / Capture().names[i]).string(), Capture().masks[i]);
  CaptureOptions o;
  o.root = dir.path();
  const std::string e = ErrorOf(o);
  EXPECT_NE(e.find("(" + Capture().names.back() + "): mask "), std::string::npos) << e;
  EXPECT_NE(e.find("is missing (every frame needs a mask, or use --no-masks)"), std::string::npos)
      << e;
  o.use_masks = false;
  EXPECT_EQ(MakeCapturePairs(o).protocol.at("region").at("kind"), "sphere");
}

TEST(CaptureErrors, ImageOfAnotherSizeThanItsCameraIsRefused) {
  TempDir dir;
  testing::WriteImages(Capture(), dir.path());
  testing::WriteColmapBinary(Capture(), dir / "sparse/0");
  cv::Mat small;
  cv::resize(Capture().images[1], small, cv::Size(48, 36));
  cv::imwrite((dir / "images" / Capture().names[1]).string(), small);
  CaptureOptions o;
  o.root = dir.path();
  const std::string e = ErrorOf(o);
  EXPECT_NE(e.find("images.bin: image 11 (001.png): the image is 48 x 36 pixels but its camera "
                   "says 96 x 72"),
            std::string::npos)
      << e;
}

}  // namespace
}  // namespace grop::pairs
