// The method registry: every method, built-in or plugin, is created by name from here.
//
//   MethodRegistry registry;
//   RegisterBuiltinMethods(registry);              // builtin_methods.h: the one list of them all
//   LoadPlugin(registry, "libmymethod.so");        // plugin_loader.h, optional
//   Options o = registry.MakeOptions("random", {"seed=3"}, nullptr);   // checked
//   std::unique_ptr<Method> m = registry.Create("random", o);
//
// A module that provides methods exposes `void Register<Module>Methods(MethodRegistry&)`, which
// calls Register once per method; builtin_methods.cc calls it. Registration is not thread-safe
// (it happens before a run starts); lookups and Create are const and may run concurrently.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "grop/method.h"

namespace grop {

struct MethodEntry {
  MethodInfo info;
  MethodFactory factory;
  std::string source = "builtin";  // "builtin", or the plugin library's path
  std::string source_sha256;       // of the plugin library file ("" for built-ins)
};

class MethodRegistry {
 public:
  // Throws std::invalid_argument for an empty name, a missing factory, a name registered twice, or
  // option specs that are invalid (duplicate names, a default of the wrong type or out of range,
  // a crop_size_option that names no integer option).
  void Register(MethodInfo info, MethodFactory factory);

  bool Has(const std::string& name) const;
  // Throws UsageError "unknown method 'x' (known: a, b, c)" for a name not registered.
  const MethodEntry& Get(const std::string& name) const;
  const MethodInfo& Info(const std::string& name) const { return Get(name).info; }
  // Every entry, sorted by name.
  std::vector<const MethodEntry*> Entries() const;
  std::vector<std::string> Names() const;

  // The method's options: its defaults, then every key of `options_file` (a JSON object, may be
  // null), then each "key=value" of `sets` in order. Throws UsageError naming the method, the key
  // and the problem.
  Options MakeOptions(const std::string& name, const std::vector<std::string>& sets,
                      const Json* options_file) const;
  // One new instance; the factory's exceptions pass through.
  // A FormatError or IoError of the factory (a weights file of another network, truncated, with
  // a tensor of the wrong shape) becomes a UsageError naming the method: `grop` exits 2.
  std::unique_ptr<Method> Create(const std::string& name, const Options& options) const;

  // Used by the plugin loader: entries registered from now on carry this source.
  void SetSource(std::string source, std::string sha256);

 private:
  std::map<std::string, MethodEntry> entries_;
  std::string source_ = "builtin", source_sha256_;
};

// The crop side a method wants with these options: the int option named by crop_size_option, or
// 256.
int CropSizeFor(const MethodInfo& info, const Options& options);

// Options as a JSON object for `grop methods --json` and docs: {name, type, default, help,
// choices?, min?, max?}.
Json OptionSpecToJson(const OptionSpec& spec);
const char* OptionTypeName(OptionSpec::Type type);

}  // namespace grop
