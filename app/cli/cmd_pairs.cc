// grop pairs info FILE [--json]
// grop pairs seal IN OUT
#include <cmath>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>

#include "app/cli/commands.h"
#include "grop/files.h"
#include "grop/json_fields.h"
#include "grop/pair_list.h"
#include "grop/pair_stats.h"
#include "reports/text.h"

namespace grop::cli {

namespace {

constexpr int kBinDeg = 10;

struct PairsArgs {
  std::string file;
  bool json = false;
  std::string in, out;
};

Json StatsJson(const PairStats& s) {
  return {{"pairs", s.pairs},
          {"median_angle_deg", NumberOrNull(s.median_angle_deg)},
          {"median_box_px", NumberOrNull(s.median_box_px)},
          {"median_visible_fraction", NumberOrNull(s.median_visible_fraction)}};
}

Json PairsInfo(const PairList& list, const ListStats& stats) {
  std::vector<int> hist(180 / kBinDeg, 0);
  for (const auto& p : list.pairs) {
    const int bin = std::min(static_cast<int>(p.angle_deg / kBinDeg), 180 / kBinDeg - 1);
    ++hist[std::max(bin, 0)];
  }
  Json bins = Json::array();
  for (size_t i = 0; i < hist.size(); ++i)
    bins.push_back({{"from_deg", static_cast<int>(i) * kBinDeg},
                    {"to_deg", static_cast<int>(i + 1) * kBinDeg},
                    {"count", hist[i]}});
  Json objects = Json::object(), per_object = Json::object();
  for (const auto& [name, s] : stats.per_object) {
    objects[name] = StatsJson(s);
    per_object[name] = s.pairs;
  }
  return {{"file", list.source.string()},
          {"name", list.name},
          {"count", list.pairs.size()},
          {"sha256", list.sha256},
          {"averaging", AveragingName(list.averaging)},
          {"dataset", list.dataset},
          {"protocol", list.protocol},
          {"objects", list.Objects()},
          {"pairs_per_object", per_object},
          {"per_object", objects},
          {"all", StatsJson(stats.all)},
          {"angle_histogram", bins}};
}

void PrintStatsRow(const std::string& name, const PairStats& s) {
  std::cout << "  " << std::left << std::setw(24) << name << std::right << std::setw(7) << s.pairs
            << std::setw(12) << reports::Fixed(s.median_angle_deg, 1, "-") << std::setw(10)
            << reports::Fixed(s.median_box_px, 1, "-") << std::setw(10)
            << reports::Fixed(s.median_visible_fraction, 2, "-") << "\n";
}

int RunInfo(const PairsArgs& a) {
  const PairList list = ReadPairList(a.file);
  const ListStats stats = StatsOf(list);
  const Json info = PairsInfo(list, stats);
  if (a.json) {
    std::cout << info.dump(2) << "\n";
    return 0;
  }
  std::cout << "name:      " << list.name << "\n"
            << "pairs:     " << list.pairs.size() << "\n"
            << "sha256:    " << list.sha256 << "\n"
            << "averaging: " << AveragingName(list.averaging) << "\n"
            << "dataset:   " << list.dataset.dump() << "\n"
            << "protocol:  " << list.protocol.dump() << "\n"
            << "objects:   " << list.Objects().size() << "\n";
  // Medians: the ground-truth angle (degrees), the cropped box's longer side (source pixels,
  // both views) and the pair's visible fraction (the less visible view's; lists that record it).
  std::cout << "  " << std::left << std::setw(24) << "object" << std::right << std::setw(7)
            << "pairs" << std::setw(12) << "angle" << std::setw(10) << "box px" << std::setw(10)
            << "visible"
            << "\n";
  for (const auto& [name, s] : stats.per_object) PrintStatsRow(name, s);
  PrintStatsRow("(all)", stats.all);
  std::cout << "ground-truth angle (deg):\n";
  const int total = std::max<int>(1, static_cast<int>(list.pairs.size()));
  for (const auto& b : info["angle_histogram"]) {
    const int c = b["count"].get<int>();
    std::cout << "  " << std::setw(3) << b["from_deg"].get<int>() << "-" << std::left
              << std::setw(4) << b["to_deg"].get<int>() << std::right << std::setw(7) << c << " "
              << std::string(static_cast<size_t>(50.0 * c / total + 0.5), '#') << "\n";
  }
  return 0;
}

int RunSeal(const PairsArgs& a) {
  PairList list = ReadPairList(a.in, {.verify_seal = false});
  WritePairList(a.out, list);
  std::cout << "sealed " << list.pairs.size() << " pairs into " << a.out << " (sha256 "
            << list.sha256 << ")\n";
  return 0;
}

}  // namespace

Command AddPairsCommand(CLI::App& app) {
  auto args = std::make_shared<PairsArgs>();
  CLI::App* pairs = app.add_subcommand("pairs", "Inspect and seal pair lists");
  pairs->require_subcommand(1);

  CLI::App* info = pairs->add_subcommand(
      "info",
      "Count, objects, per object the pairs and the medians of angle, box side and visible "
      "fraction, ground-truth angle histogram, protocol and hash");
  info->add_option("file", args->file, "Pair list (grop-pairs JSON)")
      ->required()
      ->check(CLI::ExistingFile);
  info->add_flag("--json", args->json, "Print one JSON object");

  CLI::App* seal = pairs->add_subcommand(
      "seal",
      "Validate a pair list written by another tool and write it with count and sha256 filled in");
  seal->add_option("in", args->in, "Pair list to validate")->required()->check(CLI::ExistingFile);
  seal->add_option("out", args->out, "Where to write the sealed list")->required();

  return {pairs, [args, info, seal] {
            if (info->parsed()) return RunInfo(*args);
            if (seal->parsed()) return RunSeal(*args);
            return 2;
          }};
}

}  // namespace grop::cli
