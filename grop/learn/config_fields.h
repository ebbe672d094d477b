// Typed reads of the fields of a learned method's configuration (config.json's "model", or the
// defaults `grop train --set` edits), shared by every configuration reader (methods/ours/
// config.cc, baselines/learned/config.cc). Every error is a std::invalid_argument that names the
// key; the callers print it after "config.json: model: " or "train --method M: ", e.g.
//   ours config: "turns": expected an integer in [-2147483648, 2147483647], got 10000000000.0
// An integer is a JSON integer or a float with an integral value (3.0 reads as 3) within the
// field's type: a fraction, a value beyond the type or a string is an error, never a cast.
// No LibTorch: the configurations are read and checked before any network is built.
#pragma once

#include <cstdint>
#include <initializer_list>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "grop/json_fields.h"

namespace grop::learn {

class ConfigFields {
 public:
  // `prefix` begins every message ("ours config: "; "" where the keys are paths of their own,
  // "net.embed_dim").
  explicit ConfigFields(std::string prefix) : prefix_(std::move(prefix)) {}

  // Throws std::invalid_argument(prefix + "\"key\": " + what), or prefix + what for an empty key.
  [[noreturn]] void Fail(const std::string& key, const std::string& what) const;
  [[noreturn]] void UnknownKey(const std::string& key) const;  // prefix + unknown key "key"

  // v itself; `key` names it in the error ("" for the object being read).
  const Json& Object(const Json& v, const std::string& key) const;
  int Int(const Json& v, const std::string& key) const;
  uint64_t Uint64(const Json& v, const std::string& key) const;
  double Number(const Json& v, const std::string& key) const;  // finite
  bool Bool(const Json& v, const std::string& key) const;
  std::string String(const Json& v, const std::string& key) const;

 private:
  std::string prefix_;
};

// A configuration's plain fields, each named once with its member: FromJson reads through it and
// ToJson writes through it, so a key cannot be read under one name and written under another.
//   static const FieldTable<OursConfig> kFields = {{"dim", &OursConfig::dim}, ...};
template <typename C>
class FieldTable {
 public:
  using Member = std::variant<int C::*, uint64_t C::*, double C::*, bool C::*, std::string C::*>;
  struct Field {
    const char* key;
    Member member;
  };
  FieldTable(std::initializer_list<Field> fields) : fields_(fields) {}

  bool Has(const std::string& key) const {
    for (const Field& f : fields_)
      if (key == f.key) return true;
    return false;
  }
  // Reads `v` into the member of `key` (errors name it `name`, e.g. "objective.seed"); false when
  // the table has no such key.
  bool Read(const ConfigFields& in, const std::string& key, const Json& v, const std::string& name,
            C& c) const {
    for (const Field& f : fields_) {
      if (key != f.key) continue;
      std::visit([&](auto m) { Assign(in, v, name, c.*m); }, f.member);
      return true;
    }
    return false;
  }
  // Sets j[key] for every field.
  void Write(const C& c, Json& j) const {
    for (const Field& f : fields_) std::visit([&](auto m) { j[f.key] = c.*m; }, f.member);
  }

 private:
  static void Assign(const ConfigFields& in, const Json& v, const std::string& n, int& out) {
    out = in.Int(v, n);
  }
  static void Assign(const ConfigFields& in, const Json& v, const std::string& n, uint64_t& out) {
    out = in.Uint64(v, n);
  }
  static void Assign(const ConfigFields& in, const Json& v, const std::string& n, double& out) {
    out = in.Number(v, n);
  }
  static void Assign(const ConfigFields& in, const Json& v, const std::string& n, bool& out) {
    out = in.Bool(v, n);
  }
  static void Assign(const ConfigFields& in, const Json& v, const std::string& n,
                     std::string& out) {
    out = in.String(v, n);
  }

  std::vector<Field> fields_;
};

// The product of non-negative sizes, or INT64_MAX when it overflows: for the checks that the
// sizes a network derives from a configuration fit an int before it computes them in int.
int64_t SizeProduct(std::initializer_list<int64_t> factors);

}  // namespace grop::learn
