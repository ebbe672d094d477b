// grop merge --out ALL.csv [--pairs LIST] SHARD.csv...
#include <iostream>
#include <memory>

#include "app/cli/commands.h"
#include "grop/merge.h"

namespace grop::cli {

namespace {
struct MergeArgs {
  std::string out, pairs;
  std::vector<std::string> shards;
};

int RunMerge(const MergeArgs& a) {
  std::vector<std::filesystem::path> shards(a.shards.begin(), a.shards.end());
  std::optional<std::filesystem::path> pairs;
  if (!a.pairs.empty()) pairs = a.pairs;
  const MergeSummary s = MergeShards(shards, a.out, pairs);
  std::cerr << "grop merge: " << s.rows << " pairs from " << s.files << " files in " << a.out
            << "\n";
  return 0;
}
}  // namespace

Command AddMergeCommand(CLI::App& app) {
  auto a = std::make_shared<MergeArgs>();
  CLI::App* sub = app.add_subcommand(
      "merge",
      "Join shard results (grop run --shard I/N) into one file, checking that they cover the pair "
      "list exactly once and come from the same method, options and list.");
  sub->add_option("--out", a->out, "Merged results CSV (provenance beside it)")->required();
  sub->add_option("--pairs", a->pairs,
                  "The pair list (default: the path recorded in the shards' provenance)")
      ->check(CLI::ExistingFile);
  sub->add_option("shards", a->shards, "Shard results CSVs")->required()->check(CLI::ExistingFile);
  return {sub, [a] { return RunMerge(*a); }};
}

}  // namespace grop::cli
