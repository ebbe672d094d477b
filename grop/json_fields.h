// Typed access to JSON fields that names the file and the field on every error.
//
//   JsonIn in("pairs.json");
//   const auto& doc = in.Parse(text);
//   Mat3 k = in.Mat3At(in.Get(view, "K", "pairs[3].reference"), "pairs[3].reference.K");
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "grop/rotation.h"

namespace grop {

using Json = nlohmann::json;
// Keys in insertion order, for files people read (headers first, pairs last).
using OrderedJson = nlohmann::ordered_json;

class JsonIn {
 public:
  explicit JsonIn(std::string file) : file_(std::move(file)) {}
  const std::string& file() const { return file_; }

  // Parses text; a syntax error (e.g. truncated file) names the file and the byte offset.
  Json Parse(std::string_view text) const;

  // Throws FormatError(file, path, what).
  [[noreturn]] void Fail(const std::string& path, const std::string& what) const;

  // obj[key]; `path` is obj's own path ("" at the top); errors name "path.key".
  const Json& Get(const Json& obj, std::string_view key, const std::string& path) const;
  const Json* Find(const Json& obj, std::string_view key, const std::string& path) const;
  static std::string Join(const std::string& path, std::string_view key);

  const Json& Object(const Json& v, const std::string& path) const;
  const Json& Array(const Json& v, const std::string& path) const;
  std::string String(const Json& v, const std::string& path) const;
  double Number(const Json& v, const std::string& path) const;  // finite
  int64_t Integer(const Json& v, const std::string& path) const;
  std::vector<double> Numbers(const Json& v, size_t n, const std::string& path) const;
  Mat3 Mat3At(const Json& v, const std::string& path) const;  // 9 numbers, row-major

 private:
  std::string file_;
};

// Canonical JSON text, the form GROP hashes: object keys sorted (byte order of UTF-8, which is
// code-point order), no whitespace, strings UTF-8 with only the mandatory escapes, and every
// number written as a double the way Python's repr() writes floats (shortest round-trip digits;
// scientific notation when the decimal exponent is below -4 or at least 16; "1.0" not "1").
// Integers are written as doubles too, so 1 and 1.0 are the same. This equals Python's
//   json.dumps(v, sort_keys=True, separators=(",", ":"), ensure_ascii=False)
// on the same data with every number converted to float. Hand-written because no packaged JSON
// library prints numbers in one fixed cross-language form (nlohmann's Grisu2 output is exact but
// not always the shortest). Throws std::invalid_argument for NaN or infinite numbers.
std::string CanonicalJson(const Json& v);
// One double in the form above ("0.1", "1e-05", "1.0", "1e+16").
std::string ReprDouble(double v);

// JSON array of a matrix's entries, row-major.
Json JsonFromMat3(const Mat3& m);

// v as a JSON number, or null where it is NaN or infinite (JSON holds neither): a figure that
// has nothing to be taken over (a median of no pairs) reads as null, not as a parse error.
Json NumberOrNull(double v);

}  // namespace grop
