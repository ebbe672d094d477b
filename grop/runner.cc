#include "grop/runner.h"

#include "grop/allocator.h"

#include <fcntl.h>
#include <malloc.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <mutex>
#include <optional>
#include <ostream>
#include <set>
#include <thread>
#include <unordered_map>

#include <opencv2/core.hpp>

#include "grop/error.h"
#include "grop/files.h"
#include "grop/progress.h"
#include "grop/results.h"
#include "grop/sha256.h"
#include "grop/view_loader.h"

namespace grop {

namespace {

volatile std::sig_atomic_t g_stop = 0;

// The self-pipe behind StopRequestFd, made before main (a signal handler cannot make it): a stop
// writes one byte, so every poll() that includes the read end wakes, in any thread, without the
// race of checking a flag just before blocking. Never closed.
struct StopPipe {
  int fds[2] = {-1, -1};
  StopPipe() {
    if (::pipe2(fds, O_CLOEXEC | O_NONBLOCK) != 0) fds[0] = fds[1] = -1;
  }
};
const StopPipe g_stop_pipe;

extern "C" void OnStopSignal(int /*sig*/) {
  RequestStop();  // SA_RESETHAND has put the default action back: a second signal kills
}

// Every pair allocates several fresh image buffers of about 1 MB; glibc serving them with mmap
// tripled the time to load and crop a 640x480 view (9 ms -> 2.8 ms without), so the runner keeps
// them in the heap (allocator.h), once per process.
void TuneAllocatorForImages() {
  static std::once_flag once;
  std::call_once(once, [] { TuneAllocatorForThroughput(); });
}

using Clock = std::chrono::steady_clock;

}  // namespace

ResultRow PredictRow(Method& method, const PairInput& in, double time_limit_s) {
  ResultRow row;
  row.pair_id = in.pair_id;
  row.status = Status::kError;
  row.score = std::nan("");
  const auto t0 = Clock::now();
  Prediction p;
  std::string failure;
  try {
    p = method.Predict(in);
  } catch (const MethodFatalError&) {
    throw;
  } catch (const RunInterrupted&) {
    throw;
  } catch (const std::exception& e) {
    failure = std::string("exception: ") + e.what();
  } catch (...) {
    failure = "exception of unknown type";
  }
  row.time_s = std::chrono::duration<double>(Clock::now() - t0).count();
  if (!failure.empty()) {
    row.message = failure;
    return row;
  }
  if (p.status == Status::kError) {
    row.message = p.message.empty() ? "the method reported an error" : p.message;
    return row;
  }
  if (time_limit_s > 0 && row.time_s > time_limit_s) {
    char buf[128];
    std::snprintf(buf, sizeof buf, "took %.3f s, over the per-pair time limit of %g s", row.time_s,
                  time_limit_s);
    row.message = buf;
    return row;
  }
  std::string why;
  if (!p.R.allFinite()) {
    row.message = "the method returned an R with NaN or infinite entries";
    return row;
  }
  if (!IsRotation(p.R, 1e-3, &why)) {
    row.message = "the method returned an R that is not a rotation: " + why;
    return row;
  }
  row.R = p.R;
  row.score = p.score;
  row.status = p.status;
  row.message = p.message;
  return row;
}

namespace {

Json SessionJson(const RunOptions& o, int threads, const std::string& start) {
  Json info = BuildAndMachineInfo();
  return {{"start_time", start},
          {"end_time", nullptr},
          {"status", "running"},
          {"threads", threads},
          // The run's thread budget (--threads, or every core): what an internally parallel
          // method (one worker above) spends with its `threads` option at 0 or at that budget.
          {"thread_budget", o.threads},
          {"limit", o.limit},
          {"time_limit_s", o.time_limit_s},
          {"resumed", false},
          {"grop_version", info["grop_version"]},
          {"git_revision", info["git_revision"]},
          {"build_type", info["build_type"]},
          {"machine", info["machine"]}};
}

// The names of the options that change only speed or memory (OptionSpec::affects_results).
Json SpeedOnlyOptions(const std::vector<OptionSpec>& specs) {
  Json names = Json::array();
  for (const OptionSpec& spec : specs)
    if (!spec.affects_results) names.push_back(spec.name);
  return names;
}

// The method's input files (MethodInfo::input_files) for provenance: {name: {"path", "sha256"}},
// the path as RecordedPath gives it; a file that cannot be read gets sha256 null (the method then
// fails to start with its own message). null when the method has none.
Json InputFiles(const RunMethod& method, const std::filesystem::path& results_file) {
  if (!method.info.input_files) return nullptr;
  Json out = Json::object();
  for (const auto& [name, path] : method.info.input_files(method.options)) {
    Json sha;
    std::error_code ec;
    if (std::filesystem::is_regular_file(path, ec)) sha = Sha256Hex(ReadFile(path));
    out[name] = {{"path", RecordedPath(path, results_file)}, {"sha256", sha}};
  }
  return out.empty() ? Json() : out;
}

// Why a previous run's provenance does not fit this run, or "". An option that the previous
// provenance lacks was added to the method after that run was made, and compares as its default
// (`specs`): an option is only ever added with a default that keeps the method as it was (ours'
// max_deg = 180, all of SO(3)), so an older run resumes unless this one sets the new option.
std::string Mismatch(const Json& prev, const Json& now, const std::vector<OptionSpec>& specs) {
  auto get = [](const Json& j, const char* a, const char* b) -> Json {
    if (!j.is_object() || !j.contains(a) || !j[a].is_object() || !j[a].contains(b)) return nullptr;
    return j[a][b];
  };
  const Json pm = get(prev, "method", "name"), nm = get(now, "method", "name");
  if (pm != nm) return "it was made with method " + pm.dump() + ", this run is " + nm.dump();
  // Options of speed or memory only (threads) may differ between the sessions of one file: both
  // sides without them (ResultOptions; a provenance older than its list, by this run's specs).
  Json po = ResultOptions(prev);
  const Json no = ResultOptions(now);
  if (po.is_object())
    for (const OptionSpec& spec : specs) {
      if (!spec.affects_results)
        po.erase(spec.name);
      else if (!po.contains(spec.name))
        po[spec.name] = spec.default_value;
    }
  if (po != no) return "it was made with options " + po.dump() + ", this run has " + no.dump();
  // Input files by content: the same default weights path names other weights after an update.
  // A provenance from before GROP recorded them (no method.inputs) cannot be checked, and an
  // input it lacks was added to the method's list after it was made (the learned methods'
  // config.json, December 21): as with options, what the previous run recorded must match.
  const Json pi = ResultInputs(prev), ni = ResultInputs(now);
  bool inputs_differ = false;
  if (pi.is_object())
    for (const auto& [name, sha] : pi.items())
      inputs_differ |= !ni.is_object() || !ni.contains(name) || ni[name] != sha;
  if (inputs_differ)
    return "it was made with input files (sha256) " + pi.dump() + ", this run's are " + ni.dump() +
           "; finish it with those files, or write the new results to another file";
  const Json ps = get(prev, "pairs", "sha256"), ns = get(now, "pairs", "sha256");
  if (ps != ns)
    return "it was made on pair list sha256 " + ps.dump() + ", this run's list is " + ns.dump();
  const Json pa = prev.value("shard", Json()), na = now.value("shard", Json());
  if (pa != na) return "it is shard " + pa.dump() + ", this run is shard " + na.dump();
  return "";
}

}  // namespace

void RequestStop() {
  const int saved = errno;  // a signal handler must leave errno as it found it
  g_stop = 1;
  if (g_stop_pipe.fds[1] >= 0) {
    // Non-blocking: a full pipe (65536 requests) is readable already.
    [[maybe_unused]] const ssize_t n = ::write(g_stop_pipe.fds[1], "s", 1);
  }
  errno = saved;
}
bool StopRequested() {
  return g_stop != 0;
}
void ClearStopRequest() {
  g_stop = 0;
  char buf[256];
  if (g_stop_pipe.fds[0] >= 0)
    while (::read(g_stop_pipe.fds[0], buf, sizeof buf) > 0) {
    }
}
int StopRequestFd() {
  return g_stop_pipe.fds[0];
}

StopOnSignals::StopOnSignals() {
  ClearStopRequest();
  struct ::sigaction sa {};
  sa.sa_handler = OnStopSignal;
  sigemptyset(&sa.sa_mask);
  // SA_RESTART: reads and writes in libraries (LibTorch, OpenCV) carry on after the handler
  // instead of failing with EINTR; poll() still returns early, and waits watch StopRequestFd.
  sa.sa_flags = SA_RESTART | SA_RESETHAND;
  ::sigaction(SIGINT, &sa, &saved_[0]);
  ::sigaction(SIGTERM, &sa, &saved_[1]);
  // grop's main blocks both until a command's guard is up (app/cli/main.cc): one that came in
  // the meantime is delivered here, to the handler above.
  UnblockStopSignals();
}
void UnblockStopSignals() {
  sigset_t stop;
  sigemptyset(&stop);
  sigaddset(&stop, SIGINT);
  sigaddset(&stop, SIGTERM);
  ::pthread_sigmask(SIG_UNBLOCK, &stop, nullptr);
}
StopOnSignals::~StopOnSignals() {
  ::sigaction(SIGINT, &saved_[0], nullptr);
  ::sigaction(SIGTERM, &saved_[1], nullptr);
}

void RunOptions::Check() const {
  if (out.empty()) throw UsageError("no results file given (--out)");
  if (threads < 1) throw UsageError("--threads must be at least 1, got " + std::to_string(threads));
  if (limit < -1) throw UsageError("--limit must be at least 0");
  if (shard_count < 1 || shard_index < 0 || shard_index >= shard_count)
    throw UsageError("--shard I/N needs N >= 1 and 0 <= I < N, got " + std::to_string(shard_index) +
                     "/" + std::to_string(shard_count));
  if (!(time_limit_s >= 0)) throw UsageError("--time-limit must be 0 (none) or positive");
}

void ParseShard(const std::string& text, int* index, int* count) {
  const auto slash = text.find('/');
  auto bad = [&] {
    throw UsageError("--shard expects I/N with 0 <= I < N (e.g. 0/4), got " + Quoted(text));
  };
  if (slash == std::string::npos) bad();
  try {
    size_t a = 0, b = 0;
    const std::string i = text.substr(0, slash), n = text.substr(slash + 1);
    *index = std::stoi(i, &a);
    *count = std::stoi(n, &b);
    if (a != i.size() || b != n.size()) bad();
  } catch (const std::logic_error&) {
    bad();
  }
  if (*count < 1 || *index < 0 || *index >= *count) bad();
}

Json RunProvenance(const PairList& list, const RunMethod& method, int shard_index, int shard_count,
                   const std::filesystem::path& results_file) {
  Json prov = {
      {"format", kProvenanceFormat},
      {"version", kProvenanceVersion},
      {"method",
       {{"name", method.info.name},
        {"options", method.options.Values()},
        {"speed_only_options", SpeedOnlyOptions(method.options.Specs())},
        {"source", method.source}}},
      {"pairs",
       {{"name", list.name},
        {"sha256", list.sha256},
        {"count", list.pairs.size()},
        {"path", list.source.empty() ? std::string() : RecordedPath(list.source, results_file)}}},
      {"shard", {{"index", shard_index}, {"count", shard_count}}}};
  if (!method.source_sha256.empty()) prov["method"]["source_sha256"] = method.source_sha256;
  if (const Json inputs = InputFiles(method, results_file); !inputs.is_null())
    prov["method"]["inputs"] = inputs;
  return prov;
}

RunMethod RunMethodFromRegistry(const MethodRegistry& registry, const std::string& name,
                                const Options& options) {
  const MethodEntry& e = registry.Get(name);
  RunMethod m;
  m.info = e.info;
  m.options = options;
  m.source = e.source;
  m.source_sha256 = e.source_sha256;
  m.create = [&registry, name, options] { return registry.Create(name, options); };
  return m;
}

std::vector<size_t> SelectPairs(const PairList& list, int shard_index, int shard_count,
                                int64_t limit) {
  std::vector<size_t> out;
  for (size_t i = static_cast<size_t>(shard_index); i < list.pairs.size();
       i += static_cast<size_t>(shard_count)) {
    if (limit >= 0 && static_cast<int64_t>(out.size()) >= limit) break;
    out.push_back(i);
  }
  return out;
}

RunSummary RunPairs(const PairList& list, const RunMethod& method, const RunOptions& o) {
  o.Check();
  // Before anything reads the results file: a second run of the same file stops here.
  const OutputLock output_lock = OutputLock::Acquire(o.out);
  TuneAllocatorForImages();
  const auto wall0 = Clock::now();
  RunSummary summary;
  const int crop_size = CropSizeFor(method.info, method.options);
  const bool wants_depth = WantsDepth(method.info, method.options);
  const bool wants_masks = WantsMasks(method.info, method.options);
  const int workers = method.info.internally_parallel ? 1 : o.threads;
  // One pair per worker already fills the cores: OpenCV's own thread pool inside each pair
  // (SIFT, warps) would oversubscribe them. Internally parallel methods keep it.
  if (workers > 1) cv::setNumThreads(1);
  const auto prov_path = ProvenancePath(o.out);

  // What this run is, for provenance and for checking a resumed file.
  Json prov = RunProvenance(list, method, o.shard_index, o.shard_count, o.out);

  // The selection and what is already done.
  const std::vector<size_t> selected = SelectPairs(list, o.shard_index, o.shard_count, o.limit);
  summary.selected = selected.size();
  std::set<std::string> done;
  Json sessions = Json::array();
  std::error_code ec;
  const bool exists = std::filesystem::exists(o.out, ec);
  const bool nonempty = exists && std::filesystem::file_size(o.out, ec) > 0;
  if (nonempty && !o.resume)
    throw UsageError(o.out.string() +
                     " already exists; pass --resume to continue it, or remove it first");
  if (nonempty) {
    const auto prev = ReadProvenance(o.out);
    if (!prev)
      throw UsageError("cannot resume " + o.out.string() + ": it has no provenance file (" +
                       prov_path.string() + "), so it cannot be checked against this run");
    if (const std::string why = Mismatch(*prev, prov, method.options.Specs()); !why.empty())
      throw UsageError("refusing to resume " + o.out.string() + ": " + why);
    if (prev->contains("sessions") && (*prev)["sessions"].is_array())
      sessions = (*prev)["sessions"];
    const ResultsFile rf = ReadResults(o.out);
    if (rf.truncated_tail_bytes) {
      std::error_code rec;
      std::filesystem::resize_file(o.out, rf.complete_bytes, rec);
      if (rec)
        throw IoError(o.out.string() +
                      ": cannot cut off its incomplete last line: " + rec.message());
    }
    std::set<std::string> in_shard;
    for (size_t i = static_cast<size_t>(o.shard_index); i < list.pairs.size();
         i += static_cast<size_t>(o.shard_count))
      in_shard.insert(list.pairs[i].id);
    for (const ResultRow& r : rf.rows) {
      if (!in_shard.count(r.pair_id))
        throw FormatError(o.out.string(), "line " + std::to_string(r.line),
                          "pair " + Quoted(r.pair_id) + " is not in this shard of the pair list");
      if (!done.insert(r.pair_id).second)
        throw FormatError(o.out.string(), "line " + std::to_string(r.line),
                          "pair " + Quoted(r.pair_id) + " appears twice");
    }
  }
  std::vector<size_t> todo;
  for (size_t i : selected) {
    if (done.count(list.pairs[i].id))
      ++summary.already_done;
    else
      todo.push_back(i);
  }

  const std::string start = UtcTimestamp();
  Json session = SessionJson(o, workers, start);
  session["resumed"] = nonempty;
  session["already_done"] = summary.already_done;
  prov["status"] = "running";
  // The first session's start, when the previous provenance has one (any JSON reads: value()
  // threw json's type_error on a session that is not an object; tests/fuzz/fuzz_provenance).
  const Json* first = sessions.empty() ? nullptr : &sessions.front();
  prov["start_time"] = first && first->is_object() && first->contains("start_time") &&
                               (*first)["start_time"].is_string()
                           ? (*first)["start_time"]
                           : Json(start);
  prov["end_time"] = nullptr;
  const Json build = BuildAndMachineInfo();
  for (const auto& [k, v] : build.items()) prov[k] = v;
  prov["threads"] = workers;
  auto write_prov = [&](const std::string& status) {  // throws IoError
    Json s = session;
    s["status"] = status;
    if (status != "running") s["end_time"] = UtcTimestamp();
    s["rows_written"] = summary.ran;
    Json all = sessions;
    all.push_back(s);
    Json p = prov;
    p["status"] = status;
    p["end_time"] = s["end_time"];
    p["sessions"] = all;
    p["counts"] = {{"selected", summary.selected},
                   {"done", summary.already_done + summary.ran},
                   {"ok_this_session", summary.ok},
                   {"fallback_this_session", summary.fallback},
                   {"error_this_session", summary.error}};
    WriteFileAtomic(prov_path, p.dump(2) + "\n");
  };

  // Instances before anything is written: a method that cannot start fails the run cleanly.
  // Loading weights or starting a plugin can take long: a stop request makes no more instances
  // (a plugin that is starting gives up with RunInterrupted) and runs no pair, and the run ends
  // as interrupted with the results file and provenance in place for --resume.
  std::vector<std::unique_ptr<Method>> instances;
  bool stopped = false;
  for (int w = 0; w < workers && !stopped; ++w) {
    if (StopRequested()) break;
    try {
      instances.push_back(method.create());
      RunContext ctx;
      ctx.results = o.out;
      ctx.worker = w;
      ctx.workers = workers;
      ctx.time_limit_s = o.time_limit_s;
      instances.back()->Begin(ctx);
    } catch (const RunInterrupted&) {
      stopped = true;
    }
  }
  stopped = stopped || StopRequested();

  ResultsAppender appender(o.out);
  write_prov(stopped ? "interrupted" : "running");

  const std::filesystem::path root = DatasetRoot(list);
  // dataset.depth_root (make-pairs --depth model, docs/depth.md): the folder the views' depth
  // paths are relative to, itself relative to the list's folder; default the dataset root.
  std::filesystem::path depth_root;
  if (const auto it = list.dataset.find("depth_root");
      wants_depth && it != list.dataset.end() && it->is_string()) {
    depth_root = it->get<std::string>();
    if (depth_root.is_relative() && !list.source.empty())
      depth_root = list.source.parent_path() / depth_root;
  }
  auto with_depth_root = [&](const PairView& v) {
    PairView out = v;
    if (!out.depth.empty() && std::filesystem::path(out.depth).is_relative())
      out.depth = (depth_root / out.depth).string();
    return out;
  };
  std::atomic<size_t> next{0};
  std::atomic<bool> halt{false};
  std::mutex mu;  // guards appender, progress, summary, fatal
  std::optional<std::string> fatal;
  Progress progress(o.progress, o.progress_tty, o.progress_interval_s, todo.size(), "grop run");

  auto work = [&](int w) {
    Method& m = *instances[w];
    while (!halt.load() && !StopRequested()) {
      const size_t k = next.fetch_add(1);
      if (k >= todo.size()) break;
      const Pair& pair = list.pairs[todo[k]];
      ResultRow row;
      try {
        PairInput in;
        in.pair_id = pair.id;
        ViewInputOptions vo;
        vo.crop_size = crop_size;
        vo.full_image = method.info.wants_full_images;
        vo.depth = wants_depth;
        vo.mask = wants_masks;
        if (depth_root.empty()) {
          in.reference = MakeViewInput(root, pair.reference, vo);
          in.query = MakeViewInput(root, pair.query, vo);
        } else {
          in.reference = MakeViewInput(root, with_depth_root(pair.reference), vo);
          in.query = MakeViewInput(root, with_depth_root(pair.query), vo);
        }
        row = PredictRow(m, in, o.time_limit_s);
      } catch (const RunInterrupted&) {
        break;  // a stop was requested mid-pair: no row, --resume runs it again
      } catch (const std::exception& e) {
        std::lock_guard lock(mu);
        if (!fatal) fatal = "pair " + Quoted(pair.id) + ": " + e.what();
        halt = true;
        break;
      }
      std::lock_guard lock(mu);
      try {
        appender.Append(row);
      } catch (const IoError& e) {  // disk full, read-only: the message names the results file
        if (!fatal)
          fatal = std::string(e.what()) +
                  "; the rows before it are kept, run again with --resume once it is fixed";
        halt = true;
        break;
      }
      ++summary.ran;
      summary.ok += row.status == Status::kOk;
      summary.fallback += row.status == Status::kFallback;
      summary.error += row.status == Status::kError;
      progress.Add(row.status == Status::kError);
    }
  };
  if (stopped) {
    // Stopped while the instances were made: no pair runs.
  } else if (workers == 1) {
    work(0);
  } else {
    std::vector<std::thread> pool;
    for (int w = 0; w < workers; ++w) pool.emplace_back(work, w);
    for (auto& t : pool) t.join();
  }
  instances.clear();  // ends plugin processes before the final provenance
  if (!fatal) {
    try {
      appender.Close();  // a failed close (NFS, some full disks) is a lost write too
    } catch (const IoError& e) {
      fatal = e.what();
    }
  }
  if (!todo.empty()) progress.Finish();
  summary.interrupted = !fatal && summary.ran < todo.size();
  summary.wall_s = std::chrono::duration<double>(Clock::now() - wall0).count();
  if (fatal) {
    // On a full or read-only disk the provenance cannot be written either; the previous one
    // (status "running") stays in place and still lets --resume check the results file.
    try {
      write_prov("failed");
    } catch (const IoError& e) {
      *fatal += std::string(" (and the provenance could not be updated: ") + e.what() + ")";
    }
    throw std::runtime_error(OneLine(*fatal));
  }
  write_prov(summary.interrupted ? "interrupted" : "complete");
  return summary;
}

}  // namespace grop
