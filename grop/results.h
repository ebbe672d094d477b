// Results files (DESIGN.md, "Contracts").
//
// CSV (RFC 4180 quoting) with the header `pair_id,R,score,time_s,status,message`:
//   R       9 space-separated numbers, row-major, query from reference (as in BOP results files);
//           may be empty on `error` rows
//   score   the method's confidence (free scale; empty or nan when it has none)
//   time_s  wall time the method spent on the pair, seconds
//   status  ok | fallback (the method gave up and returned a default; message says why) | error
// Beside it, the provenance JSON (ProvenancePath): method and options, pair list name and sha256,
// program version and git revision, build type, threads, machine, start and end time.
#pragma once

#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "grop/json_fields.h"
#include "grop/rotation.h"

namespace grop {

enum class Status { kOk, kFallback, kError };
const char* StatusName(Status s);

struct ResultRow {
  std::string pair_id;
  std::optional<Mat3> R;  // absent when the R field is empty or unreadable
  std::string R_problem;  // why R is absent or not a rotation; empty when R is a rotation
  double score = 0.0;
  double time_s = 0.0;
  Status status = Status::kOk;
  std::string message;
  int line = 0;  // 1-based line in the file it was read from (0 when not read)
};

inline constexpr const char* kResultsHeader = "pair_id,R,score,time_s,status,message";

// One CSV line (with a trailing newline) for a row.
std::string FormatResultRow(const ResultRow& row);

struct ResultsFile {
  std::vector<ResultRow> rows;
  // Bytes at the end of the file that do not form a complete line (a run killed mid-write);
  // they are ignored by readers and cut off by `grop run --resume`.
  size_t truncated_tail_bytes = 0;
  size_t complete_bytes = 0;  // length of the file up to the last complete line
};

// Reads a results CSV. Structural problems (wrong header, wrong column count, bad number, unknown
// status, broken quoting) throw FormatError naming the file, the line and the column. A malformed
// R does not throw: the row keeps R_problem (evaluation then counts the pair as an error).
ResultsFile ParseResults(std::string_view text, const std::string& file);
ResultsFile ReadResults(const std::filesystem::path& path);

// `ours.csv` -> `ours.json`; a name not ending in .csv gets `.json` appended.
std::filesystem::path ProvenancePath(const std::filesystem::path& results_csv);

// Reads the provenance beside a results file, if there is one. Its consumers (`grop run --resume`,
// `merge`, `eval`, `report`, `sweep`) check the fields they use: any JSON object reads.
std::optional<Json> ReadProvenance(const std::filesystem::path& results_csv);
// The same from the file's text; `file` names it in errors (FormatError: not JSON, not an object).
Json ParseProvenance(std::string_view text, const std::string& file);
// The method options of a provenance that can change its results: method.options without the
// names listed in method.speed_only_options (OptionSpec::affects_results = false, such as
// LibTorch's threads), which the files of one run (its sessions, its shards) may differ in.
// null when the provenance has no options object.
Json ResultOptions(const Json& provenance);
// The sha256 of each input file a provenance records (method.inputs, MethodInfo::input_files):
// {"weights": "ab12...", ...}; null when it records none (a method without input files, or a
// provenance written before GROP recorded them).
Json ResultInputs(const Json& provenance);

// How provenance records the path of a file it names (the pair list, a method's weights, a shard):
// relative to the folder of `results_file` when both lie in one git work tree (the nearest folder
// above the results file that holds `.git`), so that a published leaderboard reads the same on
// every clone and names no machine's folders; absolute otherwise (results kept outside any
// checkout, a list in /tmp). Both are made absolute and normalised first.
std::string RecordedPath(const std::filesystem::path& file,
                         const std::filesystem::path& results_file);
// The file a path read from provenance names: a relative one against the folder of
// `results_file` (RecordedPath's rule), an absolute one as it is.
std::filesystem::path ResolveRecordedPath(const std::string& recorded,
                                          const std::filesystem::path& results_file);

// Machine and build facts for provenance: program version, git revision, build type, hostname,
// CPU model, logical cores.
Json BuildAndMachineInfo();
// Current UTC time as ISO 8601 ("2026-12-13T10:26:26Z").
std::string UtcTimestamp();

// Appends rows to a results file, one line per row handed to the kernel at once (one write(),
// no user-space buffer), so a killed run loses nothing that finished. Writes the header when the
// file is new or empty. Not thread-safe: callers serialise.
//
// Errors (disk full, read-only file system, quota) throw IoError naming the file. A write that
// fails part-way leaves at most a torn last line, which ReadResults reports and `grop run
// --resume` cuts off; after a failure every later Append throws the same error without writing,
// so a row can never be glued onto a torn one when space comes back.
class ResultsAppender {
 public:
  explicit ResultsAppender(const std::filesystem::path& path);  // throws IoError
  ~ResultsAppender();  // closes without checking: call Close to know
  ResultsAppender(const ResultsAppender&) = delete;
  ResultsAppender& operator=(const ResultsAppender&) = delete;
  void Append(const ResultRow& row);
  // Closes the file, throwing IoError when the close reports a failed write (NFS, some disks).
  void Close();

 private:
  std::filesystem::path path_;
  int fd_ = -1;
  std::string failed_;  // the first error, repeated by later Appends
};

}  // namespace grop
