#include "grop/eval.h"

#include <gtest/gtest.h>

#include <cmath>

#include "grop/error.h"
#include "test_util.h"

namespace grop {
namespace {

using testing::MakeSyntheticPairList;

ResultRow Row(const std::string& id, const Mat3& r, Status s = Status::kOk) {
  ResultRow row;
  row.pair_id = id;
  row.R = r;
  row.status = s;
  row.time_s = 0.1;
  return row;
}

// A prediction exactly `deg` degrees away from the pair's ground truth.
Mat3 Off(const Pair& p, double deg) {
  return p.R_gt * RotY(RadFromDeg(deg));
}

TEST(Eval, PooledHandComputedCase) {
  const PairList list = MakeSyntheticPairList(5, {"a"}, 1);
  ResultsFile res;
  const double errs[] = {5, 14.999, 15, 29, 40};
  for (int i = 0; i < 5; ++i)
    res.rows.push_back(Row(list.pairs[i].id, Off(list.pairs[i], errs[i])));
  const EvalReport r = Evaluate(list, res, "r.csv");
  EXPECT_EQ(r.overall.n, 5);
  EXPECT_EQ(r.overall.failures, 0);
  EXPECT_NEAR(r.overall.mean_err_deg, (5 + 14.999 + 15 + 29 + 40) / 5.0, 1e-6);
  EXPECT_NEAR(r.overall.median_err_deg, 15, 1e-6);
  EXPECT_DOUBLE_EQ(r.overall.acc15_pct, 40.0);  // strictly below 15: 5 and 14.999
  EXPECT_DOUBLE_EQ(r.overall.acc30_pct, 80.0);
  EXPECT_NEAR(r.overall.mean_time_s, 0.1, 1e-12);
}

// The one median behind every report (evaluation, strata, `grop pairs info`): order does not
// matter, an even count averages the middle two, and a missing value (NaN) or no values give
// NaN, which the JSON files write as null.
TEST(Eval, MedianIsTheMiddleValueOrTheMeanOfTheMiddleTwo) {
  EXPECT_EQ(Median({3, 1, 2}), 2);
  EXPECT_EQ(Median({4, 1, 3, 2}), 2.5);
  EXPECT_EQ(Median({7}), 7);
  EXPECT_TRUE(std::isnan(Median({})));
  EXPECT_TRUE(std::isnan(Median({1, std::nan(""), 3})));
  EXPECT_TRUE(std::isnan(Median({1, INFINITY})));
  EXPECT_TRUE(NumberOrNull(std::nan("")).is_null());
  EXPECT_EQ(NumberOrNull(2.5), Json(2.5));
}

TEST(Eval, MissingErrorAndNonRotationsCountAsIdentityFailures) {
  const PairList list = MakeSyntheticPairList(4, {"a"}, 2);
  ResultsFile res;
  res.rows.push_back(Row(list.pairs[0].id, list.pairs[0].R_gt));  // exact
  res.rows.push_back(
      Row(list.pairs[1].id, list.pairs[1].R_gt, Status::kError));  // error: ignored R
  ResultRow bad = Row(list.pairs[2].id, Mat3::Identity());
  bad.R.reset();
  bad.R_problem = "R has 8 numbers, expected 9";
  res.rows.push_back(bad);
  // pairs[3] missing.
  const EvalReport r = Evaluate(list, res, "r.csv");
  EXPECT_EQ(r.overall.failures, 3);
  EXPECT_EQ(r.missing, 1);
  const double expected =
      (0 + list.pairs[1].angle_deg + list.pairs[2].angle_deg + list.pairs[3].angle_deg) / 4;
  EXPECT_NEAR(r.overall.mean_err_deg, expected, 1e-6);
  EXPECT_NE(r.outcomes[2].problem.find("8 numbers"), std::string::npos);
  EXPECT_NE(FormatEvalReport(r).find("failures: 3 of 4"), std::string::npos);
}

TEST(Eval, FallbacksAreScoredAsGivenAndCounted) {
  const PairList list = MakeSyntheticPairList(2, {"a"}, 3);
  ResultsFile res;
  res.rows.push_back(Row(list.pairs[0].id, Off(list.pairs[0], 10), Status::kFallback));
  res.rows.push_back(Row(list.pairs[1].id, Off(list.pairs[1], 20)));
  const EvalReport r = Evaluate(list, res, "r.csv");
  EXPECT_EQ(r.overall.fallbacks, 1);
  EXPECT_EQ(r.overall.failures, 0);
  EXPECT_NEAR(r.overall.mean_err_deg, 15, 1e-6);
}

TEST(Eval, PerObjectAveragingIsTheMeanOfObjectMeans) {
  // Object a: 3 pairs with errors 10, 10, 10; object b: 1 pair with error 50.
  // Per-object: mean (10 + 50) / 2 = 30, Acc@30 (100 + 0) / 2 = 50. Pooled would give 20 and 75.
  PairList list = MakeSyntheticPairList(4, {"a"}, 4, Averaging::kPerObject);
  list.pairs[3].object = "b";
  ResultsFile res;
  for (int i = 0; i < 3; ++i) res.rows.push_back(Row(list.pairs[i].id, Off(list.pairs[i], 10)));
  res.rows.push_back(Row(list.pairs[3].id, Off(list.pairs[3], 50)));
  const EvalReport r = Evaluate(list, res, "r.csv");
  EXPECT_NEAR(r.overall.mean_err_deg, 30, 1e-6);
  EXPECT_NEAR(r.overall.acc30_pct, 50, 1e-9);
  EXPECT_NEAR(r.overall.median_err_deg, 30, 1e-6);
  EXPECT_EQ(r.overall.n, 4);
  EXPECT_NEAR(r.per_object.at("a").mean_err_deg, 10, 1e-6);
  EXPECT_EQ(r.per_object.at("b").n, 1);
  list.averaging = Averaging::kPooled;
  const EvalReport pooled = Evaluate(list, res, "r.csv");
  EXPECT_NEAR(pooled.overall.mean_err_deg, 20, 1e-6);
  EXPECT_NEAR(pooled.overall.acc30_pct, 75, 1e-9);
  const Json j = EvalReportToJson(r);
  for (const char* key : {"n", "failures", "mean_err_deg", "median_err_deg", "acc15_pct",
                          "acc30_pct", "per_object", "averaging", "pairs_sha256"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["averaging"], "per-object");
  EXPECT_TRUE(j["per_object"]["b"].contains("acc15_pct"));
}

TEST(Eval, RejectsUnknownAndDuplicatePairIds) {
  const PairList list = MakeSyntheticPairList(2, {"a"}, 5);
  ResultsFile res;
  res.rows.push_back(Row("nope", Mat3::Identity()));
  res.rows.back().line = 2;
  try {
    Evaluate(list, res, "r.csv");
    ADD_FAILURE();
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("r.csv: line 2, column pair_id"), std::string::npos);
  }
  res.rows = {Row(list.pairs[0].id, Mat3::Identity()), Row(list.pairs[0].id, Mat3::Identity())};
  EXPECT_THROW(Evaluate(list, res, "r.csv"), FormatError);
}

TEST(Eval, RefusesResultsMadeOnAnotherList) {
  const PairList list = MakeSyntheticPairList(2, {"a"}, 6);
  const Json good = {{"pairs", {{"sha256", list.sha256}}}};
  EXPECT_NO_THROW(CheckProvenanceMatches(good, list, "r.json"));
  const Json other = {{"pairs", {{"sha256", "deadbeef"}}}};
  try {
    CheckProvenanceMatches(other, list, "r.json");
    ADD_FAILURE();
  } catch (const FormatError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("deadbeef"), std::string::npos);
    EXPECT_NE(m.find(list.sha256), std::string::npos);
  }
}

TEST(Eval, EmptyListGivesNoNumbersRatherThanACrash) {
  PairList list = MakeSyntheticPairList(0, {"a"}, 7);
  const EvalReport r = Evaluate(list, ResultsFile{}, "r.csv");
  EXPECT_EQ(r.overall.n, 0);
  EXPECT_TRUE(EvalReportToJson(r)["mean_err_deg"].is_null());
}

}  // namespace
}  // namespace grop
