// XFeat's port (nets/xfeat.h) against the published graph's outputs, its loader's checks, and the
// keypoint extraction's contracts.
#include "nets/xfeat.h"

#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "grop/error.h"
#include "grop/learn/tensor.h"
#include "grop/npy.h"
#include "test_util.h"

namespace grop::nets {
namespace {

namespace fs = std::filesystem;

fs::path ReferenceDir() {
  return fs::path(GROP_SHARED_DIR) / "weights" / "reference";
}

torch::Tensor FromNpy(const fs::path& p) {
  const NpyArray a = ReadNpy(p);
  std::vector<int64_t> shape(a.shape.begin(), a.shape.end());
  return torch::tensor(a.data, torch::kFloat64).view(shape).to(torch::kFloat32);
}

// An RGB image file as [1, 3, H, W] in [0, 1].
torch::Tensor ImageTensor(const fs::path& p) {
  cv::Mat bgr = cv::imread(p.string(), cv::IMREAD_COLOR);
  EXPECT_FALSE(bgr.empty()) << p;
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return torch::from_blob(rgb.data, {rgb.rows, rgb.cols, 3}, torch::kUInt8)
      .permute({2, 0, 1})
      .to(torch::kFloat32)
      .div(255.0)
      .unsqueeze(0)
      .clone();
}

double MaxAbs(const torch::Tensor& a, const torch::Tensor& b) {
  return (a - b).abs().max().item<double>();
}

TEST(XFeatTest, ReproducesThePublishedGraphOnARealImage) {
  const fs::path ref = ReferenceDir() / "xfeat-lmo-000003";
  const fs::path image = testing::SharedDataDir() / "lmo-mini/test/000002/rgb/000003.png";
  if (!fs::exists(ref) || !fs::exists(image)) GTEST_SKIP() << "no ../shared reference data";
  // The reference input: the 640 x 480 image zero-padded at the bottom to 640 x 640.
  const torch::Tensor input = torch::zeros({1, 3, 640, 640});
  input.slice(2, 0, 480).copy_(ImageTensor(image));
  XFeat net = LoadXFeat();
  torch::NoGradGuard no_grad;
  const XFeatOutput out = net->forward(input);
  const torch::Tensor desc = FromNpy(ref / "output.npy"), logits = FromNpy(ref / "1266.npy"),
                      rel = FromNpy(ref / "266.npy");
  ASSERT_EQ(out.descriptors.sizes(), desc.sizes());
  ASSERT_EQ(out.keypoint_logits.sizes(), logits.sizes());
  ASSERT_EQ(out.reliability.sizes(), rel.sizes());
  // float32 against the float64 oracle; the descriptors' range is about +-5.
  EXPECT_LT(MaxAbs(out.descriptors, desc), 2e-3) << "descriptor range " << desc.abs().max();
  EXPECT_LT(MaxAbs(out.keypoint_logits, logits), 2e-3);
  EXPECT_LT(MaxAbs(out.reliability, rel), 1e-4);
  // Descriptors only (no keypoint head) are the same numbers.
  EXPECT_EQ(MaxAbs(net->Descriptors(input), out.descriptors), 0.0);
}

TEST(XFeatTest, LoadsEveryTensorWithItsShapeFromTheShippedFile) {
  const OnnxWeights onnx = OnnxWeights::Read(XFeatDefaultPath());
  EXPECT_EQ(onnx.sha256(), "54041f61f0d9b1968451a65fe0fd79e96692b1d8266c54a6939a73e847df5988");
  XFeat net;
  net->LoadOnnx(onnx);
  int64_t params = 0, stored = 0;
  for (const auto& p : net->parameters()) params += p.numel();
  int64_t ints = 0;
  for (const auto& [name, t] : onnx.tensors())
    (t.scalar_type() == torch::kFloat32 ? stored : ints) += t.numel();
  EXPECT_EQ(stored, params);
  EXPECT_EQ(stored + ints, 659295);
  // The file's 659,295 stored numbers are the 659,282 weights and biases of the 27 convolutions
  // and 13 int64 shape constants of the graph (the resize sizes and the unfold's reshapes).
  EXPECT_EQ(params, 659282);
  EXPECT_EQ(net->Convs().size(), 27u);
}

TEST(XFeatTest, ATruncatedFileIsAFormatErrorNamingIt) {
  testing::TempDir dir;
  const fs::path cut = dir / "xfeat.onnx";
  {
    std::ifstream in(XFeatDefaultPath(), std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  }
  try {
    LoadXFeat(cut);
    FAIL() << "a truncated file loaded";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find(cut.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("ONNX"), std::string::npos) << e.what();
  }
}

TEST(XFeatTest, AnotherNetworksFileIsRefusedNamingFileAndGraph) {
  const fs::path lg = fs::path(XFeatDefaultPath()).parent_path() / "lighterglue_L3.onnx";
  try {
    LoadXFeat(lg);
    FAIL() << "LighterGlue's file loaded as XFeat";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find(lg.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("Conv"), std::string::npos) << e.what();
  }
}

TEST(XFeatTest, ATensorOfTheWrongShapeIsNamed) {
  const OnnxWeights onnx = OnnxWeights::Read(XFeatDefaultPath());
  const std::string name = onnx.NodesOfType("Conv").at(0)->inputs.at(1);
  try {
    onnx.Get(name, {4, 3, 3, 3});
    FAIL();
  } catch (const FormatError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("initializer " + name), std::string::npos) << m;
    EXPECT_NE(m.find("[4, 1, 3, 3]"), std::string::npos) << m;
  }
}

TEST(XFeatTest, RefusesInputsWhoseSidesAreNotMultiplesOf32) {
  XFeat net = LoadXFeat();
  torch::NoGradGuard no_grad;
  EXPECT_THROW(net->forward(torch::zeros({1, 3, 100, 96})), std::invalid_argument);
  EXPECT_NO_THROW(net->forward(torch::zeros({2, 3, 64, 96})));
}

// A textured test image: smooth noise with sharp-edged shapes, deterministic.
torch::Tensor TexturedImage(int size) {
  cv::Mat img(size, size, CV_8UC3);
  cv::RNG rng(7);
  rng.fill(img, cv::RNG::UNIFORM, 0, 255);
  cv::GaussianBlur(img, img, cv::Size(0, 0), 3.0);
  for (int i = 0; i < 60; ++i) {
    // Several draws never share a call's arguments: grop/random.h, "Order of draws".
    const int c2 = rng.uniform(0, 255), c1 = rng.uniform(0, 255), c0 = rng.uniform(0, 255);
    const int r = rng.uniform(3, 20);
    const int x = rng.uniform(0, size), y = rng.uniform(0, size);
    cv::circle(img, {x, y}, r, cv::Scalar(c0, c1, c2), -1);
  }
  return torch::from_blob(img.data, {size, size, 3}, torch::kUInt8)
      .permute({2, 0, 1})
      .to(torch::kFloat32)
      .div(255.0)
      .unsqueeze(0)
      .clone();
}

TEST(XFeatTest, KeypointsAreSortedUnitDescribedAndInsideTheValidMask) {
  XFeat net = LoadXFeat();
  torch::NoGradGuard no_grad;
  const XFeatOutput out = net->forward(TexturedImage(256));
  XFeatKeypointOptions o;
  o.top_k = 300;
  torch::Tensor valid = torch::zeros({256, 256}, torch::kBool);
  valid.slice(0, 0, 128).fill_(true);  // top half only
  const XFeatKeypoints k = DetectAndCompute(out, 0, o, valid);
  ASSERT_GT(k.xy.size(0), 50);
  ASSERT_LE(k.xy.size(0), 300);
  EXPECT_TRUE((k.scores.slice(0, 1) <= k.scores.slice(0, 0, -1)).all().item<bool>());
  EXPECT_LT((k.descriptors.norm(2, 1) - 1).abs().max().item<double>(), 1e-5);
  EXPECT_LE(k.xy.select(1, 1).max().item<double>(), 127.5);
  // Sub-pixel offsets stay within half a pixel of the integer peak.
  o.subpixel = false;
  const XFeatKeypoints k0 = DetectAndCompute(out, 0, o, valid);
  ASSERT_EQ(k0.xy.size(0), k.xy.size(0));
  EXPECT_LE((k.xy - k0.xy).abs().max().item<double>(), 0.5);
  EXPECT_GT((k.xy - k0.xy).abs().max().item<double>(), 0.0);
}

TEST(XFeatTest, DenseCellsAreTheMostReliableAtCellCentres) {
  XFeat net = LoadXFeat();
  torch::NoGradGuard no_grad;
  const XFeatOutput out = net->forward(TexturedImage(256));
  const XFeatKeypoints k = ExtractDense(out, 0, 100);
  ASSERT_EQ(k.xy.size(0), 100);
  const torch::Tensor frac = (k.xy - 3.5) / 8.0;
  EXPECT_EQ((frac - frac.round()).abs().max().item<double>(), 0.0);
  EXPECT_TRUE((k.scores.slice(0, 1) <= k.scores.slice(0, 0, -1)).all().item<bool>());
  const double kth = k.scores[-1].item<double>();
  EXPECT_EQ((out.reliability.flatten() > kth).sum().item<int64_t>() <= 100, true);
}

// A LibTorch forward at n intra-op threads, the previous count restored.
template <class F>
auto AtThreads(int n, F f) {
  const int before = learn::SetTorchThreads(n);
  auto out = f();
  learn::SetTorchThreads(before);
  return out;
}

TEST(XFeatTest, OutputsAreBitIdenticalAtOneAndTwoThreads) {
  XFeat net = LoadXFeat();
  torch::NoGradGuard no_grad;
  const torch::Tensor img = TexturedImage(256).repeat({4, 1, 1, 1});
  auto run = [&] { return net->forward(img); };
  const XFeatOutput a = AtThreads(1, run), b = AtThreads(2, run);
  EXPECT_TRUE(torch::equal(a.descriptors, b.descriptors)) << MaxAbs(a.descriptors, b.descriptors);
  EXPECT_TRUE(torch::equal(a.reliability, b.reliability)) << MaxAbs(a.reliability, b.reliability);
  EXPECT_TRUE(torch::equal(a.keypoint_logits, b.keypoint_logits))
      << MaxAbs(a.keypoint_logits, b.keypoint_logits);
}

}  // namespace
}  // namespace grop::nets
