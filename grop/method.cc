#include "grop/method.h"

#include <charconv>
#include <cmath>

#include "grop/error.h"

namespace grop {

namespace {
const char* TypeName(OptionSpec::Type t) {
  switch (t) {
    case OptionSpec::Type::kInt:
      return "an integer";
    case OptionSpec::Type::kDouble:
      return "a number";
    case OptionSpec::Type::kBool:
      return "true or false";
    case OptionSpec::Type::kString:
      return "a string";
  }
  return "?";
}

bool ValidUtf8(const std::string& s) {
  try {
    (void)Json(s).dump();
    return true;
  } catch (const Json::type_error&) {
    return false;
  }
}
}  // namespace

OptionSpec OptionSpec::Int(std::string name, int64_t def, std::string help, double min,
                           double max) {
  OptionSpec s;
  s.name = std::move(name);
  s.type = Type::kInt;
  s.default_value = def;
  s.help = std::move(help);
  s.min = min;
  s.max = max;
  return s;
}

OptionSpec OptionSpec::Double(std::string name, double def, std::string help, double min,
                              double max) {
  OptionSpec s = Int(std::move(name), 0, std::move(help), min, max);
  s.type = Type::kDouble;
  s.default_value = def;
  return s;
}

OptionSpec OptionSpec::Bool(std::string name, bool def, std::string help) {
  OptionSpec s;
  s.name = std::move(name);
  s.type = Type::kBool;
  s.default_value = def;
  s.help = std::move(help);
  return s;
}

OptionSpec OptionSpec::String(std::string name, std::string def, std::string help,
                              std::vector<std::string> choices) {
  OptionSpec s;
  s.name = std::move(name);
  s.type = Type::kString;
  s.default_value = std::move(def);
  s.help = std::move(help);
  s.choices = std::move(choices);
  return s;
}

Options::Options(std::string method, std::vector<OptionSpec> specs)
    : method_(std::move(method)), specs_(std::move(specs)) {
  for (const auto& s : specs_) values_[s.name] = s.default_value;
}

const OptionSpec& Options::Spec(const std::string& key) const {
  for (const auto& s : specs_)
    if (s.name == key) return s;
  std::string known;
  for (const auto& s : specs_) known += (known.empty() ? "" : ", ") + s.name;
  throw UsageError("method '" + Printable(method_) + "' has no option '" + Printable(key) + "'" +
                   (known.empty() ? " (it has none)" : " (it has: " + known + ")"));
}

void Options::Set(const std::string& key, const Json& value) {
  const OptionSpec& s = Spec(key);
  const std::string where =
      "method '" + Printable(method_) + "', option '" + Printable(key) + "': ";
  auto bad = [&](const std::string& what) { throw UsageError(where + what); };
  Json v = value;
  switch (s.type) {
    case OptionSpec::Type::kInt: {
      // 3.0 is 3; a float or an unsigned beyond int64_t is refused (casting it was undefined
      // behaviour, and 2^64 - 1 read back as -1; tests/fuzz/corpus/options/regression-*).
      const double d = v.is_number() ? v.get<double>() : 0.0;
      const bool fits = d >= -9223372036854775808.0 && d < 9223372036854775808.0;
      if (v.is_number_float() && std::floor(d) == d && fits) v = static_cast<int64_t>(d);
      if (v.is_number_unsigned() && !fits) bad(value.dump() + " does not fit in 64 bits");
      if (!v.is_number_integer()) bad("expected an integer, got " + value.dump());
      break;
    }
    case OptionSpec::Type::kDouble:
      if (!v.is_number()) bad("expected a number, got " + value.dump());
      v = v.get<double>();
      if (!std::isfinite(v.get<double>())) bad("expected a finite number");
      break;
    case OptionSpec::Type::kBool:
      if (!v.is_boolean()) bad("expected true or false, got " + value.dump());
      break;
    case OptionSpec::Type::kString:
      if (!v.is_string()) bad("expected a string, got " + value.dump());
      // Option values go into the provenance JSON, which cannot hold invalid UTF-8 (a --set from
      // a Latin-1 shell); refused here rather than failing when the run writes its provenance.
      if (!ValidUtf8(v.get<std::string>())) bad("not valid UTF-8");
      if (!s.choices.empty()) {
        bool ok = false;
        std::string all;
        for (const auto& c : s.choices) {
          ok |= c == v.get<std::string>();
          all += (all.empty() ? "" : ", ") + c;
        }
        if (!ok) bad(Quoted(v.get<std::string>()) + " is not one of: " + all);
      }
      break;
  }
  if (v.is_number()) {
    const double d = v.get<double>();
    if (d < s.min || d > s.max) {
      std::string range = "[" + Json(s.min).dump() + ", " + Json(s.max).dump() + "]";
      bad(value.dump() + " is out of range " + range);
    }
  }
  values_[key] = v;
}

void Options::SetFromString(const std::string& kv) {
  const auto eq = kv.find('=');
  if (eq == std::string::npos || eq == 0)
    throw UsageError("--set expects key=value, got " + Quoted(kv));
  const std::string key = kv.substr(0, eq), text = kv.substr(eq + 1);
  const OptionSpec& s = Spec(key);
  const std::string where =
      "method '" + Printable(method_) + "', option '" + Printable(key) + "': ";
  switch (s.type) {
    case OptionSpec::Type::kInt: {
      int64_t v = 0;
      auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
      if (ec != std::errc() || p != text.data() + text.size() || text.empty())
        throw UsageError(where + "expected an integer, got " + Quoted(text));
      return Set(key, v);
    }
    case OptionSpec::Type::kDouble: {
      double v = 0;
      auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
      if (ec != std::errc() || p != text.data() + text.size() || text.empty())
        throw UsageError(where + "expected a number, got " + Quoted(text));
      return Set(key, v);
    }
    case OptionSpec::Type::kBool:
      if (text == "true" || text == "1" || text == "yes") return Set(key, true);
      if (text == "false" || text == "0" || text == "no") return Set(key, false);
      throw UsageError(where + "expected " + TypeName(s.type) + ", got " + Quoted(text));
    case OptionSpec::Type::kString:
      return Set(key, text);
  }
}

void Options::Merge(const Json& object) {
  if (!object.is_object())
    throw UsageError("method '" + Printable(method_) + "': options must be a JSON object");
  for (auto it = object.begin(); it != object.end(); ++it) Set(it.key(), it.value());
}

int64_t Options::Int(const std::string& key) const {
  Spec(key);
  return values_.at(key).get<int64_t>();
}
double Options::Double(const std::string& key) const {
  Spec(key);
  return values_.at(key).get<double>();
}
bool Options::Bool(const std::string& key) const {
  Spec(key);
  return values_.at(key).get<bool>();
}
std::string Options::String(const std::string& key) const {
  Spec(key);
  return values_.at(key).get<std::string>();
}

}  // namespace grop
