// `grop make-pairs --protocol capture` (app/cli/cmd_make_pairs.cc, pairs/capture.h): the
// defaults give a list that `grop run` runs, reruns write the same bytes, and bad input is one
// line with exit 1 (malformed capture) or 2 (usage) and nothing written.
#include <gtest/gtest.h>

#include "capture_test_util.h"
#include "grop/files.h"
#include "grop/pair_list.h"
#include "test_util.h"

namespace grop::pairs {
namespace {

namespace fs = std::filesystem;
using grop::testing::RunGrop;
using grop::testing::TempDir;

const testing::RenderedCapture& Capture() {
  static const testing::RenderedCapture c = testing::RenderCapture(5);
  return c;
}
const std::vector<double> kDist = {-0.1, 0.02, 0.001, 0.0};

TEST(CaptureCli, DefaultsMakeAListThatRunsAndRerunsToTheSameBytes) {
  TempDir dir;
  const fs::path root = dir / "mug";
  testing::WriteImages(Capture(), root, kDist);
  testing::WriteColmapBinary(Capture(), root / "sparse/0", kDist);
  const auto r = RunGrop({"make-pairs", "--protocol", "capture", "--root", root.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("capture: colmap-binary model sparse/0, 5 views, 5 usable, 0 skipped"),
            std::string::npos)
      << r.out;
  const fs::path list_file = root / "grop/pairs.json";
  const PairList list = ReadPairList(list_file);
  EXPECT_EQ(list.name, "capture-mug");
  EXPECT_EQ(list.dataset.at("root"), "..");
  EXPECT_FALSE(list.pairs.empty());
  const std::string bytes = ReadFile(list_file);
  const auto run = RunGrop({"run", "--method", "identity", "--pairs", list_file.string(), "--out",
                            (dir / "identity.csv").string(), "--threads", "1"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(grop::testing::CountLines(ReadFile(dir / "identity.csv")),
            static_cast<int>(list.pairs.size()) + 1);
  const auto again = RunGrop({"make-pairs", "--protocol", "capture", "--root", root.string()});
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(ReadFile(list_file), bytes);
  // --out and jitter variants as for every protocol.
  const auto jit = RunGrop({"make-pairs", "--protocol", "capture", "--root", root.string(), "--out",
                            (dir / "l.json").string(), "--jitter-levels", "0,0.1"});
  ASSERT_EQ(jit.exit_code, 0) << jit.err;
  EXPECT_TRUE(fs::exists(dir / "l.jitter-0.10.json"));
}

void ExpectOneLineError(const grop::testing::ProcessResult& r, int code,
                        const std::vector<std::string>& parts) {
  EXPECT_EQ(r.exit_code, code) << r.err;
  EXPECT_EQ(grop::testing::CountLines(r.err), 1) << r.err;
  for (const auto& p : parts) EXPECT_NE(r.err.find(p), std::string::npos) << r.err;
}

TEST(CaptureCli, BadInputIsOneLineExitCodeAndNothingWritten) {
  TempDir dir;
  const fs::path root = dir / "cap";
  testing::WriteImages(Capture(), root, kDist);
  testing::WriteColmapText(Capture(), root / "sparse/0", kDist);
  const std::vector<std::string> base = {"make-pairs", "--protocol", "capture", "--root",
                                         root.string()};
  const auto with = [&](std::vector<std::string> extra) {
    std::vector<std::string> a = base;
    a.insert(a.end(), extra.begin(), extra.end());
    return RunGrop(a);
  };
  // Usage errors: exit 2.
  ExpectOneLineError(with({"--region-radius", "1"}), 2, {"--region-radius needs --region-center"});
  ExpectOneLineError(with({"--region-center", "0,0,100", "--region-radius", "1"}), 2,
                     {"images.txt", "falls outside every view"});
  ExpectOneLineError(with({"--region-box", "1,0,0,0,1,1"}), 2, {"--region-box"});
  ExpectOneLineError(with({"--jitter-levels", "x"}), 2, {"--jitter-levels"});
  ExpectOneLineError(
      RunGrop({"make-pairs", "--protocol", "capture", "--root", (dir / "none").string()}), 2,
      {"no such folder"});
  EXPECT_FALSE(fs::exists(root / "grop"));
  // A malformed capture: exit 1, naming the file and the frame.
  fs::remove(root / "images" / Capture().names[3]);
  ExpectOneLineError(with({}), 1, {"images.txt", "(" + Capture().names[3] + ")", "is missing"});
  EXPECT_FALSE(fs::exists(root / "grop"));
  testing::WriteImages(Capture(), root, kDist);
  std::string cams = ReadFile(root / "sparse/0/cameras.txt");
  cams.replace(cams.find("OPENCV"), 6, "KANNALA");
  grop::testing::WriteText(root / "sparse/0/cameras.txt", cams);
  ExpectOneLineError(with({}), 1, {"cameras.txt", "unknown camera model \"KANNALA\""});
  fs::remove_all(root / "sparse");
  testing::WriteTransformsJson(Capture(), root / "transforms.json", kDist);
  std::string t = ReadFile(root / "transforms.json");
  t.replace(t.find("\"fl_x\""), 6, "\"fl_q\"");
  grop::testing::WriteText(root / "transforms.json", t);
  ExpectOneLineError(with({}), 1, {"transforms.json", "frames[0]", "no intrinsics"});
  EXPECT_FALSE(fs::exists(root / "grop"));
}

}  // namespace
}  // namespace grop::pairs
