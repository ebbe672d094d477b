// The `exec` method: a method in any language, run as an external process that speaks JSON Lines
// on stdin/stdout (docs/plugins.md has the protocol and a complete Python example).
//
//   grop run --method exec --set cmd="python3 my_method.py --flag" --pairs LIST --out R.csv
//
// - The command is split into arguments like a POSIX shell would, without expansions (single
//   quotes literal; double quotes with \" \\ \$ \` escapes; backslash escapes outside quotes), and
//   started once per worker, directly (no shell), in its own process group (so Ctrl-C reaches
//   grop, which finishes cleanly, and not the plugin). Its first line on stdout must be
//   {"ready": true}: the time it takes to get there (loading a model) is not charged to any pair;
//   a process that exits, hangs past startup_timeout_s or says something else first stops the
//   run (MethodFatalError).
// - Per pair, the crops are written as PNG files to a temporary folder and one request line is
//   sent; one answer line is read back. A process that exits (crash) makes that pair an error row
//   and is restarted; one that does not answer within the time limit is killed (its whole process
//   group), the pair is an error row, and it is restarted; an answer that is not a JSON object is
//   an error row naming the problem and the process is restarted (its output can no longer be
//   trusted to be in step); a JSON answer with a wrong field (R not 9 numbers, a bad status) is an
//   error row naming the field.
// - The process's stderr, and grop's notes about starts, crashes and kills, go to
//   `<results>.exec.log` beside the results file.
// - Ctrl-C or SIGTERM (a stop request, runner.h) wakes every wait at once: a plugin that is still
//   starting, or has not answered its pair yet, is killed (its process group) and reaped, and
//   that pair gets no row (RunInterrupted), so `grop run --resume` runs it again; an idle plugin
//   gets EOF on its stdin and half a second to exit before it is killed.
#pragma once

#include <string>
#include <vector>

#include "grop/method_registry.h"

namespace grop {

void RegisterExecMethod(MethodRegistry& registry);

// Splits a command line into arguments (see above). Throws UsageError naming `option` for an
// unterminated quote or a trailing backslash, and for an empty command unless `allow_empty`.
std::vector<std::string> SplitCommandLine(const std::string& command,
                                          const std::string& option = "cmd",
                                          bool allow_empty = false);

// The exec protocol version, sent in every request as "protocol".
inline constexpr int kExecProtocolVersion = 1;

// One answer line of the exec protocol, read for pair `pair_id` (what ExecMethod does with each
// line; exposed for tests/fuzz/fuzz_exec_answer.cc). `resync` is set when the line cannot be
// trusted to be this pair's answer (not JSON, not an object, another pair's id): the process is
// then restarted, and prediction.message says why. Otherwise `prediction` is the answer, or an
// error row naming the field that was wrong. Never throws.
struct ExecAnswer {
  Prediction prediction;
  bool resync = false;
};
ExecAnswer ParseExecAnswer(const std::string& line, const std::string& pair_id);

}  // namespace grop
