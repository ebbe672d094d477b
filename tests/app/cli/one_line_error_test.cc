// One line per error, whatever the input (issue 47): a newline, a NUL, a megabyte or bytes that
// are not UTF-8 in a text field of each file format GROP reads (results CSV, pair list, options
// file, sweep spec, provenance) or in a flag's value: the refusal is one bounded line on stderr
// with exit 1 or 2, and the input is quoted escaped (grop/error.h), not raw.
#include <gtest/gtest.h>

#include <functional>

#include "grop/error.h"
#include "grop/files.h"
#include "grop/results.h"
#include "run_fixture.h"
#include "test_util.h"

namespace grop {
namespace {

using testing::RunGrop;
using testing::TempDir;

struct Payload {
  const char* name;
  std::string text;
};

std::vector<Payload> Payloads() {
  return {{"newline", "bad\nline"},
          {"nul", std::string("bad\0nul", 7)},
          {"megabyte", std::string(1 << 20, 'M')},
          {"invalid utf-8", "bad\xff\xfe utf8 \xc3"}};
}

// JSON text for a string value with every byte kept: control characters as \u escapes (a raw
// newline is not valid inside a JSON string), other bytes raw, so invalid UTF-8 reaches the parser.
std::string JsonString(const std::string& s) {
  std::string out = "\"";
  for (unsigned char c : s) {
    if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
    } else {
      out += static_cast<char>(c);
    }
  }
  return out + "\"";
}

void ExpectOneBoundedLine(const testing::ProcessResult& r, const std::string& what) {
  EXPECT_TRUE(r.exit_code == 1 || r.exit_code == 2) << what << ": exit " << r.exit_code;
  ASSERT_FALSE(r.err.empty()) << what;
  EXPECT_EQ(r.err.back(), '\n') << what;
  const std::string line = r.err.substr(0, r.err.size() - 1);
  EXPECT_EQ(line.find('\n'), std::string::npos) << what << ": " << Printable(r.err, 400);
  // The program's prefix ("grop: error: ") and suffix (" (see --help)") around OneLine's bound.
  EXPECT_LE(line.size(), kMaxMessageBytes + 40) << what;
  EXPECT_EQ(OneLine(line), line) << what << ": not escaped: " << Printable(line, 400);
}

class OneLineErrors : public ::testing::Test {
 protected:
  void SetUp() override { testing::WriteRunnablePairList(tmp.path(), 4); }
  std::string P(const std::string& name) const { return (tmp / name).string(); }
  TempDir tmp;
};

TEST_F(OneLineErrors, ResultsCsvTextFields) {
  for (const Payload& p : Payloads()) {
    // The field quoted as CSV (a newline inside quotes is a valid field), as a writer would.
    std::string q = "\"";
    for (char c : p.text) q += c == '"' ? std::string("\"\"") : std::string(1, c);
    q += "\"";
    const std::string header = "pair_id,R,score,time_s,status,message\n";
    const std::string r = "1 0 0 0 1 0 0 0 1";
    testing::WriteText(tmp / "id.csv", header + q + "," + r + ",,0.1,ok,\n");
    testing::WriteText(tmp / "status.csv", header + "x," + r + ",,0.1," + q + ",\n");
    testing::WriteText(tmp / "score.csv", header + "x," + r + "," + q + ",0.1,ok,\n");
    for (const char* f : {"id.csv", "status.csv", "score.csv"})
      ExpectOneBoundedLine(RunGrop({"eval", "--pairs", P("pairs.json"), "--results", P(f)}),
                           std::string(p.name) + " in " + f);
  }
}

TEST_F(OneLineErrors, PairListTextFields) {
  const Json list = Json::parse(ReadFile(tmp / "pairs.json"));
  for (const Payload& p : Payloads()) {
    for (const char* field : {"format", "averaging"}) {
      Json bad = list;
      bad[field] = "@@PAYLOAD@@";
      std::string text = bad.dump();
      text.replace(text.find("\"@@PAYLOAD@@\""), 13, JsonString(p.text));
      testing::WriteText(tmp / "bad.json", text);
      ExpectOneBoundedLine(RunGrop({"pairs", "info", P("bad.json")}),
                           std::string(p.name) + " in the list's " + field);
    }
    // Two pairs with the same id: the id is quoted in the message.
    Json dup = list;
    dup["pairs"][0]["id"] = dup["pairs"][1]["id"] = "@@PAYLOAD@@";
    std::string text = dup.dump();
    for (size_t at; (at = text.find("\"@@PAYLOAD@@\"")) != std::string::npos;)
      text.replace(at, 13, JsonString(p.text));
    testing::WriteText(tmp / "dup.json", text);
    ExpectOneBoundedLine(RunGrop({"pairs", "info", P("dup.json")}),
                         std::string(p.name) + " in a duplicate pair id");
  }
}

TEST_F(OneLineErrors, OptionsFileSweepSpecAndFlags) {
  for (const Payload& p : Payloads()) {
    testing::WriteText(tmp / "opts.json", "{" + JsonString(p.text) + ": 1}");
    ExpectOneBoundedLine(RunGrop({"run", "--method", "random", "--pairs", P("pairs.json"), "--out",
                                  P("o.csv"), "--options", P("opts.json")}),
                         std::string(p.name) + " as an option's name");
    testing::WriteText(tmp / "spec.json",
                       R"({"format": "grop-sweep", "version": 1, "name": "s", "out": ")" +
                           P("sweep") + R"(", "methods": [{"name": )" + JsonString(p.text) +
                           R"(}], "pairs": [")" + P("pairs.json") + R"("]})");
    ExpectOneBoundedLine(RunGrop({"sweep", P("spec.json")}),
                         std::string(p.name) + " as a sweep's method name");
    if (p.text.find('\0') != std::string::npos) continue;  // no NUL in an argument
    // One argument may hold at most 128 KiB (Linux's MAX_ARG_STRLEN): 100 KB stands for the
    // megabyte there.
    const std::string arg = p.text.substr(0, 100000);
    ExpectOneBoundedLine(RunGrop({"run", "--method", "random", "--pairs", P("pairs.json"), "--out",
                                  P("o.csv"), "--set", "seed=" + arg}),
                         std::string(p.name) + " in --set");
    ExpectOneBoundedLine(
        RunGrop({"run", "--method", arg, "--pairs", P("pairs.json"), "--out", P("o.csv")}),
        std::string(p.name) + " as --method");
    ExpectOneBoundedLine(RunGrop({"eval", "--pairs", P("pairs.json"), "--results", arg}),
                         std::string(p.name) + " as a file name");
  }
  EXPECT_FALSE(std::filesystem::exists(tmp / "o.csv"));
}

TEST_F(OneLineErrors, ProvenanceTextFields) {
  for (const Payload& p : Payloads()) {
    ASSERT_EQ(RunGrop({"run", "--method", "identity", "--pairs", P("pairs.json"), "--out",
                       P("r.csv"), "--limit", "1"})
                  .exit_code,
              0);
    std::string prov = ReadFile(tmp / "r.json");
    const std::string name = "\"name\": \"identity\"";
    ASSERT_NE(prov.find(name), std::string::npos) << prov;
    prov.replace(prov.find(name), name.size(), "\"name\": " + JsonString(p.text));
    testing::WriteText(tmp / "r.json", prov);
    ExpectOneBoundedLine(RunGrop({"run", "--method", "identity", "--pairs", P("pairs.json"),
                                  "--out", P("r.csv"), "--resume"}),
                         std::string(p.name) + " as the provenance's method");
    std::filesystem::remove(tmp / "r.csv");
    std::filesystem::remove(tmp / "r.json");
  }
}

}  // namespace
}  // namespace grop
