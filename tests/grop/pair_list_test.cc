#include "grop/pair_list.h"

#include <gtest/gtest.h>

#include "grop/error.h"
#include "grop/files.h"
#include "test_util.h"

namespace grop {
namespace {

using testing::MakeSyntheticPairList;
using testing::TempDir;

// Expects parsing `text` to fail with a message that names the file and contains `field`.
void ExpectPairListRejected(const std::string& text, const std::string& field,
                            const std::string& what = "") {
  try {
    ParsePairList(text, "bad.json");
    ADD_FAILURE() << "accepted; expected an error on " << field;
  } catch (const FormatError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind("bad.json: ", 0), 0u) << m;
    EXPECT_NE(m.find(field), std::string::npos) << m;
    if (!what.empty()) {
      EXPECT_NE(m.find(what), std::string::npos) << m;
    }
  }
}

std::string Sealed(PairList list) {
  return SerializePairList(list);
}

TEST(PairList, WriteReadRoundTripKeepsEveryField) {
  PairList list = MakeSyntheticPairList(20, {"cat", "duck"}, 3, Averaging::kPerObject);
  list.pairs[0].query.extra["mask"] = "masks/0001.png";
  list.pairs[1].extra["note"] = "kept";
  list.pairs[2].query.inplane_deg = -37.5;
  list.extra["description"] = "test list";
  TempDir tmp;
  WritePairList(tmp / "l.json", list);
  const PairList back = ReadPairList(tmp / "l.json");
  EXPECT_EQ(back.name, list.name);
  EXPECT_EQ(back.averaging, Averaging::kPerObject);
  EXPECT_EQ(back.dataset, list.dataset);
  EXPECT_EQ(back.protocol, list.protocol);
  EXPECT_EQ(back.extra, list.extra);
  ASSERT_EQ(back.pairs.size(), 20u);
  for (size_t i = 0; i < 20; ++i) {
    const Pair &a = list.pairs[i], &b = back.pairs[i];
    EXPECT_EQ(a.id, b.id);
    EXPECT_EQ(a.object, b.object);
    EXPECT_EQ(a.R_gt, b.R_gt);  // shortest round-trip numbers: exact
    EXPECT_EQ(a.reference.R, b.reference.R);
    EXPECT_EQ(a.query.K, b.query.K);
    EXPECT_EQ(a.query.bbox, b.query.bbox);
    EXPECT_EQ(a.query.inplane_deg, b.query.inplane_deg);
    EXPECT_EQ(a.query.extra, b.query.extra);
    EXPECT_EQ(a.extra, b.extra);
  }
  EXPECT_EQ(back.sha256, list.sha256);
  EXPECT_EQ(back.IndexOf("p00007"), 7);
  EXPECT_EQ(back.IndexOf("nope"), -1);
  // Serialising what was read gives the same bytes.
  PairList again = back;
  EXPECT_EQ(SerializePairList(again), ReadFile(tmp / "l.json"));
}

TEST(PairList, HashIgnoresWhitespaceAndKeyOrderButNotContent) {
  const std::string text = Sealed(MakeSyntheticPairList(5, {"a"}, 1));
  const Json doc = Json::parse(text);
  // Re-indented: still accepted, same hash.
  const PairList pretty = ParsePairList(doc.dump(4), "pretty.json");
  EXPECT_EQ(pretty.sha256, doc["sha256"].get<std::string>());
  // Integers written as 1 instead of 1.0 hash alike.
  Json ints = doc;
  ints["pairs"][0]["reference"]["K"][8] = 1;
  EXPECT_EQ(ParsePairList(ints.dump(), "ints.json").sha256, pretty.sha256);
  // A changed number changes the hash and is refused, naming both hashes.
  Json edited = doc;
  edited["pairs"][0]["reference"]["bbox"][0] = 1.25;
  try {
    ParsePairList(edited.dump(), "edited.json");
    ADD_FAILURE() << "edited list accepted";
  } catch (const FormatError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("edited.json: sha256"), std::string::npos) << m;
    EXPECT_NE(m.find(doc["sha256"].get<std::string>()), std::string::npos) << m;
    EXPECT_NE(m.find(CanonicalPairsSha256(edited["pairs"])), std::string::npos) << m;
  }
}

TEST(PairList, SealingAcceptsAListWithoutCountOrHash) {
  Json doc = Json::parse(Sealed(MakeSyntheticPairList(3, {"a"}, 2)));
  const std::string sha = doc["sha256"];
  doc.erase("sha256");
  doc.erase("count");
  EXPECT_THROW(ParsePairList(doc.dump(), "x.json"), FormatError);
  const PairList l = ParsePairList(doc.dump(), "x.json", {.verify_seal = false});
  EXPECT_EQ(l.sha256, sha);
}

class MalformedPairList : public ::testing::Test {
 protected:
  Json doc = Json::parse(Sealed(MakeSyntheticPairList(4, {"a", "b"}, 5)));
  // Re-seals after an edit so that only the edit is wrong.
  std::string Text(Json d) {
    if (d.contains("pairs") && d["pairs"].is_array()) {
      bool sealable = true;
      try {
        d["sha256"] = CanonicalPairsSha256(d["pairs"]);
      } catch (...) {
        sealable = false;
      }
      if (sealable) d["count"] = d["pairs"].size();
    }
    return d.dump(1);
  }
};

TEST(PairList, ANumberBeyondDoubleIsAFormatErrorNamingTheFile) {
  // nlohmann's parser throws out_of_range for 1e400, which escaped every JSON reader of GROP
  // (tests/fuzz/corpus/*/regression-number-overflow*).
  try {
    ParsePairList(R"({"format": "grop-pairs", "version": 1e400})", "big.json");
    ADD_FAILURE() << "accepted";
  } catch (const FormatError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("big.json: not valid JSON: number overflow", 0), 0u)
        << e.what();
  }
}

// JsonIn::Integer, under every integer field: 2^64 - 1 read as -1 before.
TEST(JsonIn, AnIntegerBeyondInt64IsAnErrorNotAWrap) {
  const JsonIn in("f.json");
  EXPECT_EQ(in.Integer(Json::parse("9223372036854775807"), "n"), INT64_MAX);
  EXPECT_EQ(in.Integer(Json::parse("-3"), "n"), -3);
  try {
    in.Integer(Json::parse("18446744073709551615"), "n");
    ADD_FAILURE() << "accepted";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("f.json: n: expected an integer"), std::string::npos)
        << e.what();
  }
}

TEST_F(MalformedPairList, TruncatedJson) {
  const std::string t = Text(doc);
  ExpectPairListRejected(t.substr(0, t.size() / 2), "", "truncated");
}

TEST_F(MalformedPairList, WrongFormatOrVersion) {
  Json d = doc;
  d["version"] = 2;
  ExpectPairListRejected(Text(d), "version", "unsupported version 2");
  d = doc;
  d["format"] = "other";
  ExpectPairListRejected(Text(d), "format");
}

TEST_F(MalformedPairList, MissingFields) {
  for (const char* key : {"name", "dataset", "protocol", "averaging", "pairs", "format"}) {
    Json d = doc;
    d.erase(key);
    ExpectPairListRejected(Text(d), key, "missing field");
  }
  for (const char* key : {"id", "object", "reference", "query", "R_gt", "angle_deg"}) {
    Json d = doc;
    d["pairs"][2].erase(key);
    ExpectPairListRejected(Text(d), std::string("pairs[2].") + key, "missing field");
  }
  for (const char* key : {"image", "K", "R", "bbox"}) {
    Json d = doc;
    d["pairs"][1]["query"].erase(key);
    ExpectPairListRejected(Text(d), std::string("pairs[1].query.") + key, "missing field");
  }
  Json d = doc;
  d["dataset"].erase("root");
  ExpectPairListRejected(Text(d), "dataset.root", "missing field");
}

TEST_F(MalformedPairList, WrongArrayLengthsAndTypes) {
  Json d = doc;
  d["pairs"][3]["reference"]["K"].erase(8);
  ExpectPairListRejected(Text(d), "pairs[3].reference.K", "expected 9 numbers, got 8");
  d = doc;
  d["pairs"][0]["query"]["bbox"].push_back(1);
  ExpectPairListRejected(Text(d), "pairs[0].query.bbox", "expected 4 numbers, got 5");
  d = doc;
  d["pairs"][0]["R_gt"][4] = "x";
  ExpectPairListRejected(Text(d), "pairs[0].R_gt[4]", "expected a number");
  d = doc;
  d["pairs"] = Json::object();
  ExpectPairListRejected(Text(d), "pairs", "expected an array");
  d = doc;
  d["averaging"] = "mean";
  ExpectPairListRejected(Text(d), "averaging");
}

TEST_F(MalformedPairList, DuplicatePairId) {
  Json d = doc;
  d["pairs"][3]["id"] = d["pairs"][1]["id"];
  ExpectPairListRejected(Text(d), "pairs[3].id", "duplicate id");
}

TEST_F(MalformedPairList, InconsistentGroundTruth) {
  Json d = doc;
  // The inverse instead of query-from-reference.
  Mat3 gt = JsonIn("").Mat3At(d["pairs"][0]["R_gt"], "");
  d["pairs"][0]["R_gt"] = JsonFromMat3(gt.transpose());
  ExpectPairListRejected(Text(d), "pairs[0].R_gt", "query.R * reference.R^T");
  d = doc;
  d["pairs"][1]["angle_deg"] = d["pairs"][1]["angle_deg"].get<double>() * 3.14159 / 180;
  ExpectPairListRejected(Text(d), "pairs[1].angle_deg", "is not the angle");
  d = doc;
  d["pairs"][2]["reference"]["R"][0] = 3.0;
  ExpectPairListRejected(Text(d), "pairs[2].reference.R", "not a rotation");
}

TEST_F(MalformedPairList, CountMismatch) {
  Json d = doc;
  d["count"] = 99;
  ExpectPairListRejected(d.dump(), "count", "99 but the list holds 4");
}

}  // namespace
}  // namespace grop

namespace grop {
namespace {

TEST(CanonicalJson, WritesNumbersAsPythonRepr) {
  // Expected strings are Python 3's repr() of the same doubles.
  const std::pair<double, const char*> cases[] = {
      {0.0, "0.0"},
      {1.0, "1.0"},
      {-0.5, "-0.5"},
      {1e-05, "1e-05"},
      {0.0001, "0.0001"},
      {1.5e-07, "1.5e-07"},
      {1e16, "1e+16"},
      {1e15, "1000000000000000.0"},
      {123456789012345678.0, "1.2345678901234568e+17"},
      {-0.30469909007798063, "-0.3046990900779806"},  // nlohmann's Grisu2 prints 17 digits
      {572.4114, "572.4114"},
      {0.1 + 0.2, "0.30000000000000004"},
      {100.0, "100.0"}};
  for (const auto& [v, want] : cases) EXPECT_EQ(ReprDouble(v), want) << want;
  EXPECT_EQ(CanonicalJson(Json::parse(R"({"b": [1, 2.5, true, null], "a": "x\ny"})")),
            R"({"a":"x\ny","b":[1.0,2.5,true,null]})");
  EXPECT_THROW(ReprDouble(std::nan("")), std::invalid_argument);
}

}  // namespace
}  // namespace grop
