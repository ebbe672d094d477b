// grop methods [--json] [--plugin LIB ...]
#include <iostream>
#include <memory>

#include "app/cli/commands.h"
#include "app/cli/method_setup.h"

namespace grop::cli {

namespace {

struct MethodsArgs {
  bool json = false;
  std::vector<std::string> plugins;
};

int RunMethods(const MethodsArgs& a) {
  MethodRegistry registry;
  FillRegistry(registry, a.plugins);
  if (a.json) {
    Json all = Json::array();
    for (const MethodEntry* e : registry.Entries()) {
      Json m = {{"name", e->info.name},
                {"description", e->info.description},
                {"internally_parallel", e->info.internally_parallel},
                {"wants_full_images", e->info.wants_full_images},
                {"wants_depth", e->info.wants_depth},
                {"wants_masks", e->info.wants_masks},
                {"depth_option", e->info.depth_option},
                {"source", e->source},
                {"options", Json::array()}};
      for (const auto& s : e->info.options) m["options"].push_back(OptionSpecToJson(s));
      all.push_back(m);
    }
    std::cout << all.dump(2) << "\n";
    return 0;
  }
  for (const MethodEntry* e : registry.Entries()) {
    std::cout << e->info.name << "  " << e->info.description;
    if (e->source != "builtin") std::cout << "  [" << e->source << "]";
    std::cout << "\n";
    for (const auto& s : e->info.options) {
      std::cout << "    " << s.name << " (" << OptionTypeName(s.type) << ", default "
                << s.default_value.dump() << ")  " << s.help;
      if (!s.choices.empty()) {
        std::cout << " [";
        for (size_t i = 0; i < s.choices.size(); ++i) std::cout << (i ? "|" : "") << s.choices[i];
        std::cout << "]";
      }
      std::cout << "\n";
    }
  }
  return 0;
}

}  // namespace

Command AddMethodsCommand(CLI::App& app) {
  auto a = std::make_shared<MethodsArgs>();
  CLI::App* sub = app.add_subcommand(
      "methods", "List the methods and their options (name, type, default, help).");
  sub->add_flag("--json", a->json, "Print a JSON array instead of text");
  sub->add_option("--plugin", a->plugins, "Also load methods from a plugin library (repeatable)")
      ->check(CLI::ExistingFile);
  return {sub, [a] { return RunMethods(*a); }};
}

}  // namespace grop::cli
