#include "grop/method_registry.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>

#include "grop/error.h"

namespace grop {

MethodRegistry::MethodRegistry(MethodRegistry&& other) {
  *this = std::move(other);
}

MethodRegistry& MethodRegistry::operator=(MethodRegistry&& other) {
  if (this == &other) return *this;
  std::scoped_lock lock(mu_, other.mu_);
  entries_ = std::move(other.entries_);
  deferred_ = std::move(other.deferred_);
  source_ = std::move(other.source_);
  source_sha256_ = std::move(other.source_sha256_);
  return *this;
}

void MethodRegistry::Register(MethodInfo info, MethodFactory factory) {
  std::lock_guard<std::mutex> lock(mu_);
  if (DeferredLocked(info.name))
    throw std::invalid_argument("registering method '" + info.name +
                                "': a method of that name is already registered (deferred)");
  Add(std::move(info), std::move(factory), source_, source_sha256_);
}

void MethodRegistry::RegisterDeferred(std::vector<std::string> names, DeferredLoad load) {
  std::lock_guard<std::mutex> lock(mu_);
  if (!load) throw std::invalid_argument("registering deferred methods: no loader");
  for (const std::string& n : names) {
    if (n.empty()) throw std::invalid_argument("registering deferred methods: empty name");
    if (entries_.count(n) || DeferredLocked(n))
      throw std::invalid_argument("registering method '" + n +
                                  "': a method of that name is already registered");
  }
  deferred_.push_back({std::move(names), std::move(load), source_, source_sha256_, false});
}

void MethodRegistry::Add(MethodInfo info, MethodFactory factory, const std::string& source,
                         const std::string& source_sha256) const {
  auto bad = [&](const std::string& what) {
    throw std::invalid_argument("registering method '" + info.name + "': " + what);
  };
  if (info.name.empty()) bad("empty name");
  if (!factory) bad("no factory");
  if (const auto it = entries_.find(info.name); it != entries_.end())
    bad("a method of that name is already registered (from " + it->second.source + ")");
  std::set<std::string> seen;
  for (const auto& s : info.options)
    if (!seen.insert(s.name).second) bad("option '" + s.name + "' declared twice");
  try {
    Options o(info.name, info.options);
    for (const auto& s : info.options) o.Set(s.name, s.default_value);  // defaults are valid
  } catch (const UsageError& e) {
    bad(std::string("invalid default: ") + e.what());
  }
  if (!info.crop_size_option.empty()) {
    bool found = false;
    for (const auto& s : info.options)
      found |= s.name == info.crop_size_option && s.type == OptionSpec::Type::kInt;
    if (!found) bad("crop_size_option '" + info.crop_size_option + "' is not an integer option");
  }
  if (!info.depth_option.empty()) {
    bool found = false;
    for (const auto& s : info.options)
      found |= s.name == info.depth_option && s.type == OptionSpec::Type::kBool;
    if (!found) bad("depth_option '" + info.depth_option + "' is not a bool option");
  }
  MethodEntry e;
  e.info = std::move(info);
  e.factory = std::move(factory);
  e.source = source;
  e.source_sha256 = source_sha256;
  const std::string name = e.info.name;
  entries_.emplace(name, std::move(e));
}

namespace {

// Runs one deferred load and checks that it provided exactly the names it was registered with.
std::vector<std::pair<MethodInfo, MethodFactory>> RunLoad(
    const std::vector<std::string>& names, const MethodRegistry::DeferredLoad& load) {
  auto methods = load();
  std::set<std::string> want(names.begin(), names.end()), got;
  for (const auto& [info, factory] : methods) got.insert(info.name);
  if (got != want || methods.size() != names.size()) {
    std::string w, g;
    for (const auto& n : want) w += (w.empty() ? "" : ", ") + n;
    for (const auto& [info, factory] : methods) g += (g.empty() ? "" : ", ") + info.name;
    throw std::runtime_error("deferred methods: expected " + w + ", the loader provided " +
                             (g.empty() ? "none" : g));
  }
  return methods;
}

}  // namespace

MethodRegistry::Deferred* MethodRegistry::DeferredLocked(const std::string& name) const {
  for (Deferred& d : deferred_)
    if (std::find(d.names.begin(), d.names.end(), name) != d.names.end()) return &d;
  return nullptr;
}

void MethodRegistry::LoadLocked(Deferred& d) const {
  if (d.loaded) return;
  for (auto& [info, factory] : RunLoad(d.names, d.load))
    Add(std::move(info), std::move(factory), d.source, d.source_sha256);
  d.loaded = true;
}

const MethodEntry* MethodRegistry::Find(const std::string& name) const {
  std::lock_guard<std::mutex> lock(mu_);
  if (Deferred* d = DeferredLocked(name)) LoadLocked(*d);
  const auto it = entries_.find(name);
  return it == entries_.end() ? nullptr : &it->second;
}

void MethodRegistry::LoadAll() const {
  std::lock_guard<std::mutex> lock(mu_);
  for (Deferred& d : deferred_) LoadLocked(d);
}

bool MethodRegistry::Has(const std::string& name) const {
  std::lock_guard<std::mutex> lock(mu_);
  return entries_.count(name) != 0 || DeferredLocked(name) != nullptr;
}

const MethodEntry& MethodRegistry::Get(const std::string& name) const {
  if (const MethodEntry* e = Find(name)) return *e;
  std::string known;
  for (const std::string& n : Names()) known += (known.empty() ? "" : ", ") + n;
  throw UsageError("unknown method '" + name + "' (known: " + (known.empty() ? "none" : known) +
                   ")");
}

std::vector<const MethodEntry*> MethodRegistry::Entries() const {
  LoadAll();
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<const MethodEntry*> out;
  for (const auto& [n, e] : entries_) out.push_back(&e);
  return out;
}

std::vector<std::string> MethodRegistry::Names() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::set<std::string> names;
  for (const auto& [n, e] : entries_) names.insert(n);
  for (const Deferred& d : deferred_) names.insert(d.names.begin(), d.names.end());
  return {names.begin(), names.end()};
}

Options MethodRegistry::MakeOptions(const std::string& name, const std::vector<std::string>& sets,
                                    const Json* options_file) const {
  const MethodInfo& info = Info(name);
  Options o(info.name, info.options);
  if (options_file && !options_file->is_null()) o.Merge(*options_file);
  for (const auto& kv : sets) o.SetFromString(kv);
  return o;
}

std::unique_ptr<Method> MethodRegistry::Create(const std::string& name,
                                               const Options& options) const {
  std::unique_ptr<Method> m;
  try {
    m = Get(name).factory(options);
  } catch (const FormatError& e) {
    // A method's files come from its options (weights, networks): a file that is not what the
    // method needs (another network's, truncated, a tensor of the wrong shape) is a bad value
    // given by the user, refused before any pair runs or anything is written.
    throw UsageError(std::string("method '") + name + "': " + e.what());
  } catch (const IoError& e) {
    throw UsageError(std::string("method '") + name + "': " + e.what());
  }
  if (!m) throw std::runtime_error("method '" + name + "': its factory returned no instance");
  return m;
}

void MethodRegistry::SetSource(std::string source, std::string sha256) {
  source_ = std::move(source);
  source_sha256_ = std::move(sha256);
}

int CropSizeFor(const MethodInfo& info, const Options& options) {
  if (info.crop_size_option.empty()) return 256;
  const int64_t v = options.Int(info.crop_size_option);
  if (v < 8 || v > 8192)
    throw UsageError("method '" + info.name + "', option '" + info.crop_size_option +
                     "': crop size " + std::to_string(v) + " is outside [8, 8192]");
  return static_cast<int>(v);
}

bool WantsDepth(const MethodInfo& info, const Options& options) {
  return info.wants_depth || (!info.depth_option.empty() && options.Bool(info.depth_option));
}

bool WantsMasks(const MethodInfo& info, const Options& options) {
  return info.wants_masks || (!info.depth_option.empty() && options.Bool(info.depth_option));
}

const char* OptionTypeName(OptionSpec::Type type) {
  switch (type) {
    case OptionSpec::Type::kInt:
      return "int";
    case OptionSpec::Type::kDouble:
      return "double";
    case OptionSpec::Type::kBool:
      return "bool";
    case OptionSpec::Type::kString:
      return "string";
  }
  return "?";
}

Json OptionSpecToJson(const OptionSpec& s) {
  Json j = {{"name", s.name},
            {"type", OptionTypeName(s.type)},
            {"default", s.default_value},
            {"help", s.help}};
  if (!s.choices.empty()) j["choices"] = s.choices;
  if (std::isfinite(s.min)) j["min"] = s.min;
  if (std::isfinite(s.max)) j["max"] = s.max;
  return j;
}

}  // namespace grop
