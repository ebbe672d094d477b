#include "grop/learn/config_fields.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "grop/error.h"

namespace grop::learn {

namespace {

// What the value was, for an error: the number as written, or the type.
std::string Got(const Json& v) {
  return v.is_number() ? v.dump() : std::string(v.type_name());
}

// v as an int64 in [lo, hi] (bounds within +-2^53, so exact as doubles), or false.
bool IntegerIn(const Json& v, int64_t lo, int64_t hi, int64_t& out) {
  if (v.is_number_unsigned()) {
    const uint64_t u = v.get<uint64_t>();
    if (u > static_cast<uint64_t>(hi)) return false;
    out = static_cast<int64_t>(u);
  } else if (v.is_number_integer()) {
    out = v.get<int64_t>();
  } else if (v.is_number_float()) {
    const double d = v.get<double>();
    if (!(d == std::floor(d) && d >= static_cast<double>(lo) && d <= static_cast<double>(hi)))
      return false;
    out = static_cast<int64_t>(d);
  } else {
    return false;
  }
  return out >= lo && out <= hi;
}

// "[lo, hi]" (appended, not "[" + ...: GCC 12's -Wrestrict misfires on that form).
std::string Range(int64_t lo, uint64_t hi) {
  std::string r(1, '[');
  r += std::to_string(lo);
  r += ", ";
  r += std::to_string(hi);
  r += ']';
  return r;
}

}  // namespace

void ConfigFields::Fail(const std::string& key, const std::string& what) const {
  throw std::invalid_argument(prefix_ + (key.empty() ? "" : Quoted(key) + ": ") + what);
}

void ConfigFields::UnknownKey(const std::string& key) const {
  throw std::invalid_argument(prefix_ + "unknown key " + Quoted(key));
}

const Json& ConfigFields::Object(const Json& v, const std::string& key) const {
  if (!v.is_object()) Fail(key, "expected an object, got " + Got(v));
  return v;
}

int ConfigFields::Int(const Json& v, const std::string& key) const {
  constexpr int lo = std::numeric_limits<int>::min(), hi = std::numeric_limits<int>::max();
  int64_t i = 0;
  if (!IntegerIn(v, lo, hi, i))
    Fail(key, "expected an integer in " + Range(lo, hi) + ", got " + Got(v));
  return static_cast<int>(i);
}

uint64_t ConfigFields::Uint64(const Json& v, const std::string& key) const {
  if (v.is_number_unsigned()) return v.get<uint64_t>();
  if (v.is_number_integer() && v.get<int64_t>() >= 0)
    return static_cast<uint64_t>(v.get<int64_t>());
  if (v.is_number_float()) {
    // 2^64 is exact as a double; every integral double below it converts exactly.
    const double d = v.get<double>();
    if (d == std::floor(d) && d >= 0 && d < 18446744073709551616.0) return static_cast<uint64_t>(d);
  }
  Fail(key, "expected an integer in " + Range(0, std::numeric_limits<uint64_t>::max()) + ", got " +
                Got(v));
}

double ConfigFields::Number(const Json& v, const std::string& key) const {
  if (!v.is_number()) Fail(key, "expected a number, got " + Got(v));
  const double d = v.get<double>();
  if (!std::isfinite(d)) Fail(key, "expected a finite number");
  return d;
}

bool ConfigFields::Bool(const Json& v, const std::string& key) const {
  if (!v.is_boolean()) Fail(key, "expected true or false, got " + Got(v));
  return v.get<bool>();
}

std::string ConfigFields::String(const Json& v, const std::string& key) const {
  if (!v.is_string()) Fail(key, "expected a string, got " + Got(v));
  return v.get<std::string>();
}

int64_t SizeProduct(std::initializer_list<int64_t> factors) {
  int64_t p = 1;
  for (const int64_t f : factors)
    if (__builtin_mul_overflow(p, f, &p)) return std::numeric_limits<int64_t>::max();
  return p;
}

}  // namespace grop::learn
