#include "grop/method.h"

#include <gtest/gtest.h>

#include "grop/error.h"

namespace grop {
namespace {

Options Make() {
  return Options("m", {OptionSpec::Int("n", 100, "count", 1, 1000),
                       OptionSpec::Double("thr", 0.5, "pixels", 0, 10),
                       OptionSpec::Bool("flag", false, "a switch"),
                       OptionSpec::String("det", "sift", "detector", {"sift", "orb"})});
}

TEST(Options, StartFromDefaultsAndParseTypedValues) {
  Options o = Make();
  EXPECT_EQ(o.Int("n"), 100);
  o.SetFromString("n=7");
  o.SetFromString("thr=1.5");
  o.SetFromString("flag=true");
  o.SetFromString("det=orb");
  EXPECT_EQ(o.Int("n"), 7);
  EXPECT_EQ(o.Double("thr"), 1.5);
  EXPECT_TRUE(o.Bool("flag"));
  EXPECT_EQ(o.String("det"), "orb");
  o.Merge(Json::parse(R"({"n": 9, "thr": 2})"));
  EXPECT_EQ(o.Values()["n"], 9);
  EXPECT_EQ(o.Values()["thr"].get<double>(), 2.0);
}

TEST(Options, RejectUnknownKeysAndBadValuesNamingThem) {
  Options o = Make();
  auto expect_msg = [&](const std::string& kv, const std::string& want) {
    try {
      o.SetFromString(kv);
      ADD_FAILURE() << kv << " accepted";
    } catch (const UsageError& e) {
      EXPECT_NE(std::string(e.what()).find(want), std::string::npos) << e.what();
    }
  };
  expect_msg("bogus=1", "has no option 'bogus'");
  expect_msg("n=abc", "expected an integer");
  expect_msg("n=0", "out of range");
  expect_msg("thr=x", "expected a number");
  expect_msg("flag=maybe", "true or false");
  expect_msg("det=surf", "not one of: sift, orb");
  expect_msg("novalue", "key=value");
  EXPECT_THROW(o.Merge(Json::parse(R"({"n": "7"})")), UsageError);
}

TEST(Options, IntegersBeyond64BitsAndStringsThatAreNotUtf8AreRefused) {
  // tests/fuzz/corpus/options/regression-*: 1e300 was cast to int64_t (undefined), 2^64 - 1 read
  // back as -1, and a Latin-1 string made the run's provenance unwritable.
  Options o("m", {OptionSpec::Int("seed", 0, "any integer"), OptionSpec::String("path", "", "")});
  EXPECT_THROW(o.Merge(Json::parse(R"({"seed": 1e300})")), UsageError);
  EXPECT_THROW(o.Merge(Json::parse(R"({"seed": 18446744073709551615})")), UsageError);
  EXPECT_THROW(o.SetFromString("path=caf\xe9"), UsageError);
  o.Merge(Json::parse(R"({"seed": 3.0, "path": "caf\u00e9"})"));
  EXPECT_EQ(o.Int("seed"), 3);
  EXPECT_EQ(o.String("path"), "caf\xc3\xa9");
}

}  // namespace
}  // namespace grop
