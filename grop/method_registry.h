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
//
// Deferred methods: RegisterDeferred names methods whose code is loaded only when one of them is
// first looked up (grop's LibTorch methods live in a module that `grop` opens on demand, so that
// the commands that do not need them do not pay the second it takes to load LibTorch:
// torch_module.h). Has and Names know the names without loading; Get, Info, MakeOptions, Create
// and Entries load what they need, once, under a lock.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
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
  MethodRegistry() = default;
  // Movable (not while another thread uses the source); not copyable: factories may own state.
  MethodRegistry(MethodRegistry&& other);
  MethodRegistry& operator=(MethodRegistry&& other);

  // Throws std::invalid_argument for an empty name, a missing factory, a name registered twice, or
  // option specs that are invalid (duplicate names, a default of the wrong type or out of range,
  // a crop_size_option that names no integer option).
  void Register(MethodInfo info, MethodFactory factory);

  // The methods `load` provides, by name, without loading them. `load` runs at the first lookup
  // of one of `names` (or Entries()) and must return exactly those methods; its exceptions pass
  // through to that lookup (and again at the next, which retries). The checks of Register apply.
  using DeferredLoad = std::function<std::vector<std::pair<MethodInfo, MethodFactory>>()>;
  void RegisterDeferred(std::vector<std::string> names, DeferredLoad load);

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
  struct Deferred {
    std::vector<std::string> names;
    DeferredLoad load;
    std::string source, source_sha256;  // SetSource's, when registered
    bool loaded = false;
  };
  // Register's checks, then the entry; mu_ held.
  void Add(MethodInfo info, MethodFactory factory, const std::string& source,
           const std::string& source_sha256) const;
  const MethodEntry* Find(const std::string& name) const;  // loads a deferred name's methods
  void LoadAll() const;
  Deferred* DeferredLocked(const std::string& name) const;  // the group naming it; mu_ held
  void LoadLocked(Deferred& group) const;                   // once; mu_ held

  // mutable: a lookup may load deferred methods. mu_ guards both (std::map nodes stay put, so
  // the references handed out stay valid while others are added).
  mutable std::mutex mu_;
  mutable std::map<std::string, MethodEntry> entries_;
  mutable std::vector<Deferred> deferred_;
  std::string source_ = "builtin", source_sha256_;
};

// The crop side a method wants with these options: the int option named by crop_size_option, or
// 256.
int CropSizeFor(const MethodInfo& info, const Options& options);
// Whether the runner reads depth crops (masks) for a method with these options: wants_depth
// (wants_masks), or the bool option named by depth_option set to true.
bool WantsDepth(const MethodInfo& info, const Options& options);
bool WantsMasks(const MethodInfo& info, const Options& options);

// Options as a JSON object for `grop methods --json` and docs: {name, type, default, help,
// choices?, min?, max?}.
Json OptionSpecToJson(const OptionSpec& spec);
const char* OptionTypeName(OptionSpec::Type type);

}  // namespace grop
