// The capture files' parsers (pairs/capture_formats.h): COLMAP text and binary, transforms.json.
#include "pairs/capture_formats.h"

#include <gtest/gtest.h>

#include <cstring>

#include "grop/error.h"
#include "grop/json_fields.h"

namespace grop::pairs {
namespace {

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const FormatError& e) {
    return e.what();
  }
  return "";
}

const char* kImages = "# comment\n1 1 0 0 0 0.5 -1 2 7 a.jpg\n\n";

TEST(ColmapText, EveryPhoneCameraModelReads) {
  const struct {
    const char* line;
    double fx, fy, cx, cy;
    std::vector<double> dist;
  } cases[] = {
      {"7 SIMPLE_PINHOLE 640 480 500 320 240", 500, 500, 319.5, 239.5, {}},
      {"7 PINHOLE 640 480 500 510 321 241", 500, 510, 320.5, 240.5, {}},
      {"7 SIMPLE_RADIAL 640 480 500 320 240 -0.1", 500, 500, 319.5, 239.5, {-0.1, 0, 0, 0}},
      {"7 RADIAL 640 480 500 320 240 -0.1 0.02", 500, 500, 319.5, 239.5, {-0.1, 0.02, 0, 0}},
      {"7 OPENCV 640 480 500 510 320 240 -0.1 0.02 0.001 0.002",
       500,
       510,
       319.5,
       239.5,
       {-0.1, 0.02, 0.001, 0.002}},
      {"7 FULL_OPENCV 640 480 500 510 320 240 1 2 3 4 5 6 7 8",
       500,
       510,
       319.5,
       239.5,
       {1, 2, 3, 4, 5, 6, 7, 8}},
  };
  for (const auto& c : cases) {
    const CaptureModel m = ParseColmapText(c.line, "cameras.txt", kImages, "images.txt");
    ASSERT_EQ(m.cameras.size(), 1u) << c.line;
    const Mat3 K = m.cameras[0].K();
    EXPECT_EQ(K(0, 0), c.fx) << c.line;
    EXPECT_EQ(K(1, 1), c.fy) << c.line;
    EXPECT_EQ(K(0, 2), c.cx) << c.line;  // COLMAP's pixel centres are at half-integers
    EXPECT_EQ(K(1, 2), c.cy) << c.line;
    EXPECT_EQ(m.cameras[0].dist, c.dist) << c.line;
    EXPECT_EQ(m.cameras[0].HasDistortion(), !c.dist.empty()) << c.line;
  }
}

TEST(ColmapText, PoseIsWorldToCameraAndCentreIsMinusRtT) {
  const std::string images = "3 0.7071067811865476 0 0.7071067811865476 0 1 2 3 1 b c.png\n\n";
  const CaptureModel m =
      ParseColmapText("1 PINHOLE 10 10 5 5 5 5\n", "cameras.txt", images, "images.txt");
  ASSERT_EQ(m.frames.size(), 1u);
  EXPECT_EQ(m.frames[0].name, "b c.png");  // the rest of the line
  EXPECT_LT((m.frames[0].R - RotY(M_PI / 2)).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((m.frames[0].center + m.frames[0].R.transpose() * Vec3(1, 2, 3)).norm(), 1e-12);
}

TEST(ColmapText, BadInputNamesTheLine) {
  EXPECT_NE(ErrorOf([] {
              ParseColmapText("1 PINHOLE 10 10 5 5 5\n", "c.txt", kImages, "i.txt");
            }).find("c.txt: line 1: camera 1: PINHOLE has 4 parameters, got 3"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] {
              ParseColmapText("7 PINHOLE 10 10 5 5 5 5\n", "c.txt", "1 1 0 0 0 0 0 0 8 a.jpg\n",
                              "i.txt");
            }).find("i.txt: line 1: image 1 (a.jpg): camera 8 is not in c.txt"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] {
              ParseColmapText("7 PINHOLE 10 10 5 5 5 5\n", "c.txt", "1 0 0 0 0 0 0 0 7 a.jpg\n",
                              "i.txt");
            }).find("qvec is not a rotation"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] {
              ParseColmapText("7 PINHOLE 10 10 5 5 5 5\n", "c.txt",
                              "1 1 0 0 0 0 0 0 7 a.jpg\n\n2 1 0 0 0 0 0 0 7 a.jpg\n", "i.txt");
            }).find("listed twice"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] {
              ParseColmapText("7 PINHOLE 10 10 5 5 5 nan\n", "c.txt", kImages, "i.txt");
            }).find("not a finite number"),
            std::string::npos);
}

template <typename T>
void Put(std::string& s, T v) {
  s.append(reinterpret_cast<const char*>(&v), sizeof v);
}

TEST(ColmapBinary, ReadsWhatColmapWritesAndRefusesTruncation) {
  std::string cams, imgs;
  Put<uint64_t>(cams, 1);
  Put<uint32_t>(cams, 4);
  Put<int32_t>(cams, 2);  // SIMPLE_RADIAL
  Put<uint64_t>(cams, 64);
  Put<uint64_t>(cams, 48);
  for (double v : {50.0, 32.0, 24.0, -0.05}) Put<double>(cams, v);
  Put<uint64_t>(imgs, 1);
  Put<uint32_t>(imgs, 9);
  for (double v : {1.0, 0.0, 0.0, 0.0, 1.0, 2.0, 3.0}) Put<double>(imgs, v);
  Put<uint32_t>(imgs, 4);
  imgs += std::string("x/y.jpg") + '\0';
  Put<uint64_t>(imgs, 1);
  for (double v : {1.0, 2.0}) Put<double>(imgs, v);
  Put<int64_t>(imgs, 5);
  const CaptureModel m = ParseColmapBinary(cams, "c.bin", imgs, "i.bin");
  ASSERT_EQ(m.frames.size(), 1u);
  EXPECT_EQ(m.frames[0].name, "x/y.jpg");
  EXPECT_EQ(m.cameras[0].model, "SIMPLE_RADIAL");
  EXPECT_EQ(m.cameras[0].dist, (std::vector<double>{-0.05, 0, 0, 0}));
  EXPECT_EQ(m.frames[0].center, Vec3(-1, -2, -3));
  for (size_t n = 0; n < imgs.size(); ++n)
    EXPECT_NE(ErrorOf([&] { ParseColmapBinary(cams, "c.bin", imgs.substr(0, n), "i.bin"); }), "")
        << n;
  std::string bad = cams;
  const int32_t fisheye = 5;
  std::memcpy(bad.data() + 12, &fisheye, 4);
  EXPECT_NE(ErrorOf([&] {
              ParseColmapBinary(bad, "c.bin", imgs, "i.bin");
            }).find("c.bin: camera 4: camera model OPENCV_FISHEYE is not supported"),
            std::string::npos);
}

TEST(TransformsJson, CameraToWorldInOpenGlAxesBecomesWorldToCameraInOpenCv) {
  // A camera at (0, 0, 4) looking down -z (OpenGL: the camera's -z axis), up +y.
  const std::string text = R"({"camera_angle_x": 1.0, "w": 100, "h": 80, "k1": 0.1,
    "frames": [{"file_path": "./images/a", "fl_x": 90,
                "transform_matrix": [[1,0,0,0],[0,1,0,0],[0,0,1,4],[0,0,0,1]]}]})";
  const CaptureModel m = ParseTransformsJson(text, "t.json");
  ASSERT_EQ(m.frames.size(), 1u);
  EXPECT_EQ(m.frames[0].name, "images/a");
  EXPECT_EQ(m.frames[0].R, Mat3(Vec3(1, -1, -1).asDiagonal()));
  EXPECT_EQ(m.frames[0].center, Vec3(0, 0, 4));
  // The origin is in front of the camera (z > 0 in OpenCV axes).
  EXPECT_GT((m.frames[0].R * (Vec3::Zero() - m.frames[0].center)).z(), 0);
  CaptureCamera c = m.cameras[0];
  ResolveCaptureCamera(c, 100, 80, "t.json", "frames[0]");
  EXPECT_EQ(c.K()(0, 0), 90);  // the frame's own fl_x wins
  EXPECT_EQ(c.K()(1, 1), 90);
  EXPECT_EQ(c.K()(0, 2), 49.5);
  EXPECT_EQ(c.K()(1, 2), 39.5);
  EXPECT_EQ(c.dist, (std::vector<double>{0.1, 0, 0, 0}));
  EXPECT_NE(ErrorOf([&] {
              ResolveCaptureCamera(c, 50, 40, "t.json", "frames[0]");
            }).find("the image is 50 x 40 pixels but its camera says 100 x 80"),
            std::string::npos);
}

TEST(TransformsJson, BadInputNamesTheFrame) {
  const auto frame = [](const std::string& extra, const std::string& m) {
    return R"({"fl_x": 50)" + extra +
           R"(, "frames": [{"file_path": "a.png", "transform_matrix": )" + m + "}]}";
  };
  const std::string rigid = "[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]";
  EXPECT_NE(ErrorOf([&] {
              ParseTransformsJson(frame("", "[[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]"), "t.json");
            }).find("t.json: frames[0] (a.png): transform_matrix is not a rigid motion"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              ParseTransformsJson(frame("", "[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,1,1]]"), "t.json");
            }).find("not a rigid motion (last row is not 0 0 0 1)"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              ParseTransformsJson(frame(R"(, "camera_model": "OPENCV_FISHEYE")", rigid), "t.json");
            }).find("camera_model \"OPENCV_FISHEYE\" is not supported"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              ParseTransformsJson(frame(R"(, "w": 10)", rigid), "t.json");
            }).find("w and h must be given together"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { ParseTransformsJson(R"({"frames": []})", "t.json"); }).find("no images"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { ParseTransformsJson("[1]", "t.json"); }).find("t.json"),
            std::string::npos);
}

}  // namespace
}  // namespace grop::pairs
