// The `grop` program's table of subcommands.
//
// Each subcommand lives in its own cmd_*.cc: an Add* function declares its flags on a CLI11
// subcommand and returns the action that does the work once parsing succeeded. Adding a command
// means adding one line to the table in app.cc.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <iosfwd>

namespace grop::cli {

// Returns the process exit code: 0 success, 1 failure (130: `grop run`, `grop sweep` or
// `grop train` was stopped by SIGINT or SIGTERM, cleanly: run it again to continue).
using Action = std::function<int()>;

struct Command {
  CLI::App* sub = nullptr;  // the subcommand, owned by the parent app
  Action run;               // called when `sub` was parsed
};

Command AddEvalCommand(CLI::App& app);
Command AddPairsCommand(CLI::App& app);
Command AddMakePairsCommand(CLI::App& app);
// `grop train` is in the LibTorch module (grop/torch_module.h): app.cc loads it only when the
// subcommand given is `train`, and lists this summary for it otherwise.
Command AddTrainCommand(CLI::App& app);
inline constexpr const char* kTrainSummary =
    "Train a learned method on a training pair list (grop make-pairs --split train); the "
    "checkpoint is chosen on held-out training objects";
Command AddReportCommand(CLI::App& app);
Command AddSweepCommand(CLI::App& app);
Command AddRunCommand(CLI::App& app);
Command AddMethodsCommand(CLI::App& app);
Command AddMergeCommand(CLI::App& app);
Command AddRenderCommand(CLI::App& app);

// Runs the program: parses argv, dispatches, and turns every error into one line on stderr.
// Exit codes: 0 success, 1 failure (bad file content, I/O), 2 usage error (unknown subcommand or
// flag, missing file, bad value).
int Main(int argc, const char* const* argv);

}  // namespace grop::cli
