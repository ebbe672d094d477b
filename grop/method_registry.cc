#include "grop/method_registry.h"

#include <cmath>
#include <set>
#include <stdexcept>

#include "grop/error.h"

namespace grop {

void MethodRegistry::Register(MethodInfo info, MethodFactory factory) {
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
  MethodEntry e;
  e.info = std::move(info);
  e.factory = std::move(factory);
  e.source = source_;
  e.source_sha256 = source_sha256_;
  const std::string name = e.info.name;
  entries_.emplace(name, std::move(e));
}

bool MethodRegistry::Has(const std::string& name) const {
  return entries_.count(name) != 0;
}

const MethodEntry& MethodRegistry::Get(const std::string& name) const {
  const auto it = entries_.find(name);
  if (it != entries_.end()) return it->second;
  std::string known;
  for (const auto& [n, e] : entries_) known += (known.empty() ? "" : ", ") + n;
  throw UsageError("unknown method '" + name + "' (known: " + (known.empty() ? "none" : known) +
                   ")");
}

std::vector<const MethodEntry*> MethodRegistry::Entries() const {
  std::vector<const MethodEntry*> out;
  for (const auto& [n, e] : entries_) out.push_back(&e);
  return out;
}

std::vector<std::string> MethodRegistry::Names() const {
  std::vector<std::string> out;
  for (const auto& [n, e] : entries_) out.push_back(n);
  return out;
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
