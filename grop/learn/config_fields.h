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

// The product of non-negative sizes, or INT64_MAX when it overflows: for the checks that the
// sizes a network derives from a configuration fit an int before it computes them in int.
int64_t SizeProduct(std::initializer_list<int64_t> factors);

}  // namespace grop::learn
