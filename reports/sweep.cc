#include "reports/sweep.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <tuple>

#include "grop/error.h"
#include "grop/files.h"
#include "grop/pair_list.h"
#include "grop/results.h"
#include "grop/sha256.h"
#include "reports/inputs.h"
#include "reports/text.h"

namespace grop::reports {

namespace fs = std::filesystem;

namespace {

// Merges `over` into `base` (top-level keys; later wins).
Json Merge(Json base, const Json& over) {
  for (const auto& [k, v] : over.items()) base[k] = v;
  return base;
}

std::string ValueText(const Json& v) {
  return v.is_string() ? v.get<std::string>() : v.dump();
}

// Option values as the runner may record them: the same JSON, or the same text ("false" and false,
// "5000" and 5000) when one side came from `--set key=value`.
bool SameOption(const Json& a, const Json& b) {
  if (a == b) return true;
  if (a.is_string() == b.is_string()) return false;
  const std::string ta = ValueText(a), tb = ValueText(b);
  if (ta == tb) return true;
  try {
    size_t ia = 0, ib = 0;
    const double da = std::stod(ta, &ia), db = std::stod(tb, &ib);
    return ia == ta.size() && ib == tb.size() && da == db;
  } catch (const std::exception&) {
    return false;
  }
}

constexpr size_t kMaxCombinations = 10000;

std::string Level(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

}  // namespace

const char* JobStateName(JobState s) {
  switch (s) {
    case JobState::kDone:
      return "done";
    case JobState::kMissing:
      return "missing";
    case JobState::kPartial:
      return "partial";
    case JobState::kStale:
      return "stale";
  }
  return "?";
}

SweepSpec ParseSweepSpec(std::string_view text, const std::string& file) {
  JsonIn in(file);
  const Json doc = in.Parse(text);
  in.Object(doc, "");
  if (in.String(in.Get(doc, "format", ""), "format") != kSweepFormat)
    in.Fail("format", std::string("expected \"") + kSweepFormat + "\"");
  if (in.Integer(in.Get(doc, "version", ""), "version") != kSweepVersion)
    in.Fail("version", "expected " + std::to_string(kSweepVersion));
  static const std::set<std::string> known = {"format",  "version", "name", "description", "out",
                                              "methods", "pairs",   "run",  "report"};
  for (const auto& [k, v] : doc.items())
    if (!known.count(k)) in.Fail(k, "unknown field");
  SweepSpec s;
  s.name = in.String(in.Get(doc, "name", ""), "name");
  if (const Json* d = in.Find(doc, "description", "")) s.description = in.String(*d, "description");
  s.out = in.String(in.Get(doc, "out", ""), "out");
  if (const Json* r = in.Find(doc, "run", "")) s.run = in.Object(*r, "run");
  if (const Json* r = in.Find(doc, "report", "")) {
    in.Object(*r, "report");
    if (const Json* v = in.Find(*r, "seed", "report"))
      s.report.seed = static_cast<uint64_t>(in.Integer(*v, "report.seed"));
    if (const Json* v = in.Find(*r, "bootstrap", "report"))
      s.report.bootstrap = static_cast<int>(in.Integer(*v, "report.bootstrap"));
    try {
      s.report.Check();
    } catch (const UsageError& e) {
      in.Fail("report", e.what());
    }
  }

  const Json& methods = in.Array(in.Get(doc, "methods", ""), "methods");
  if (methods.empty()) in.Fail("methods", "no methods");
  for (size_t i = 0; i < methods.size(); ++i) {
    const std::string path = "methods[" + std::to_string(i) + "]";
    const Json& m = in.Object(methods[i], path);
    for (const auto& [k, v] : m.items())
      if (k != "name" && k != "options" && k != "variants" && k != "grid")
        in.Fail(path + "." + k, "unknown field");
    const std::string name = in.String(in.Get(m, "name", path), path + ".name");
    Json base = Json::object();
    if (const Json* o = in.Find(m, "options", path)) base = in.Object(*o, path + ".options");
    std::vector<std::pair<std::string, Json>> variants;
    if (const Json* vs = in.Find(m, "variants", path)) {
      in.Array(*vs, path + ".variants");
      for (size_t k = 0; k < vs->size(); ++k) {
        const std::string vp = path + ".variants[" + std::to_string(k) + "]";
        const Json& v = in.Object((*vs)[k], vp);
        Json opts = Json::object();
        if (const Json* o = in.Find(v, "options", vp)) opts = in.Object(*o, vp + ".options");
        std::string label = MethodLabel("", opts);
        if (const Json* l = in.Find(v, "label", vp)) label = in.String(*l, vp + ".label");
        variants.emplace_back(label, opts);
      }
    }
    if (variants.empty()) variants.emplace_back("", Json::object());
    // Grid: the cartesian product, first key varying slowest.
    std::vector<std::pair<std::string, Json>> grid = {{"", Json::object()}};
    if (const Json* g = in.Find(m, "grid", path)) {
      in.Object(*g, path + ".grid");
      for (const auto& [key, values] : g->items()) {
        in.Array(values, path + ".grid." + key);
        if (values.empty()) in.Fail(path + ".grid." + key, "no values");
        // A product that is not a sweep but a typo (or a fuzzer's input) would take all the
        // memory before anything runs: at most kMaxCombinations runs of one method.
        if (grid.size() * values.size() * variants.size() > kMaxCombinations)
          in.Fail(path + ".grid", "expands to more than " + std::to_string(kMaxCombinations) +
                                      " runs of the method (variants x grid values)");
        std::vector<std::pair<std::string, Json>> next;
        for (const auto& [label, opts] : grid)
          for (const Json& v : values) {
            Json o = opts;
            o[key] = v;
            next.emplace_back(label + (label.empty() ? "" : ", ") + key + "=" + ValueText(v), o);
          }
        grid = std::move(next);
      }
    }
    for (const auto& [vlabel, vopts] : variants)
      for (const auto& [glabel, gopts] : grid) {
        SweepMethod sm;
        sm.name = name;
        sm.options = Merge(Merge(base, vopts), gopts);
        sm.variant = vlabel + (vlabel.empty() || glabel.empty() ? "" : ", ") + glabel;
        s.methods.push_back(std::move(sm));
      }
  }

  const Json& pairs = in.Array(in.Get(doc, "pairs", ""), "pairs");
  if (pairs.empty()) in.Fail("pairs", "no pair lists");
  for (size_t i = 0; i < pairs.size(); ++i) {
    const std::string path = "pairs[" + std::to_string(i) + "]";
    if (pairs[i].is_string()) {
      s.pairs.emplace_back(pairs[i].get<std::string>());
      continue;
    }
    const Json& p = in.Object(pairs[i], path);
    const std::string tmpl = in.String(in.Get(p, "template", path), path + ".template");
    const size_t at = tmpl.find("{jitter}");
    if (at == std::string::npos) in.Fail(path + ".template", "has no \"{jitter}\"");
    const Json& levels = in.Array(in.Get(p, "jitter", path), path + ".jitter");
    if (levels.empty()) in.Fail(path + ".jitter", "no levels");
    for (size_t k = 0; k < levels.size(); ++k) {
      const double v = in.Number(levels[k], path + ".jitter[" + std::to_string(k) + "]");
      if (v < 0) in.Fail(path + ".jitter[" + std::to_string(k) + "]", "must be >= 0");
      std::string f = tmpl;
      f.replace(at, 8, Level(v));
      s.pairs.emplace_back(f);
    }
  }
  return s;
}

SweepSpec ReadSweepSpec(const fs::path& path) {
  return ParseSweepSpec(ReadFile(path), path.string());
}

fs::path SweepResultsPath(const SweepSpec& spec, const SweepMethod& m, const std::string& list) {
  std::string stem = Slug(m.name);
  if (!m.options.empty()) stem += "-" + Sha256Hex(CanonicalJson(m.options)).substr(0, 8);
  return spec.out / "results" / Slug(list) / (stem + ".csv");
}

std::vector<SweepJob> PlanSweep(const SweepSpec& spec) {
  std::vector<SweepJob> jobs;
  std::set<fs::path> targets;
  for (const fs::path& lp : spec.pairs) {
    const PairList list = ReadPairList(lp);
    for (const SweepMethod& m : spec.methods) {
      SweepJob job;
      job.method = m;
      job.pairs = lp;
      job.pairs_name = list.name;
      job.pairs_sha256 = list.sha256;
      job.results = SweepResultsPath(spec, m, list.name);
      if (!targets.insert(job.results).second)
        throw UsageError(spec.name + ": two jobs would write " + job.results.string() +
                         " (the same method and options listed twice, or two lists named \"" +
                         list.name + "\")");
      std::error_code ec;
      if (!fs::exists(job.results, ec)) {
        job.state = JobState::kMissing;
        jobs.push_back(std::move(job));
        continue;
      }
      const auto prov = ReadProvenance(job.results);
      std::string why;
      if (!prov) {
        why = "no provenance";
      } else {
        const Json& p = *prov;
        const Json method = p.contains("method") ? p["method"] : Json();
        const std::string name =
            method.is_object() && method.contains("name") && method["name"].is_string()
                ? method["name"].get<std::string>()
                : "";
        const Json opts =
            method.is_object() && method.contains("options") && method["options"].is_object()
                ? method["options"]
                : Json::object();
        const std::string sha = p.contains("pairs") && p["pairs"].is_object() &&
                                        p["pairs"].contains("sha256") &&
                                        p["pairs"]["sha256"].is_string()
                                    ? p["pairs"]["sha256"].get<std::string>()
                                    : "";
        if (name != m.name) {
          why = "method " + Quoted(name) + " instead of " + Quoted(m.name);
        } else if (sha != list.sha256) {
          why = "made on pair list sha256 " + sha.substr(0, 12) + "..., not " +
                list.sha256.substr(0, 12) + "...";
        } else {
          for (const auto& [k, v] : m.options.items())
            if (!opts.contains(k) || !SameOption(opts[k], v)) {
              why = "option " + k + "=" + (opts.contains(k) ? ValueText(opts[k]) : "(unset)") +
                    " instead of " + ValueText(v);
              break;
            }
        }
      }
      if (!why.empty()) {
        job.state = JobState::kStale;
        job.why = why;
      } else {
        const ResultsFile rf = ReadResults(job.results);
        std::set<std::string> ids;
        for (const ResultRow& row : rf.rows)
          if (list.IndexOf(row.pair_id) >= 0) ids.insert(row.pair_id);
        if (ids.size() < list.pairs.size()) {
          job.state = JobState::kPartial;
          job.why =
              std::to_string(ids.size()) + " of " + std::to_string(list.pairs.size()) + " pairs";
        } else {
          job.state = JobState::kDone;
        }
      }
      jobs.push_back(std::move(job));
    }
  }
  return jobs;
}

std::string JobName(const SweepJob& job) {
  return job.method.name + (job.method.variant.empty() ? "" : " [" + job.method.variant + "]") +
         " on " + job.pairs_name;
}

SweepSummary RunSweep(const SweepSpec& spec, const RunOneFn& run_one,
                      const OptionDefaultFn& option_default) {
  // One sweep at a time in a folder: its plan and its jobs' files are this process's.
  const OutputLock output_lock = OutputLock::Acquire(spec.out);
  SweepSummary summary;
  const std::vector<SweepJob> plan = PlanSweep(spec);
  if (!run_one) {
    int pending = 0;
    for (const SweepJob& job : plan) pending += job.state != JobState::kDone;
    if (pending)
      throw IoError(spec.name + ": " + std::to_string(pending) + " of " +
                    std::to_string(plan.size()) +
                    " jobs have no complete results, and this build cannot run methods (grop "
                    "run, issue 5); see `grop sweep --plan`");
  }
  // A job that cannot run (a variant's weights not trained, a bad option) does not stop the
  // others: each failure is kept with its reason and reported once every other job has run.
  std::string failed;
  int failures = 0;
  for (const SweepJob& job : plan) {
    if (job.state == JobState::kDone) {
      ++summary.done_before;
      continue;
    }
    if (job.state == JobState::kStale) {
      fs::rename(job.results, job.results.string() + ".stale");
      const fs::path prov = ProvenancePath(job.results);
      std::error_code ec;
      if (fs::exists(prov, ec)) fs::rename(prov, prov.string() + ".stale");
    }
    fs::create_directories(job.results.parent_path());
    try {
      run_one(job, spec.run);
      ++summary.ran;
    } catch (const SweepInterrupted&) {
      throw;
    } catch (const std::exception& e) {
      ++failures;
      failed += (failed.empty() ? " " : "; ") + JobName(job) + ": " + e.what();
    }
  }
  if (failures)
    throw UsageError(spec.name + ": " + std::to_string(failures) + " of " +
                     std::to_string(plan.size()) +
                     " jobs could not run (the others ran; the report is written once every job "
                     "is done, see `grop sweep --plan`):" +
                     failed);
  std::vector<fs::path> results;
  std::map<fs::path, std::string> labels;  // the spec's names for its variants
  for (const SweepJob& job : PlanSweep(spec)) {
    if (job.state != JobState::kDone)
      throw IoError(job.results.string() + ": still " + JobStateName(job.state) +
                    (job.why.empty() ? "" : " (" + job.why + ")") + " after running it");
    results.push_back(job.results);
    if (!job.method.variant.empty())
      labels[job.results] = job.method.name + " (" + job.method.variant + ")";
  }
  // Rows are named as the spec names its variants ("ours (w/o attention)") rather than by the
  // options that differ; the options stay in the CSV's key and the provenance.
  Inputs inputs = LoadInputs(results, spec.pairs, option_default);
  for (Run& r : inputs.runs)
    if (auto it = labels.find(r.results_path); it != labels.end()) r.label = it->second;
  std::stable_sort(inputs.runs.begin(), inputs.runs.end(), [](const Run& a, const Run& b) {
    return std::tie(a.list, a.label) < std::tie(b.list, b.label);
  });
  const Report report = BuildReport(inputs, spec.report);
  summary.report_files = WriteReport(report, spec.out / "report");
  return summary;
}

}  // namespace grop::reports
