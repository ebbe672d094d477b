// The runner behind `grop run`: one method over a pair list, in parallel, to a results CSV with
// its provenance JSON beside it (results.h; DESIGN.md, "Contracts").
//
// - Workers: `threads` workers, each with its own Method instance, take pairs in list order from a
//   shared counter. A method whose MethodInfo says internally_parallel gets one instance and one
//   pair at a time (it uses the threads itself).
// - Inputs: each view through MakeViewInput (view_loader.h), crop side CropSizeFor(info, options).
//   An input that cannot be loaded (missing image) stops the run with an error naming the file:
//   it is the dataset's fault, not the method's, and no row is written, so --resume retries it.
// - Isolation: an exception from Predict, a status `error`, an R that is not finite or not a
//   rotation (within 1e-3, as evaluation checks), or a pair that took longer than time_limit_s
//   becomes an `error` row with a message, and the run goes on. MethodFatalError stops the run.
//   The time limit is checked when Predict returns (threads cannot be killed safely); methods
//   that can stop early read it from RunContext, and the `exec` method kills its process.
// - Output: every finished row is appended and flushed at once (ResultsAppender), in completion
//   order. Provenance is written atomically when the run starts (status "running") and again at
//   its end ("complete", "interrupted" or "failed").
// - Selection: shard I of N takes the pairs whose index in the list is I modulo N (0 <= I < N),
//   then `limit` keeps the first pairs of that selection. Both depend only on the list, so a shard
//   is the same set on every machine and on every resumption.
// - Resume: the pairs already in the results file are skipped; an incomplete last line (a killed
//   run) is cut off first. Results made with another method, other options, another pair list or
//   another shard are refused with a message saying which. Without `resume`, an existing non-empty
//   results file is refused.
// - Interruption: RequestStop() (async-signal-safe; `grop run` calls it on SIGINT and SIGTERM,
//   StopOnSignals below) lets in-flight pairs finish and be written, starts no new one, and
//   RunPairs returns with `interrupted` set and the provenance says "interrupted". A stop that
//   comes while the instances are made (weights loading, a plugin starting) makes no more of them
//   and runs no pair. A method may give up an in-flight pair by throwing RunInterrupted (method.h;
//   the `exec` method does when its plugin has not answered yet): that pair gets no row.
// - Write errors (disk full, read-only folder, a failed flush or close) stop the run with one
//   message naming the file; the rows written before stay whole (a torn last line is cut off by
//   --resume), so --resume loses none once the cause is fixed.
#pragma once

#include <signal.h>

#include <filesystem>
#include <functional>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "grop/method_registry.h"
#include "grop/pair_list.h"

namespace grop {

struct RunOptions {
  std::filesystem::path out;  // results CSV; provenance at ProvenancePath(out)
  int threads = 1;            // workers (>= 1)
  int64_t limit = -1;         // run at most this many pairs of the selection (-1 = all)
  bool resume = false;
  int shard_index = 0, shard_count = 1;  // 0 <= shard_index < shard_count
  double time_limit_s = 0.0;             // per pair, seconds (0 = none)
  // Progress on `progress` (nullptr = none): a redrawn bar when progress_tty, else one plain line
  // every progress_interval_s seconds and one at the end.
  std::ostream* progress = nullptr;
  bool progress_tty = false;
  double progress_interval_s = 10.0;

  void Check() const;  // throws UsageError
};

// "I/N" -> (I, N); throws UsageError naming the problem.
void ParseShard(const std::string& text, int* index, int* count);

// The method to run: its description, checked options and how to make an instance.
struct RunMethod {
  MethodInfo info;
  Options options;
  std::function<std::unique_ptr<Method>()> create;
  std::string source = "builtin", source_sha256;  // for provenance
};
RunMethod RunMethodFromRegistry(const MethodRegistry& registry, const std::string& name,
                                const Options& options);

// One pair through a method as the runner takes it (Isolation, above): the method's time, and an
// `error` row for an exception, a status `error`, an R that is not finite or not a rotation, or
// a pair over time_limit_s (0 = none). MethodFatalError and RunInterrupted pass through. For
// callers that run a method on one pair outside a run (the Python module, python/).
ResultRow PredictRow(Method& method, const PairInput& in, double time_limit_s);

// The provenance's description of a run of `method` on `list`, shard I of N: format, method
// (name, options, speed_only_options, source, inputs), pairs (name, sha256, count, path) and
// shard, the paths as RecordedPath gives them for `results_file`. RunPairs adds the sessions,
// status, times and machine; so must another writer of results files (the Python module's
// ResultsWriter) for `grop eval`, `report` and `merge` to take them like a run's.
Json RunProvenance(const PairList& list, const RunMethod& method, int shard_index, int shard_count,
                   const std::filesystem::path& results_file);

struct RunSummary {
  size_t selected = 0;                     // pairs in the shard after the limit
  size_t already_done = 0;                 // found in the results file on resume
  size_t ran = 0;                          // rows written by this run
  size_t ok = 0, fallback = 0, error = 0;  // of the rows written by this run
  bool interrupted = false;
  double wall_s = 0.0;
};

// Indices into list.pairs of shard I of N, in list order, after `limit`.
std::vector<size_t> SelectPairs(const PairList& list, int shard_index, int shard_count,
                                int64_t limit);

// Runs; throws on failures that stop the run (bad options, refused resume, an input that cannot
// be loaded, MethodFatalError, a write error) after writing the provenance with status "failed"
// when it had started.
RunSummary RunPairs(const PairList& list, const RunMethod& method, const RunOptions& options);

// Stop requests. RequestStop is async-signal-safe; ClearStopRequest is not (call it before
// signals can come).
void RequestStop();
bool StopRequested();
void ClearStopRequest();

// A file descriptor that is readable from the moment a stop is requested until ClearStopRequest
// (the read end of a self-pipe that RequestStop writes to). Add it to a poll() set so that a
// blocking wait wakes at once on Ctrl-C, whichever thread the signal was delivered to; never read
// from it. -1 when the pipe could not be made (then poll with a short timeout and check
// StopRequested).
int StopRequestFd();

// While one is alive, SIGINT and SIGTERM call RequestStop (the request is cleared first); the
// handler then restores the default action, so a second signal kills at once. The previous
// handlers come back when it is destroyed. For the main function of a command (`grop run`,
// `grop sweep`, `grop train`).
class StopOnSignals {
 public:
  StopOnSignals();
  ~StopOnSignals();
  StopOnSignals(const StopOnSignals&) = delete;
  StopOnSignals& operator=(const StopOnSignals&) = delete;

 private:
  struct ::sigaction saved_[2];  // SIGINT's and SIGTERM's handlers before
};

// Unblocks SIGINT and SIGTERM in the calling thread (StopOnSignals does; grop's main blocks them
// for `run`, `train` and `sweep` until then). For a command's path that installs no guard.
void UnblockStopSignals();

// Provenance format written beside results.
inline constexpr const char* kProvenanceFormat = "grop-results-provenance";
inline constexpr int kProvenanceVersion = 1;

}  // namespace grop
