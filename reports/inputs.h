// What a report is made from: results files, each scored against the pair list it was made on.
//
// A results file names its list in its provenance (`<results>.json`, results.h): `pairs.sha256`
// identifies the list, `pairs.path` says where it was read from. The list is taken from the lists
// given explicitly (matched by sha256) or else read from `pairs.path` (as written, then relative
// to the results file's folder), and its sha256 must match. A results file without provenance is
// accepted with a warning when exactly one given list holds every pair id it has.
//
// Provenance is read defensively: only `pairs.sha256` is required; `method.name` (default: the
// file's stem), `method.options` (default: none) and the rest are shown when present.
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "grop/eval.h"
#include "grop/json_fields.h"
#include "grop/pair_list.h"

namespace grop::reports {

struct Run {
  std::filesystem::path results_path;  // as given
  std::optional<Json> provenance;      // nullopt when there is no provenance file
  std::string method;                  // method.name, or the results file's stem
  Json options = Json::object();       // method.options
  std::string key;                     // method + canonical options: one leaderboard row per key
  // For people: "name", or "name (k=v, k=v)" with the options whose values differ between the
  // runs of this method in the report (so runner-recorded defaults do not crowd the tables).
  std::string label;
  int list = -1;    // index into Inputs::lists
  EvalReport eval;  // grop eval's scoring of this file
};

struct Inputs {
  std::vector<PairList> lists;  // distinct by sha256; sorted by name
  std::vector<Run> runs;        // sorted by list, then label
  std::vector<std::string> warnings;
};

// The default of a method's option (nullopt: unknown, e.g. a plugin that is not loaded), for
// results made before the option existed: their provenance lacks it, and a run that records the
// default is the same configuration, not another row "(unset)" against "false".
using OptionDefaultFn =
    std::function<std::optional<Json>(const std::string& method, const std::string& option)>;

// Loads and scores every results file. Throws FormatError / IoError (naming the file and the
// field) for: a list that cannot be found or whose hash differs from the provenance's, results
// rows not in their list, two different lists with the same name (their tables would mix), and
// two results files for the same method and options on the same list. An option that some runs
// of a method record and others lack is filled in from option_default where it knows it (asked
// only then), before runs are keyed and labelled.
Inputs LoadInputs(const std::vector<std::filesystem::path>& results,
                  const std::vector<std::filesystem::path>& pair_lists,
                  const OptionDefaultFn& option_default = {});

// "name" when options are empty, else "name (k=v, k=v)" with keys sorted and values as JSON.
std::string MethodLabel(const std::string& name, const Json& options);

}  // namespace grop::reports
