// `grop sweep`: a grid of methods, option variants and pair lists; runs what is missing, then one
// report. This file is the spec, the plan and the loop; running one (method, options, list) is a
// seam (RunOneFn) that `grop run` fills.
//
// Spec (JSON, format "grop-sweep", version 1); relative paths are taken from the current folder
// (the repository root in the README's commands):
//   name         the sweep's name
//   description  optional, free text
//   out          folder for results (out/results/LIST/METHOD[-OPTIONSHASH].csv) and the report
//                (out/report/)
//   methods      [{name, options?, variants?, grid?}]: each method runs with `options` merged with
//                each variant's `options` (variants: [{label?, options}], default one empty
//                variant) and each combination of the `grid` (key -> array of values); later
//                layers override earlier ones
//   pairs        [path | {template, jitter: [levels]}]: pair-list files; a template's "{jitter}"
//                is replaced by each level written with two decimals ("0.05")
//   run          optional object passed through to the runner (threads, seed, ...)
//   report       optional {seed, bootstrap}
//
// A job is done when its results file exists, its provenance names the same method, every option
// of the job with the same value (the runner may record more, e.g. defaults), the same pair-list
// sha256, and the file has a row for every pair. A file with fewer rows is partial (the runner
// resumes it); one whose provenance differs is stale and is moved aside (".stale") before
// rerunning.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "grop/error.h"
#include "grop/json_fields.h"
#include "reports/inputs.h"
#include "reports/report.h"

namespace grop::reports {

inline constexpr const char* kSweepFormat = "grop-sweep";
inline constexpr int kSweepVersion = 1;

struct SweepMethod {
  std::string name;
  Json options = Json::object();  // base, variant and grid merged
  std::string variant;            // the variant's label ("" for none) and grid values, for people
};

struct SweepSpec {
  std::string name, description;
  std::filesystem::path out;
  std::vector<SweepMethod> methods;          // expanded, in spec order
  std::vector<std::filesystem::path> pairs;  // expanded, in spec order
  Json run = Json::object();
  ReportOptions report;
};

// Throws FormatError naming the file and the field.
SweepSpec ParseSweepSpec(std::string_view text, const std::string& file);
SweepSpec ReadSweepSpec(const std::filesystem::path& path);

enum class JobState { kDone, kMissing, kPartial, kStale };
const char* JobStateName(JobState s);

struct SweepJob {
  SweepMethod method;
  std::filesystem::path pairs;  // the list's file
  std::string pairs_name, pairs_sha256;
  std::filesystem::path results;  // where the results go
  JobState state = JobState::kMissing;
  std::string why;  // for kPartial / kStale: what differs
};

// `out/results/<list>/<method>[-<first 8 hex of sha256(canonical options)>].csv`.
std::filesystem::path SweepResultsPath(const SweepSpec& spec, const SweepMethod& m,
                                       const std::string& list_name);

// Reads every list (its name and hash) and every existing results file's provenance. Throws
// FormatError / IoError for a list that cannot be read and UsageError for two jobs that would
// write one file.
std::vector<SweepJob> PlanSweep(const SweepSpec& spec);

// One (method, options, list) run: writes job.results and its provenance (resuming a partial
// file). Filled by `grop run`.
using RunOneFn = std::function<void(const SweepJob& job, const Json& run_options)>;

// "method [variant] on list", how a job is named to people (progress, --plan, failures).
std::string JobName(const SweepJob& job);

// Thrown by a RunOneFn when the user stopped the sweep (Ctrl-C): RunSweep stops at once instead
// of going on with the next job.
class SweepInterrupted : public UsageError {
 public:
  using UsageError::UsageError;
};

struct SweepSummary {
  int done_before = 0, ran = 0;
  std::vector<std::string> report_files;  // relative to out/report
};

// Runs every job that is not done (moving stale files aside), re-plans to check that every job is
// now done, then writes one report of all the sweep's results into out/report. With an empty
// run_one, a sweep whose jobs are all done only writes the report; otherwise it throws before
// touching anything. A job whose run_one throws is skipped and the others run; then one
// UsageError lists every failed job with its reason (no report). SweepInterrupted stops at once.
// option_default fills, in the report, the options that older results lack, as `grop report`
// does (LoadInputs).
SweepSummary RunSweep(const SweepSpec& spec, const RunOneFn& run_one,
                      const OptionDefaultFn& option_default = {});

}  // namespace grop::reports
