#include "grop/datasets.h"

#include <gtest/gtest.h>

#include <functional>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "grop/error.h"
#include "grop/files.h"
#include "grop/npy.h"
#include "grop/random.h"
#include "grop/view_loader.h"
#include "test_util.h"

namespace grop {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;
using testing::WriteText;

// A .npy file (version 1.0) with a 3x4 float64 (or float32, int64, int32) C-order array.
std::string NpyBytes(const std::vector<double>& v, const std::string& descr = "<f8",
                     const std::string& order = "False", const std::string& shape = "(3, 4)") {
  std::string header =
      "{'descr': '" + descr + "', 'fortran_order': " + order + ", 'shape': " + shape + ", }";
  while ((10 + header.size() + 1) % 64) header += ' ';
  header += '\n';
  std::string b = "\x93NUMPY";
  b += '\x01';
  b += '\x00';
  b += static_cast<char>(header.size() & 0xff);
  b += static_cast<char>(header.size() >> 8);
  b += header;
  for (double d : v) {
    if (descr == "<f4") {
      const float f = static_cast<float>(d);
      b.append(reinterpret_cast<const char*>(&f), 4);
    } else if (descr == "<i8") {
      const int64_t i = static_cast<int64_t>(d);
      b.append(reinterpret_cast<const char*>(&i), 8);
    } else if (descr == "<i4") {
      const int32_t i = static_cast<int32_t>(d);
      b.append(reinterpret_cast<const char*>(&i), 4);
    } else {
      b.append(reinterpret_cast<const char*>(&d), 8);
    }
  }
  return b;
}

TEST(Npy, ReadsFloat64AndFloat32) {
  const std::vector<double> v = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12.5};
  NpyArray a = ParseNpy(NpyBytes(v), "a.npy");
  EXPECT_EQ(a.shape, (std::vector<size_t>{3, 4}));
  EXPECT_EQ(a.data, v);
  a = ParseNpy(NpyBytes(v, "<f4"), "b.npy");
  EXPECT_EQ(a.data[11], 12.5);
}

TEST(Npy, ReadsInt64AndInt32IndicesExactly) {
  const std::vector<double> v = {0, 1, -2, 3, 511, 4, 5, 6, 7, 8, 9, 9007199254740992.0};
  EXPECT_EQ(ParseNpy(NpyBytes(v, "<i8"), "matches.npy").data, v);
  const std::vector<double> w = {0, 1, -2, 3, 511, 4, 5, 6, 7, 8, 9, 2147483647.0};
  EXPECT_EQ(ParseNpy(NpyBytes(w, "<i4"), "m.npy").data, w);
}

TEST(Npy, RejectsWhatItCannotReadNamingTheFile) {
  const std::vector<double> v(12, 0.0);
  auto expect = [](const std::string& bytes, const std::string& want) {
    try {
      ParseNpy(bytes, "pose.npy");
      ADD_FAILURE() << "accepted";
    } catch (const FormatError& e) {
      const std::string m = e.what();
      EXPECT_EQ(m.rfind("pose.npy", 0), 0u) << m;
      EXPECT_NE(m.find(want), std::string::npos) << m;
    }
  };
  expect("hello world, not numpy", "bad magic");
  expect(NpyBytes(v, "<u8"), "unsupported dtype");
  expect(NpyBytes(v, ">f8"), "unsupported dtype");
  expect(NpyBytes(v, "<f8", "True"), "Fortran");
  const std::string full = NpyBytes(v);
  expect(full.substr(0, full.size() - 10), "truncated");
}

TEST(Npy, LongHeadersHugeSizesAndOverflowingShapesAreFormatErrors) {
  // tests/fuzz/corpus/npy/regression-*: the std::regex reader crashed on a 65,000-character
  // header, threw std::out_of_range on a size beyond 64 bits and wrapped a shape of 2^68 values
  // to an empty array.
  const std::vector<double> v(12, 0.0);
  std::string long_header = NpyBytes(v, std::string(65000, 'x'));
  EXPECT_THROW(ParseNpy(long_header, "long.npy"), FormatError);
  EXPECT_THROW(ParseNpy(NpyBytes(v, "<f8", "False", "(99999999999999999999999,)"), "a.npy"),
               FormatError);
  EXPECT_THROW(ParseNpy(NpyBytes(v, "<f8", "False", "(4294967296, 4294967296, 16)"), "b.npy"),
               FormatError);
  EXPECT_THROW(ParseNpy(NpyBytes(v, "<f8", "False", "(3, x4)"), "c.npy"), FormatError);
  EXPECT_EQ(ParseNpy(NpyBytes({7}, "<f8", "False", "()"), "d.npy").data, std::vector<double>{7});
  EXPECT_EQ(ParseNpy(NpyBytes(v, "<f8", "False", "(12,)"), "e.npy").shape, std::vector<size_t>{12});
}

// Writes a Zero123-style object folder: NNN.png (RGBA, a dot per object point) + NNN.npy
// (world-to-camera in Blender axes). Returns the object points.
std::vector<Vec3> WriteZero123Object(const fs::path& dir, int views, uint64_t seed) {
  fs::create_directories(dir);
  Rng rng(seed);
  std::vector<Vec3> pts;
  for (int i = 0; i < 30; ++i) {
    // Several draws never share a call's arguments: grop/random.h, "Order of draws".
    const double z = rng.Uniform(-0.4, 0.4), y = rng.Uniform(-0.4, 0.4), x = rng.Uniform(-0.4, 0.4);
    pts.emplace_back(x, y, z);
  }
  const double f = 35.0 / 32.0 * 128;
  Mat3 K;
  K << f, 0, 63.5, 0, f, 63.5, 0, 0, 1;
  for (int v = 0; v < views; ++v) {
    const Mat3 r_cv = RandomRotation(rng);
    const Vec3 t_cv(0, 0, rng.Uniform(1.5, 2.2));
    const Mat3 m = CameraAxesChange(CameraAxes::kOpenCV, CameraAxes::kBlender);
    const Mat3 r_bl = m * r_cv;
    const Vec3 t_bl = m * t_cv;
    std::vector<double> rt;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) rt.push_back(r_bl(i, j));
      rt.push_back(t_bl[i]);
    }
    char name[16];
    std::snprintf(name, sizeof name, "%03d", v);
    WriteText(dir / (std::string(name) + ".npy"), NpyBytes(rt));
    cv::Mat img(128, 128, CV_8UC4, cv::Scalar(0, 0, 0, 0));
    for (const auto& p : pts) {
      const Vec3 c = K * (r_cv * p + t_cv);
      cv::circle(img, cv::Point(cvRound(c.x() / c.z()), cvRound(c.y() / c.z())), 2,
                 cv::Scalar(255, 200, 100, 255), -1);
    }
    cv::imwrite((dir / (std::string(name) + ".png")).string(), img);
  }
  return pts;
}

TEST(Zero123, PosesRoundTripThroughTheBlenderToOpenCVConversion) {
  TempDir tmp;
  const auto pts = WriteZero123Object(tmp / "views_release" / "obj_a", 4, 1);
  WriteZero123Object(tmp / "views_release" / "obj_b", 3, 2);
  const Dataset d = LoadZero123(tmp.path());
  EXPECT_EQ(d.kind, "zero123");
  EXPECT_EQ(d.objects, (std::vector<std::string>{"obj_a", "obj_b"}));
  ASSERT_EQ(d.views.size(), 7u);
  EXPECT_EQ(DetectDatasetKind(tmp.path()), "zero123");
  // The dots are where the loader's K, R, t project the object points.
  const DatasetView& v = d.views[0];
  EXPECT_EQ(v.key, "000");
  EXPECT_EQ(v.width, 128);
  EXPECT_NEAR(v.K(0, 0), 140.0, 1e-9);
  cv::Mat img = cv::imread((d.root / v.image).string(), cv::IMREAD_UNCHANGED);
  for (const auto& p : pts) {
    const Vec3 c = v.K * (v.R * p + v.t);
    EXPECT_GT(c.z(), 0);
    const int u = cvRound(c.x() / c.z()), w = cvRound(c.y() / c.z());
    EXPECT_EQ(img.at<cv::Vec4b>(w, u)[3], 255) << u << "," << w;
  }
}

TEST(InplaneRotation, RotatingImageAndRotationTogetherKeepsProjectionsOnTheRotatedPixels) {
  Mat3 K;
  K << 300, 0, 160.3, 0, 300, 118.7, 0, 0, 1;
  Rng rng(4);
  for (int trial = 0; trial < 10; ++trial) {
    const Mat3 R = RandomRotation(rng);
    const Vec3 t(0, 0, 2);
    const double z = rng.Uniform(-0.3, 0.3), y = rng.Uniform(-0.3, 0.3), x = rng.Uniform(-0.3, 0.3);
    const Vec3 p(x, y, z);
    const double theta = rng.Uniform(-180, 180);
    const Vec3 c = K * (R * p + t);
    cv::Mat img(240, 320, CV_32F, cv::Scalar(0));
    // A small Gaussian blob at the projection, so its centroid is sub-pixel accurate.
    const double u0 = c.x() / c.z(), v0 = c.y() / c.z();
    for (int y = 0; y < img.rows; ++y)
      for (int x = 0; x < img.cols; ++x)
        img.at<float>(y, x) = std::exp(-((x - u0) * (x - u0) + (y - v0) * (y - v0)) / 8.0);
    const cv::Mat rot = RotateInplane(img, K, theta, cv::INTER_LINEAR);
    const cv::Moments m = cv::moments(rot);
    const Vec3 c2 = K * (RotZ(RadFromDeg(theta)) * R * p + RotZ(RadFromDeg(theta)) * t);
    EXPECT_NEAR(m.m10 / m.m00, c2.x() / c2.z(), 0.05);
    EXPECT_NEAR(m.m01 / m.m00, c2.y() / c2.z(), 0.05);
  }
}

TEST(Bop, LoaderMatchesTheDatasetJson) {
  const fs::path data = testing::SharedDataDir();
  if (data.empty()) GTEST_SKIP() << "../shared/data is absent";
  const fs::path root = data / "lmo-mini";
  BopLoadOptions o;
  o.root = root;
  const Dataset d = LoadBop(o);
  EXPECT_EQ(d.kind, "bop");
  EXPECT_EQ(d.objects.size(), 8u);
  EXPECT_EQ(d.objects.front(), "ape");
  EXPECT_EQ(d.views.size(), 188u);  // README: 188 annotated instances
  const Json gt = Json::parse(ReadFile(root / "test/000002/scene_gt.json"));
  const Json info = Json::parse(ReadFile(root / "test/000002/scene_gt_info.json"));
  const Json cam = Json::parse(ReadFile(root / "test/000002/scene_camera.json"));
  int checked = 0;
  for (const auto& v : d.views) {
    const int im = std::stoi(v.key.substr(7, 6));
    const int g = std::stoi(v.key.substr(14));
    const std::string key = std::to_string(im);
    const Json& inst = gt[key][g];
    EXPECT_EQ(LinemodObjectName(inst["obj_id"].get<int>()), v.object);
    // The loader keeps the nearest rotation to the annotation (LM-O's can is scaled by 0.45%).
    std::vector<double> raw = inst["cam_R_m2c"].get<std::vector<double>>();
    const Mat3 nearest = NearestRotation(Mat3FromRowMajor(raw.data()));
    EXPECT_LT((v.R - nearest).cwiseAbs().maxCoeff(), 1e-12);
    for (int i = 0; i < 9; ++i) {
      EXPECT_NEAR(v.R(i / 3, i % 3), raw[i], 1e-2);
      EXPECT_DOUBLE_EQ(v.K(i / 3, i % 3), cam[key]["cam_K"][i].get<double>());
    }
    for (int i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ(v.t[i], inst["cam_t_m2c"][i].get<double>());
    const Json& b = info[key][g]["bbox_visib"];
    if (b[2].get<double>() > 0) {
      ASSERT_TRUE(v.bbox);
      EXPECT_EQ(*v.bbox, (Box{b[0].get<double>(), b[1].get<double>(), b[2].get<double>(),
                              b[3].get<double>()}));
    }
    EXPECT_EQ(v.px_count_visib, info[key][g]["px_count_visib"].get<int>());
    EXPECT_TRUE(fs::exists(root / v.image));
    ++checked;
  }
  EXPECT_EQ(checked, 188);
}

TEST(Bop, BadRootsAndIdsGiveClearErrors) {
  TempDir tmp;
  EXPECT_THROW(DetectDatasetKind(tmp / "nope"), IoError);
  try {
    DetectDatasetKind(tmp.path());
    ADD_FAILURE();
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("not a dataset GROP knows"), std::string::npos);
  }
  BopLoadOptions o;
  o.root = tmp.path();
  EXPECT_THROW(LoadBop(o), FormatError);  // no camera.json
  const fs::path data = testing::SharedDataDir();
  if (data.empty()) GTEST_SKIP() << "../shared/data is absent";
  o.root = data / "lmo-mini";
  o.object_ids = {3};  // bowl: not in LM-O
  try {
    LoadBop(o);
    ADD_FAILURE();
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("object id 3 is not in the dataset"), std::string::npos);
  }
}

TEST(Bop, SceneFilesAreCheckedFromTheirText) {
  auto fails = [](const std::function<void()>& f, const std::string& want) {
    try {
      f();
      ADD_FAILURE() << "accepted";
    } catch (const FormatError& e) {
      EXPECT_NE(std::string(e.what()).find(want), std::string::npos) << e.what();
    }
  };
  EXPECT_EQ(ParseBopCamera(R"({"width": 640, "height": 480})", "camera.json").width, 640);
  fails([] { ParseBopCamera(R"({"width": 640, "height": 4294967296})", "camera.json"); },
        "camera.json: height: 4294967296 is out of range");
  EXPECT_EQ(ParseBopModelsInfo(R"({"5": {}, "1": {}})", "m.json"), (std::vector<int>{1, 5}));
  fails([] { ParseBopModelsInfo(R"({"x1": {}})", "m.json"); }, "is not an id");
  fails([] { ParseBopModelsInfo("[1, 2]", "m.json"); }, "expected an object");
  const std::string inst =
      R"([{"obj_id": 1, "cam_R_m2c": [1, 0, 0, 0, 1, 0, 0, 0, 1], "cam_t_m2c": [0, 0, 1]}])";
  const std::string info =
      R"([{"bbox_visib": [1, 2, 3, 4], "visib_fract": 0.5, "px_count_visib": 10}])";
  const std::string cam = R"({"cam_K": [500, 0, 320, 0, 500, 240, 0, 0, 1]})";
  const std::string gt = "{\"3\": " + inst + ", \"03\": " + inst + "}";
  const std::string gi = "{\"3\": " + info + ", \"03\": " + info + "}";
  const std::string sc = "{\"3\": " + cam + ", \"03\": " + cam + "}";
  fails(
      [&] {
        ParseBopScene({gt, gi, sc, "gt.json", "info.json", "cam.json"});
      },
      "image 3 is listed twice (\"03\" and \"3\")");
  const std::string gt1 = "{\"3\": " + inst + "}", gi1 = "{\"3\": " + info + "}",
                    sc1 = "{\"3\": " + cam + "}";
  const auto images = ParseBopScene({gt1, gi1, sc1, "gt.json", "info.json", "cam.json"});
  ASSERT_EQ(images.size(), 1u);
  EXPECT_EQ(images[0].id, 3);
  ASSERT_EQ(images[0].instances.size(), 1u);
  EXPECT_EQ(images[0].instances[0].px_count_visib, 10);
  EXPECT_EQ(*images[0].instances[0].bbox, (Box{1, 2, 3, 4}));
}

TEST(Bop, MissingImageIsNamed) {
  const fs::path data = testing::SharedDataDir();
  if (data.empty()) GTEST_SKIP() << "../shared/data is absent";
  TempDir tmp;
  const fs::path src = data / "lmo-mini";
  fs::copy(src / "camera.json", tmp / "camera.json");
  fs::create_directories(tmp / "test/000002/rgb");
  for (const char* f : {"scene_gt.json", "scene_gt_info.json", "scene_camera.json"})
    fs::copy(src / "test/000002" / f, tmp / "test/000002" / f);
  BopLoadOptions o;
  o.root = tmp.path();
  try {
    LoadBop(o);
    ADD_FAILURE();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("000003.png: missing image"), std::string::npos)
        << e.what();
  }
}

// views.json's image sizes (found by tests/fuzz/fuzz_views): a size below 1 was accepted, and one
// beyond int was cast (2^32 + 1 read as 1). Both are errors naming the file and the field.
TEST(RenderFolders, ImageSizesOutsideOneToIntMaxAreErrorsNamingTheField) {
  TempDir tmp;
  fs::create_directories(tmp / "obj");
  auto views = [](const std::string& width) {
    return "{\"views\": [{\"image\": \"000.png\", \"K\": [1,0,0,0,1,0,0,0,1], "
           "\"R\": [1,0,0,0,1,0,0,0,1], \"t\": [0,0,2], \"width\": " +
           width + ", \"height\": 4}]}";
  };
  WriteFileAtomic(tmp / "obj/views.json", views("4"));
  EXPECT_EQ(LoadRenderFolders(tmp.path()).views.at(0).width, 4);
  for (const std::string w : {"0", "-3", "4294967297"}) {
    WriteFileAtomic(tmp / "obj/views.json", views(w));
    try {
      LoadRenderFolders(tmp.path());
      ADD_FAILURE() << "width " << w << " was accepted";
    } catch (const FormatError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("views.json: views[0].width"), std::string::npos) << m;
      EXPECT_NE(m.find("out of range"), std::string::npos) << m;
    }
  }
}

}  // namespace
}  // namespace grop
