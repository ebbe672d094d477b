#include "grop/results.h"

#include <gtest/gtest.h>

#include "grop/error.h"
#include "grop/files.h"
#include "test_util.h"

namespace grop {
namespace {

using testing::TempDir;
using testing::WriteText;

std::string Csv(const std::string& body) {
  return std::string(kResultsHeader) + "\n" + body;
}

void ExpectResultsRejected(const std::string& text, const std::string& where,
                           const std::string& what) {
  try {
    ParseResults(text, "r.csv");
    ADD_FAILURE() << "accepted; expected an error at " << where;
  } catch (const FormatError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind("r.csv: " + where, 0), 0u) << m;
    EXPECT_NE(m.find(what), std::string::npos) << m;
  }
}

TEST(Results, AppendReadRoundTripWithQuotedMessages) {
  TempDir tmp;
  std::vector<ResultRow> rows(3);
  rows[0] = {"p1", RotX(0.3), "", 0.5, 0.01, Status::kOk, "", 0};
  rows[1] = {"p2", Mat3::Identity(), "", -1, 0.02, Status::kFallback, "only 3 matches, \"few\"", 0};
  rows[2] = {"p3", std::nullopt, "", std::nan(""), 0.5, Status::kError, "boom,\nline two", 0};
  {
    ResultsAppender app(tmp / "r.csv");
    for (const auto& r : rows) app.Append(r);
  }
  {
    ResultsAppender again(tmp / "r.csv");  // reopening does not repeat the header
  }
  const ResultsFile f = ReadResults(tmp / "r.csv");
  ASSERT_EQ(f.rows.size(), 3u);
  EXPECT_EQ(f.truncated_tail_bytes, 0u);
  EXPECT_EQ(*f.rows[0].R, RotX(0.3));  // shortest round-trip printing is exact
  EXPECT_EQ(f.rows[0].score, 0.5);
  EXPECT_EQ(f.rows[1].status, Status::kFallback);
  EXPECT_EQ(f.rows[1].message, rows[1].message);
  EXPECT_EQ(f.rows[2].status, Status::kError);
  EXPECT_FALSE(f.rows[2].R);
  EXPECT_TRUE(std::isnan(f.rows[2].score));
  EXPECT_EQ(f.rows[2].message, rows[2].message);
  EXPECT_EQ(f.rows[2].line, 4);
}

TEST(Results, DetectsATruncatedLastLine) {
  const std::string full =
      Csv(FormatResultRow({"p1", Mat3::Identity(), "", 1, 1, Status::kOk, "", 0}));
  const std::string text = full + "p2,1 0 0 0 1";
  const ResultsFile f = ParseResults(text, "r.csv");
  EXPECT_EQ(f.rows.size(), 1u);
  EXPECT_EQ(f.truncated_tail_bytes, 12u);
  EXPECT_EQ(f.complete_bytes, full.size());
}

TEST(Results, KeepsBadRotationsAsProblemsInsteadOfThrowing) {
  const ResultsFile f = ParseResults(Csv("a,1 0 0 0 1 0 0 0,1,1,ok,\n"
                                         "b,2 0 0 0 1 0 0 0 1,1,1,ok,\n"
                                         "c,nan 0 0 0 1 0 0 0 1,1,1,ok,\n"
                                         "d,1 0 0 0 1 0 0 x 1,1,1,ok,\n"
                                         "e,1 0 0 0 1 0 0 0 1,1,1,ok,\n"),
                                     "r.csv");
  ASSERT_EQ(f.rows.size(), 5u);
  EXPECT_NE(f.rows[0].R_problem.find("8 numbers"), std::string::npos);
  EXPECT_NE(f.rows[1].R_problem.find("orthonormal"), std::string::npos);
  EXPECT_NE(f.rows[2].R_problem.find("NaN"), std::string::npos);
  EXPECT_NE(f.rows[3].R_problem.find("non-number"), std::string::npos);
  EXPECT_TRUE(f.rows[4].R);
  EXPECT_TRUE(f.rows[4].R_problem.empty());
}

TEST(Results, StructuralErrorsNameFileLineAndColumn) {
  ExpectResultsRejected("", "line 1", "empty file");
  ExpectResultsRejected("id,R\nx,y\n", "line 1", "header is");
  ExpectResultsRejected(Csv("p1,1 0 0 0 1 0 0 0 1,1,1,ok\n"), "line 2", "expected 6 columns");
  ExpectResultsRejected(Csv("p1,1 0 0 0 1 0 0 0 1,1,1,good,\n"), "line 2, column status", "good");
  ExpectResultsRejected(Csv("p1,,abc,1,error,\n"), "line 2, column score", "not a number");
  ExpectResultsRejected(Csv("p1,,1,1,ok,\n,,1,1,ok,\n"), "line 3, column pair_id", "empty pair id");
}

TEST(Results, ProvenanceSitsBesideTheCsv) {
  EXPECT_EQ(ProvenancePath("out/ours.csv"), "out/ours.json");
  EXPECT_EQ(ProvenancePath("out/ours.txt"), "out/ours.txt.json");
  TempDir tmp;
  EXPECT_FALSE(ReadProvenance(tmp / "r.csv"));
  WriteText(tmp / "r.json", "{\"pairs\": {\"sha256\": \"x\"}}");
  EXPECT_EQ((*ReadProvenance(tmp / "r.csv"))["pairs"]["sha256"], "x");
  WriteText(tmp / "r.json", "{\"pairs\": ");
  EXPECT_THROW(ReadProvenance(tmp / "r.csv"), FormatError);
}

TEST(Results, MachineInfoNamesVersionAndRevision) {
  const Json j = BuildAndMachineInfo();
  EXPECT_FALSE(j["grop_version"].get<std::string>().empty());
  EXPECT_FALSE(j["git_revision"].get<std::string>().empty());
  EXPECT_GT(j["machine"]["logical_cores"].get<int>(), 0);
  EXPECT_EQ(UtcTimestamp().size(), 20u);
}

// Provenance names files of the results' own work tree relative to the results file, so that a
// published leaderboard reads the same on every clone (issue 47); files elsewhere stay absolute.
TEST(RecordedPath, RelativeInsideTheResultsWorkTreeAbsoluteOutsideIt) {
  TempDir tmp;
  const auto repo = tmp / "repo";
  std::filesystem::create_directories(repo / ".git");
  WriteText(repo / "pairs" / "l.json", "{}");
  WriteText(tmp / "elsewhere" / "w.pt", "w");
  const auto results = repo / "reports" / "board" / "m.csv";
  EXPECT_EQ(RecordedPath(repo / "pairs" / "l.json", results), "../../pairs/l.json");
  EXPECT_EQ(RecordedPath(repo / "reports" / "board" / "." / "x.json", results), "x.json");
  EXPECT_EQ(RecordedPath(tmp / "elsewhere" / "w.pt", results),
            (tmp / "elsewhere" / "w.pt").string());
  // A linked worktree has a .git file, not a folder.
  std::filesystem::create_directories(tmp / "wt");
  WriteText(tmp / "wt" / ".git", "gitdir: ../repo/.git/worktrees/wt\n");
  EXPECT_EQ(RecordedPath(tmp / "wt" / "a" / "l.json", tmp / "wt" / "r.csv"), "a/l.json");
  // Results outside any work tree: absolute, as before this rule.
  EXPECT_EQ(RecordedPath(tmp / "elsewhere" / "w.pt", tmp / "elsewhere" / "r.csv"),
            (tmp / "elsewhere" / "w.pt").string());
  // Read back against the results file, wherever the program runs from.
  EXPECT_EQ(ResolveRecordedPath("../../pairs/l.json", results), repo / "pairs" / "l.json");
  EXPECT_EQ(ResolveRecordedPath("/abs/l.json", results), std::filesystem::path("/abs/l.json"));
  EXPECT_EQ(ResolveRecordedPath("", results), std::filesystem::path());
}

}  // namespace
}  // namespace grop
