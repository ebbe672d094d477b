// Shared-library plugins: the example in examples/plugin/ is built out of tree against an
// installed GROP (cmake --install of this build into a temporary prefix, then find_package(grop))
// and run with grop run --plugin.
#include <gtest/gtest.h>

#include <cmath>

#include "grop/files.h"
#include "grop/results.h"
#include "run_fixture.h"
#include "test_util.h"

namespace grop {
namespace {

using testing::RunGrop;
using testing::RunProgram;
using testing::TempDir;

TEST(Plugin, TheExampleBuildsOutOfTreeAndRuns) {
  TempDir tmp;
  const auto log = tmp / "build.log";
  const std::string prefix = (tmp / "prefix").string(), build = (tmp / "build").string();
  auto ok = [&](const std::vector<std::string>& argv) {
    const int rc = RunProgram(argv, log);
    return rc == 0 ? ::testing::AssertionSuccess()
                   : ::testing::AssertionFailure() << argv[0] << " failed:\n"
                                                   << ReadFile(log);
  };
  ASSERT_TRUE(ok({GROP_CMAKE_COMMAND, "--install", GROP_BUILD_DIR, "--prefix", prefix}));
  ASSERT_TRUE(ok({GROP_CMAKE_COMMAND, "-S", GROP_SOURCE_DIR "/examples/plugin", "-B", build, "-G",
                  GROP_CMAKE_GENERATOR, "-DCMAKE_PREFIX_PATH=" + prefix}));
  ASSERT_TRUE(ok({GROP_CMAKE_COMMAND, "--build", build}));
  const std::string lib = build + "/libgrop_example_plugin.so";
  ASSERT_TRUE(std::filesystem::exists(lib));

  const auto m = RunGrop({"methods", "--plugin", lib});
  ASSERT_EQ(m.exit_code, 0) << m.err;
  EXPECT_NE(m.out.find("example_zrot"), std::string::npos) << m.out;

  testing::WriteRunnablePairList(tmp.path(), 5);
  const auto r = RunGrop({"run", "--plugin", lib, "--method", "example_zrot", "--set",
                          "angle_deg=30", "--pairs", (tmp / "pairs.json").string(), "--out",
                          (tmp / "r.csv").string(), "--threads", "2"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rows = ReadResults(tmp / "r.csv").rows;
  ASSERT_EQ(rows.size(), 5u);
  for (const auto& row : rows) {
    ASSERT_TRUE(row.R.has_value()) << row.message;
    EXPECT_NEAR((*row.R)(1, 0), std::sin(M_PI / 6), 1e-12);
    EXPECT_EQ(row.status, Status::kOk);
  }
  const Json prov = Json::parse(ReadFile(tmp / "r.json"));
  EXPECT_EQ(prov["method"]["name"], "example_zrot");
  EXPECT_EQ(prov["method"]["options"]["angle_deg"], 30.0);
  EXPECT_NE(prov["method"]["source"].get<std::string>().find("libgrop_example_plugin.so"),
            std::string::npos);
  EXPECT_EQ(prov["method"]["source_sha256"].get<std::string>().size(), 64u);

  // Its options are checked like any method's.
  const auto bad =
      RunGrop({"run", "--plugin", lib, "--method", "example_zrot", "--set", "angle_deg=500",
               "--pairs", (tmp / "pairs.json").string(), "--out", (tmp / "bad.csv").string()});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("out of range"), std::string::npos) << bad.err;
}

TEST(Plugin, ALibraryThatIsNotAPluginIsRefused) {
  TempDir tmp;
  // Any shared library without the entry points: the C math library.
  std::string libm;
  for (const char* p : {"/lib/x86_64-linux-gnu/libm.so.6", "/usr/lib/x86_64-linux-gnu/libm.so.6",
                        "/lib64/libm.so.6", "/usr/lib/aarch64-linux-gnu/libm.so.6"})
    if (std::filesystem::exists(p)) libm = p;
  if (libm.empty()) GTEST_SKIP() << "no libm.so.6 found";
  auto r = RunGrop({"methods", "--plugin", libm});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("not a GROP plugin"), std::string::npos) << r.err;
  testing::WriteText(tmp / "junk.so", "not an ELF file");
  r = RunGrop({"methods", "--plugin", (tmp / "junk.so").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("cannot load"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace grop
