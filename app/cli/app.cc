#include <iostream>
#include <string>
#include <vector>

#include "grop/allocator.h"
#include "app/cli/commands.h"
#include "grop/error.h"
#include "grop/torch_module.h"
#include "grop/version.h"

namespace grop::cli {

namespace {

struct Entry {
  Command (*add)(CLI::App&);
};

// The table of subcommands, one line per command.
// clang-format off
const Entry kCommands[] = {
    // In the order of the data flow: views -> pair lists -> runs -> scores -> reports.
    {AddRenderCommand},
    {AddMakePairsCommand},
    {AddPairsCommand},
    {AddRunCommand},
    {AddMethodsCommand},
    {AddMergeCommand},
    {AddEvalCommand},
    {AddReportCommand},
    {AddSweepCommand},
};
// clang-format on

// CLI11 reports a mistyped subcommand as "A subcommand is required"; name it instead. Walks the
// leading words of argv down the subcommand tree and returns an error for the first word that is
// not a subcommand where one is required, or "" when there is none.
std::string UnknownSubcommand(CLI::App& app, int argc, const char* const* argv) {
  CLI::App* level = &app;
  for (int i = 1; i < argc; ++i) {
    const std::string word = argv[i];
    if (word.empty() || word[0] == '-') return "";
    const auto subs = level->get_subcommands([](CLI::App*) { return true; });
    if (subs.empty()) return "";
    CLI::App* next = nullptr;
    std::string known;
    for (CLI::App* s : subs) {
      if (s->get_name() == word) next = s;
      known += (known.empty() ? "" : ", ") + s->get_name();
    }
    if (!next) {
      const std::string where = level == &app ? "" : " of '" + Printable(level->get_name()) + "'";
      return "unknown subcommand '" + Printable(word) + "'" + where + " (known: " + known + ")";
    }
    level = next;
  }
  return "";
}

}  // namespace

int Main(int argc, const char* const* argv) {
  // Before anything allocates much: rendering is 4x slower with glibc returning memory per frame.
  TuneAllocatorForThroughput();
  CLI::App app{
      "GROP: benchmark and evaluation harness for generalizable relative object pose "
      "estimation.\nRelative rotation of an unseen object between a reference and a query image.",
      "grop"};
  app.set_version_flag("--version", VersionLine(), "Print the version and git revision");
  app.require_subcommand(1);
  app.fallthrough(false);

  std::vector<Command> commands;
  for (const Entry& e : kCommands) commands.push_back(e.add(app));
#if GROP_TORCH_METHODS  // grop/CMakeLists.txt: a build without LibTorch has no training
  // `grop train` lives in the LibTorch module, loaded only when it is the subcommand given;
  // otherwise a stand-in with its summary lists it in --help (it is never run: "train" as the
  // first word takes the branch above it).
  if (argc > 1 && std::string(argv[1]) == "train") {
    try {
      commands.emplace_back();
      LoadTorchModule().add_train_command(app, commands.back());
    } catch (const std::exception& e) {
      std::cerr << "grop: error: " << OneLine(e.what()) << "\n";
      return 1;
    }
  } else {
    app.add_subcommand("train", kTrainSummary)->allow_extras();
  }
#endif

  if (const std::string unknown = UnknownSubcommand(app, argc, argv); !unknown.empty()) {
    std::cerr << "grop: error: " << unknown << "\n";
    return 2;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app.exit(e);
    // CLI11 quotes the offending argument as given: it may hold a newline.
    std::cerr << "grop: error: " << OneLine(e.what()) << " (see --help)\n";
    return 2;
  }

  try {
    for (auto& c : commands)
      if (c.sub->parsed()) return c.run();
    std::cerr << "grop: error: no subcommand given (see --help)\n";
    return 2;
  } catch (const UsageError& e) {
    std::cerr << "grop: error: " << OneLine(e.what()) << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "grop: error: " << OneLine(e.what()) << "\n";
    return 1;
  }
}

}  // namespace grop::cli
