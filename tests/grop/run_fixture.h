// Test data for runs: a synthetic pair list whose images exist (small PNGs written here), and
// helpers to compare results files regardless of row order and timing.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "grop/pair_list.h"
#include "grop/results.h"
#include "test_util.h"

namespace grop::testing {

// Writes `dir/pairs.json` (dataset.root = "." beside it) with n pairs and the 640x480 PNGs it
// names under dir/images/. Returns the list as read back from the file.
PairList WriteRunnablePairList(const std::filesystem::path& dir, int n, uint64_t seed = 7);

// pair_id -> the row's content without time_s (R, score, status, message), for comparisons of
// results that must agree "order aside".
std::map<std::string, std::string> RowsWithoutTime(const std::filesystem::path& results_csv);

}  // namespace grop::testing

namespace grop::testing {

// SpawnGrop and WaitFor: test_util.h.
// Number of complete result rows in a results file (0 when it does not exist yet).
size_t CompleteRows(const std::filesystem::path& results_csv);

}  // namespace grop::testing

namespace grop::testing {

// Runs a program (found on PATH when `argv[0]` has no slash), stdout and stderr appended to `log`;
// returns its exit code.
int RunProgram(const std::vector<std::string>& argv, const std::filesystem::path& log);

}  // namespace grop::testing
