#include "reports/inputs.h"

#include <algorithm>
#include <map>
#include <set>

#include "grop/error.h"

namespace grop::reports {

namespace fs = std::filesystem;

namespace {

std::string ShortSha(const std::string& sha) {
  return sha.substr(0, 12);
}

// Reads the list named by a provenance's pairs.path, trying it as written and then relative to the
// results file's folder. Returns the path that worked, or empty.
fs::path FindListFile(const std::string& path, const fs::path& results) {
  if (path.empty()) return {};
  std::error_code ec;
  // Relative to the results file (RecordedPath's rule), then, for files written by other tools,
  // to the working folder.
  const fs::path resolved = ResolveRecordedPath(path, results);
  if (fs::is_regular_file(resolved, ec)) return resolved;
  if (fs::is_regular_file(path, ec)) return path;
  return {};
}

}  // namespace

std::string MethodLabel(const std::string& name, const Json& options) {
  if (!options.is_object() || options.empty()) return name;
  std::string s = name + " (";
  bool first = true;
  for (const auto& [k, v] : options.items()) {  // nlohmann::json objects iterate in key order
    s += (first ? "" : ", ") + k + "=" + (v.is_string() ? v.get<std::string>() : v.dump());
    first = false;
  }
  return s + ")";
}

Inputs LoadInputs(const std::vector<fs::path>& results, const std::vector<fs::path>& pair_lists,
                  const OptionDefaultFn& option_default) {
  Inputs in;
  std::map<std::string, int> by_sha;  // sha256 -> index into in.lists
  std::vector<bool> given;            // lists given explicitly (candidates without provenance)
  auto add_list = [&](PairList list, bool explicit_list) {
    auto it = by_sha.find(list.sha256);
    if (it != by_sha.end()) {
      if (explicit_list) given[it->second] = true;
      return it->second;
    }
    for (const PairList& other : in.lists)
      if (other.name == list.name)
        throw FormatError(list.source.string(), "name",
                          "two different pair lists are both named " + Quoted(list.name) + " (" +
                              other.source.string() + ", sha256 " + ShortSha(other.sha256) +
                              "...; and sha256 " + ShortSha(list.sha256) +
                              "...): their tables would mix; rename one");
    const int i = static_cast<int>(in.lists.size());
    by_sha[list.sha256] = i;
    in.lists.push_back(std::move(list));
    given.push_back(explicit_list);
    return i;
  };
  for (const fs::path& p : pair_lists) add_list(ReadPairList(p), true);

  std::set<std::string> seen_results;
  for (const fs::path& path : results) {
    if (!seen_results.insert(fs::weakly_canonical(path).string()).second)
      throw UsageError(path.string() + ": given twice with --results");
    Run run;
    run.results_path = path;
    run.provenance = ReadProvenance(path);
    const ResultsFile file = ReadResults(path);
    if (file.truncated_tail_bytes)
      in.warnings.push_back(path.string() + ": the last line is incomplete (" +
                            std::to_string(file.truncated_tail_bytes) +
                            " bytes; a run killed mid-write?) and was ignored");
    run.method = path.stem().string();
    if (run.provenance) {
      const std::string prov_file = ProvenancePath(path).string();
      JsonIn j(prov_file);
      const Json& prov = *run.provenance;
      if (const Json* m = j.Find(prov, "method", "")) {
        if (m->is_string()) {
          run.method = m->get<std::string>();
        } else {
          j.Object(*m, "method");
          if (const Json* name = j.Find(*m, "name", "method"))
            run.method = j.String(*name, "method.name");
          if (const Json* opts = j.Find(*m, "options", "method"))
            if (!opts->is_null()) run.options = j.Object(*opts, "method.options");
        }
      }
      const Json& pairs = j.Object(j.Get(prov, "pairs", ""), "pairs");
      const std::string sha = j.String(j.Get(pairs, "sha256", "pairs"), "pairs.sha256");
      std::string list_path, list_name;
      if (const Json* lp = j.Find(pairs, "path", "pairs"); lp && lp->is_string()) list_path = *lp;
      if (const Json* ln = j.Find(pairs, "name", "pairs"); ln && ln->is_string()) list_name = *ln;
      auto it = by_sha.find(sha);
      if (it != by_sha.end()) {
        run.list = it->second;
      } else {
        const fs::path found = FindListFile(list_path, path);
        if (found.empty())
          j.Fail("pairs",
                 "these results were made on pair list " + Quoted(list_name) + " (sha256 " + sha +
                     "), which was not given with --pairs" +
                     (list_path.empty() ? std::string(" and has no pairs.path")
                                        : " and is not at pairs.path " + Quoted(list_path)));
        PairList list = ReadPairList(found);
        if (list.sha256 != sha)
          j.Fail("pairs.sha256", "these results were made on another pair list (sha256 " + sha +
                                     ") than the one at pairs.path \"" + found.string() +
                                     "\" (sha256 " + list.sha256 + ")");
        run.list = add_list(std::move(list), false);
      }
    } else {
      std::vector<int> candidates;
      for (size_t i = 0; i < in.lists.size(); ++i) {
        if (!given[i]) continue;
        const bool all = std::all_of(file.rows.begin(), file.rows.end(), [&](const ResultRow& r) {
          return in.lists[i].IndexOf(r.pair_id) >= 0;
        });
        if (all) candidates.push_back(static_cast<int>(i));
      }
      if (candidates.size() != 1)
        throw FormatError(
            path.string(), "",
            "no provenance file (" + ProvenancePath(path).string() +
                ") to say which pair list these results were made on, and " +
                (candidates.empty() ? std::string("no") : std::to_string(candidates.size())) +
                " of the lists given with --pairs hold all of its pair ids");
      run.list = candidates[0];
      in.warnings.push_back(path.string() + ": no provenance; scored against \"" +
                            in.lists[run.list].name + "\", the only given list holding its pairs");
    }
    run.key = run.method + " " + CanonicalJson(run.options);
    run.eval = Evaluate(in.lists[run.list], file, path.string());
    in.runs.push_back(std::move(run));
  }

  // Labels name only the options that tell a method's runs apart: a runner records every option,
  // defaults included, and a table row reading "ours (checkpoint=..., threads=..., ...)" helps
  // nobody. The full options stay in the key, the CSV and the provenance.
  std::map<std::string, std::vector<Run*>> by_method;
  for (Run& r : in.runs) by_method[r.method].push_back(&r);
  for (auto& [name, runs] : by_method) {
    // Options that only some runs record: older provenance, from before the option was added,
    // takes the method's default for it where that is known.
    if (option_default) {
      std::set<std::string> recorded;
      for (const Run* r : runs)
        for (const auto& [k, v] : r->options.items()) recorded.insert(k);
      for (const std::string& k : recorded) {
        std::optional<Json> d;
        bool asked = false;
        for (Run* r : runs) {
          if (r->options.contains(k)) continue;
          if (!asked) d = option_default(name, k), asked = true;
          if (!d) break;
          r->options[k] = *d;
          r->key = r->method + " " + CanonicalJson(r->options);
        }
      }
    }
    std::set<std::string> varying;
    for (const Run* a : runs)
      for (const auto& [k, v] : a->options.items())
        for (const Run* b : runs)
          if (!b->options.contains(k) || b->options[k] != v) varying.insert(k);
    for (Run* r : runs) {
      Json shown = Json::object();
      for (const std::string& k : varying)
        shown[k] = r->options.contains(k) ? r->options[k] : Json("(unset)");
      r->label = MethodLabel(r->method, shown);
    }
  }

  // Sort lists by name and remap the runs' indices.
  std::vector<int> order(in.lists.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return in.lists[a].name < in.lists[b].name; });
  std::vector<int> new_index(order.size());
  std::vector<PairList> sorted;
  for (size_t k = 0; k < order.size(); ++k) {
    new_index[order[k]] = static_cast<int>(k);
    sorted.push_back(std::move(in.lists[order[k]]));
  }
  in.lists = std::move(sorted);
  for (auto& l : in.lists) l.Reindex();
  for (Run& r : in.runs) r.list = new_index[r.list];
  std::stable_sort(in.runs.begin(), in.runs.end(), [](const Run& a, const Run& b) {
    return std::tie(a.list, a.label, a.key) < std::tie(b.list, b.label, b.key);
  });
  for (size_t i = 1; i < in.runs.size(); ++i)
    if (in.runs[i].list == in.runs[i - 1].list && in.runs[i].key == in.runs[i - 1].key)
      throw UsageError(in.runs[i - 1].results_path.string() + " and " +
                       in.runs[i].results_path.string() + " are both " + in.runs[i].label +
                       " on pair list \"" + in.lists[in.runs[i].list].name +
                       "\": give one results file per method, options and list");
  return in;
}

}  // namespace grop::reports
