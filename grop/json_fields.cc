#include "grop/json_fields.h"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <stdexcept>

#include "grop/error.h"

namespace grop {

namespace {
const char* TypeName(const Json& v) {
  return v.type_name();
}
}  // namespace

Json JsonIn::Parse(std::string_view text) const {
  try {
    return Json::parse(text);
  } catch (const Json::parse_error& e) {
    std::string what = "not valid JSON";
    if (e.byte >= text.size())
      what += " (the file ends early: truncated?)";
    else
      what += " at byte " + std::to_string(e.byte);
    throw FormatError(file_, "", what);
  } catch (const Json::out_of_range& e) {
    // A number beyond double's range (1e400): nlohmann's parser throws out_of_range 406 for it,
    // which escaped as "[json.exception.out_of_range.406] ..." without the file (found by
    // tests/fuzz/fuzz_options; every JSON file GROP reads goes through here).
    std::string what = e.what();
    if (const size_t end = what.find("] "); end != std::string::npos) what.erase(0, end + 2);
    throw FormatError(file_, "", "not valid JSON: " + what);
  }
}

void JsonIn::Fail(const std::string& path, const std::string& what) const {
  throw FormatError(file_, path.empty() ? "(top level)" : path, what);
}

std::string JsonIn::Join(const std::string& path, std::string_view key) {
  return path.empty() ? std::string(key) : path + "." + std::string(key);
}

const Json* JsonIn::Find(const Json& obj, std::string_view key, const std::string& path) const {
  Object(obj, path);
  auto it = obj.find(key);
  return it == obj.end() ? nullptr : &*it;
}

const Json& JsonIn::Get(const Json& obj, std::string_view key, const std::string& path) const {
  const Json* v = Find(obj, key, path);
  if (!v) Fail(Join(path, key), "missing field");
  return *v;
}

const Json& JsonIn::Object(const Json& v, const std::string& path) const {
  if (!v.is_object()) Fail(path, std::string("expected an object, got ") + TypeName(v));
  return v;
}

const Json& JsonIn::Array(const Json& v, const std::string& path) const {
  if (!v.is_array()) Fail(path, std::string("expected an array, got ") + TypeName(v));
  return v;
}

std::string JsonIn::String(const Json& v, const std::string& path) const {
  if (!v.is_string()) Fail(path, std::string("expected a string, got ") + TypeName(v));
  return v.get<std::string>();
}

double JsonIn::Number(const Json& v, const std::string& path) const {
  if (!v.is_number()) Fail(path, std::string("expected a number, got ") + TypeName(v));
  const double d = v.get<double>();
  if (!std::isfinite(d)) Fail(path, "expected a finite number");
  return d;
}

int64_t JsonIn::Integer(const Json& v, const std::string& path) const {
  // An unsigned beyond INT64_MAX (18446744073709551615) would wrap to a negative.
  if (v.is_number_unsigned() && v.get<uint64_t>() > static_cast<uint64_t>(INT64_MAX))
    Fail(path, "expected an integer, got " + v.dump() + " (beyond 64-bit signed)");
  if (v.is_number_integer()) return v.get<int64_t>();
  if (v.is_number_float()) {
    const double d = v.get<double>();
    if (std::isfinite(d) && d == std::floor(d) && std::abs(d) < 9e15)
      return static_cast<int64_t>(d);
  }
  Fail(path, std::string("expected an integer, got ") + (v.is_number() ? v.dump() : TypeName(v)));
}

std::vector<double> JsonIn::Numbers(const Json& v, size_t n, const std::string& path) const {
  Array(v, path);
  if (v.size() != n)
    Fail(path, "expected " + std::to_string(n) + " numbers, got " + std::to_string(v.size()));
  std::vector<double> out;
  out.reserve(n);
  for (size_t i = 0; i < n; ++i) out.push_back(Number(v[i], path + "[" + std::to_string(i) + "]"));
  return out;
}

Mat3 JsonIn::Mat3At(const Json& v, const std::string& path) const {
  const auto n = Numbers(v, 9, path);
  return Mat3FromRowMajor(n.data());
}

Json JsonFromMat3(const Mat3& m) {
  return Json(RowMajor(m));
}

Json NumberOrNull(double v) {
  return std::isfinite(v) ? Json(v) : Json(nullptr);
}

std::string ReprDouble(double v) {
  if (!std::isfinite(v)) throw std::invalid_argument("JSON cannot hold NaN or infinite numbers");
  if (v == 0) return std::signbit(v) ? "-0.0" : "0.0";
  // Shortest round-trip digits in scientific form: "d.ddde[+-]XX".
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::scientific);
  std::string sci(buf, res.ptr);
  const size_t e = sci.find('e');
  std::string mant = sci.substr(0, e);
  const int exp10 = std::stoi(sci.substr(e + 1));
  const bool neg = mant[0] == '-';
  if (neg) mant.erase(0, 1);
  std::string digits;
  for (char c : mant)
    if (c != '.') digits += c;
  std::string out = neg ? "-" : "";
  if (exp10 < -4 || exp10 >= 16) {
    out += digits[0];
    if (digits.size() > 1) {
      out += '.';
      out.append(digits, 1);
    }
    char ebuf[16];
    std::snprintf(ebuf, sizeof ebuf, "e%c%02d", exp10 < 0 ? '-' : '+', std::abs(exp10));
    out += ebuf;
    return out;
  }
  const int point = exp10 + 1;  // digits before the decimal point
  if (point <= 0) {
    out += "0.";
    out.append(static_cast<size_t>(-point), '0');
    out += digits;
  } else if (point >= static_cast<int>(digits.size())) {
    out += digits;
    out.append(static_cast<size_t>(point) - digits.size(), '0');
    out += ".0";
  } else {
    out.append(digits, 0, static_cast<size_t>(point));
    out += '.';
    out.append(digits, static_cast<size_t>(point));
  }
  return out;
}

namespace {
void CanonicalInto(const Json& v, std::string& out) {
  switch (v.type()) {
    case Json::value_t::object: {
      out += '{';
      bool first = true;
      for (auto it = v.begin(); it != v.end(); ++it) {  // std::map: keys already sorted
        if (!first) out += ',';
        first = false;
        out += Json(it.key()).dump(-1, ' ', false, Json::error_handler_t::strict);
        out += ':';
        CanonicalInto(it.value(), out);
      }
      out += '}';
      break;
    }
    case Json::value_t::array: {
      out += '[';
      for (size_t i = 0; i < v.size(); ++i) {
        if (i) out += ',';
        CanonicalInto(v[i], out);
      }
      out += ']';
      break;
    }
    case Json::value_t::number_integer:
    case Json::value_t::number_unsigned:
    case Json::value_t::number_float:
      out += ReprDouble(v.get<double>());
      break;
    default:  // string, boolean, null
      out += v.dump(-1, ' ', false, Json::error_handler_t::strict);
  }
}
}  // namespace

std::string CanonicalJson(const Json& v) {
  std::string out;
  CanonicalInto(v, out);
  return out;
}

}  // namespace grop
