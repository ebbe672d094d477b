#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "grop/files.h"
#include "render_test_util.h"
#include "renderers/mesh_io.h"
#include "test_util.h"

namespace grop::render {
namespace {

namespace fs = std::filesystem;
using grop::testing::ReadTree;
using grop::testing::RunGrop;
using grop::testing::TempDir;

TEST(RenderCli, ProceduralIsByteIdenticalWhateverTheThreads) {
  TempDir tmp;
  for (const char* t : {"1", "2"}) {
    const auto r = RunGrop({"render", "--procedural", "2", "--split", "train", "--views", "2",
                            "--size", "48", "--threads", t, "--out", (tmp / t).string()});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("rendered 2 objects, 4 views"), std::string::npos) << r.out;
    EXPECT_NE(r.err.find("2/2 objects, 4/4 views"), std::string::npos) << r.err;
  }
  EXPECT_TRUE(fs::exists(tmp / "1" / "train-000001" / "001_depth.png"));
  EXPECT_EQ(ReadTree(tmp / "1"), ReadTree(tmp / "2"));
}

TEST(RenderCli, MeshesWithGivenPoses) {
  TempDir tmp;
  SaveMesh(testing::UnitCube(), tmp / "in" / "cube" / "cube.obj");
  grop::testing::WriteText(
      tmp / "poses.json",
      R"({"width": 64, "height": 48, "views": [{"K": [60, 0, 31.5, 0, 60, 23.5, 0, 0, 1],)"
      R"( "R": [1, 0, 0, 0, 1, 0, 0, 0, 1], "t": [0, 0, 4]}]})");
  const auto r =
      RunGrop({"render", "--meshes", (tmp / "in").string(), "--poses",
               (tmp / "poses.json").string(), "--out", (tmp / "out").string(), "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto doc = nlohmann::json::parse(ReadFile(tmp / "out" / "cube" / "views.json"));
  EXPECT_EQ(doc["width"], 64);
  EXPECT_EQ(doc["normalization"]["scale"], 1.0);  // given poses keep the mesh's units
  EXPECT_EQ(doc["source"]["path"], (tmp / "in" / "cube" / "cube.obj").string());
}

// --antialias picks how colour samples are taken; views.json records it, and depth and mask do
// not depend on it (only colour is anti-aliased).
TEST(RenderCli, AntialiasIsRecordedAndLeavesDepthAndMaskAlone) {
  TempDir tmp;
  for (const char* aa : {"supersample", "multisample"}) {
    const auto r = RunGrop({"render", "--procedural", "1", "--views", "1", "--size", "48",
                            "--antialias", aa, "--quiet", "--out", (tmp / aa).string()});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto doc = nlohmann::json::parse(ReadFile(tmp / aa / "test-000000" / "views.json"));
    EXPECT_EQ(doc["renderer"]["antialiasing"], aa);
  }
  for (const char* f : {"000_depth.png", "000_mask.png"})
    EXPECT_EQ(ReadFile(tmp / "supersample" / "test-000000" / f),
              ReadFile(tmp / "multisample" / "test-000000" / f))
        << f;
  EXPECT_EQ(
      RunGrop({"render", "--procedural", "1", "--antialias", "fxaa", "--out", tmp.path().string()})
          .exit_code,
      2);
}

TEST(RenderCli, UsageErrors) {
  TempDir tmp;
  auto r = RunGrop({"render", "--out", tmp.path().string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("exactly one of --meshes"), std::string::npos) << r.err;
  r = RunGrop({"render", "--procedural", "1", "--split", "val", "--out", tmp.path().string()});
  EXPECT_EQ(r.exit_code, 2);
  r = RunGrop({"render", "--meshes", (tmp / "nothing").string(), "--out", tmp.path().string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no such folder"), std::string::npos) << r.err;
  r = RunGrop({"render", "--procedural", "1", "--background", "sky", "--out", tmp.path().string()});
  EXPECT_EQ(r.exit_code, 2);
}

}  // namespace
}  // namespace grop::render
