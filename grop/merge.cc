#include "grop/merge.h"

#include <map>
#include <stdexcept>

#include "grop/error.h"
#include "grop/files.h"
#include "grop/pair_list.h"
#include "grop/results.h"
#include "grop/runner.h"

namespace grop {

MergeSummary MergeShards(const std::vector<std::filesystem::path>& shards,
                         const std::filesystem::path& out,
                         const std::optional<std::filesystem::path>& pairs_path) {
  if (shards.empty()) throw UsageError("grop merge: no shard files given");
  std::error_code ec;
  for (const auto& s : shards)
    if (std::filesystem::equivalent(s, out, ec))
      throw UsageError("--out " + out.string() + " is one of the shard files");
  const OutputLock output_lock = OutputLock::Acquire(out);

  std::vector<Json> provs;
  for (const auto& s : shards) {
    auto p = ReadProvenance(s);
    if (!p)
      throw FormatError(s.string(), "",
                        "no provenance file beside it (" + ProvenancePath(s).string() +
                            "): cannot check which method, options and list made it");
    provs.push_back(*p);
  }
  const std::string first = ProvenancePath(shards[0]).string();
  auto field = [](const Json& j, const char* a, const char* b) -> Json {
    if (!j.contains(a) || !j[a].is_object() || !j[a].contains(b)) return nullptr;
    return j[a][b];
  };
  for (size_t i = 1; i < shards.size(); ++i) {
    const std::string here = ProvenancePath(shards[i]).string();
    for (const auto& [a, b, what] : std::vector<std::tuple<const char*, const char*, const char*>>{
             {"method", "name", "method"},
             {"method", "options", "options"},
             {"pairs", "sha256", "pair list (sha256)"}}) {
      // Options: those that can change results (shards may differ in threads).
      const bool options = std::string_view(b) == "options";
      const Json x = options ? ResultOptions(provs[0]) : field(provs[0], a, b);
      const Json y = options ? ResultOptions(provs[i]) : field(provs[i], a, b);
      if (x != y)
        throw FormatError(here, std::string(a) + "." + b,
                          std::string("another ") + what + " than " + first + ": " + y.dump() +
                              " vs " + x.dump());
    }
  }
  // The shards' input files (a learned method's weights) by content, where they record them.
  for (size_t i = 1; i < shards.size(); ++i)
    if (ResultInputs(provs[0]) != ResultInputs(provs[i]))
      throw FormatError(ProvenancePath(shards[i]).string(), "method.inputs",
                        "other input files than " + first + ": " + ResultInputs(provs[i]).dump() +
                            " vs " + ResultInputs(provs[0]).dump());
  const Json sha = field(provs[0], "pairs", "sha256");
  if (!sha.is_string()) throw FormatError(first, "pairs.sha256", "missing");

  std::filesystem::path list_path;
  if (pairs_path) {
    list_path = *pairs_path;
  } else {
    const Json p = field(provs[0], "pairs", "path");
    if (!p.is_string() || p.get<std::string>().empty())
      throw UsageError(first + " records no pair list path: give it with --pairs");
    list_path = ResolveRecordedPath(p.get<std::string>(), shards[0]);
  }
  const PairList list = ReadPairList(list_path);
  if (list.sha256 != sha.get<std::string>())
    throw FormatError(list_path.string(), "sha256",
                      "this list (sha256 " + list.sha256 +
                          ") is not the one the shards were made on (" + sha.get<std::string>() +
                          ")");

  std::vector<std::optional<ResultRow>> by_index(list.pairs.size());
  std::vector<std::string> from(list.pairs.size());
  for (const auto& s : shards) {
    const ResultsFile rf = ReadResults(s);
    if (rf.truncated_tail_bytes)
      throw FormatError(s.string(), "",
                        "its last line is incomplete (a killed run): finish it with grop run "
                        "--resume first");
    for (const ResultRow& r : rf.rows) {
      const int i = list.IndexOf(r.pair_id);
      const std::string where = "line " + std::to_string(r.line);
      if (i < 0)
        throw FormatError(s.string(), where,
                          "pair " + Quoted(r.pair_id) + " is not in the pair list");
      if (by_index[i])
        throw FormatError(
            s.string(), where,
            "pair " + Quoted(r.pair_id) + " is also in " + from[i] + ": the shards overlap");
      by_index[i] = r;
      from[i] = s.string();
    }
  }
  size_t missing = 0;
  std::string examples;
  for (size_t i = 0; i < by_index.size(); ++i) {
    if (by_index[i]) continue;
    if (missing++ < 3) examples += (examples.empty() ? "" : ", ") + list.pairs[i].id;
  }
  if (missing)
    throw FormatError(
        "", "",
        "the shards do not cover the pair list: " + std::to_string(missing) + " of " +
            std::to_string(list.pairs.size()) + " pairs are in none of them (e.g. " + examples +
            "); run the missing shards (or --resume the unfinished ones) and merge again");

  std::string csv = std::string(kResultsHeader) + "\n";
  for (const auto& r : by_index) csv += FormatResultRow(*r);

  Json prov = provs[0];
  prov["shard"] = {{"index", 0}, {"count", 1}};
  prov["status"] = "complete";
  prov.erase("sessions");
  prov.erase("counts");
  std::string start, end;
  Json merged = Json::array();
  for (size_t i = 0; i < shards.size(); ++i) {
    const Json& p = provs[i];
    // Times that are not strings are ignored (value() with a string default threw json's
    // type_error on "start_time": 5; tests/fuzz/fuzz_provenance).
    auto text = [&](const char* key) {
      const auto it = p.find(key);
      return it != p.end() && it->is_string() ? it->get<std::string>() : std::string();
    };
    const std::string s = text("start_time"), e = text("end_time");
    if (!s.empty() && (start.empty() || s < start)) start = s;
    if (e > end) end = e;
    merged.push_back({{"file", RecordedPath(shards[i], out)},
                      {"shard", p.value("shard", Json())},
                      {"status", p.value("status", Json())},
                      {"sessions", p.value("sessions", Json::array())}});
  }
  prov["start_time"] = start;
  prov["end_time"] = end;
  prov["merged_from"] = merged;
  prov["merged_at"] = UtcTimestamp();
  prov["counts"] = {{"selected", list.pairs.size()}, {"done", list.pairs.size()}};
  prov["pairs"]["path"] = RecordedPath(list_path, out);
  const Json build = BuildAndMachineInfo();
  prov["merged_by"] = {{"grop_version", build["grop_version"]},
                       {"git_revision", build["git_revision"]}};
  // Results first: a provenance file never describes a CSV that is not there yet.
  WriteFileAtomic(out, csv);
  WriteFileAtomic(ProvenancePath(out), prov.dump(2) + "\n");
  return {list.pairs.size(), shards.size()};
}

}  // namespace grop
