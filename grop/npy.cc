#include "grop/npy.h"

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>

#include "grop/error.h"
#include "grop/files.h"

namespace grop {

static_assert(std::endian::native == std::endian::little,
              "the .npy reader assumes a little-endian host");

namespace {

bool IsSpace(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r';
}

// Where the value of `'key':` starts in the header dict (spaces skipped), or npos.
size_t HeaderValue(const std::string& header, const std::string& key) {
  // Built by appends: GCC 12 -O3 reports a false -Wrestrict for "'" + std::string&& here.
  std::string quoted = "'";
  quoted += Printable(key);
  quoted += "'";
  size_t at = header.find(quoted);
  if (at == std::string::npos) return at;
  at += quoted.size();
  while (at < header.size() && IsSpace(header[at])) ++at;
  if (at == header.size() || header[at] != ':') return std::string::npos;
  ++at;
  while (at < header.size() && IsSpace(header[at])) ++at;
  return at == header.size() ? std::string::npos : at;
}

}  // namespace

NpyArray ParseNpy(const std::string& b, const std::string& file) {
  auto fail = [&](const std::string& field, const std::string& what) -> NpyArray {
    throw FormatError(file, field, what);
  };
  if (b.size() < 10 || std::memcmp(b.data(), "\x93NUMPY", 6) != 0)
    return fail("", "not a .npy file (bad magic)");
  const int major = static_cast<unsigned char>(b[6]);
  size_t header_len = 0, offset = 0;
  if (major == 1) {
    header_len = static_cast<unsigned char>(b[8]) | (static_cast<unsigned char>(b[9]) << 8);
    offset = 10;
  } else if (major == 2 || major == 3) {
    if (b.size() < 12) return fail("", "truncated header");
    header_len = 0;
    for (int i = 0; i < 4; ++i)
      header_len |= size_t(static_cast<unsigned char>(b[8 + i])) << (8 * i);
    offset = 12;
  } else {
    return fail("version", "unsupported .npy version " + std::to_string(major));
  }
  if (b.size() < offset + header_len) return fail("", "truncated header");
  const std::string header = b.substr(offset, header_len);
  // The header is a Python dict literal, {'descr': '<f8', 'fortran_order': False, 'shape': (3,),
  // }, scanned by hand: libstdc++'s std::regex recurses once per character and overflowed the
  // stack (a crash) on a 65,000-character descr (a version 1 header may have 65,535 characters, a
  // version 2 one 4 GiB; tests/fuzz/corpus/npy/regression-long-header.npy).
  const size_t descr_at = HeaderValue(header, "descr");
  if (descr_at == std::string::npos || header[descr_at] != '\'')
    return fail("descr", "missing in header");
  const size_t descr_end = header.find('\'', descr_at + 1);
  if (descr_end == std::string::npos) return fail("descr", "missing in header");
  const std::string descr = header.substr(descr_at + 1, descr_end - descr_at - 1);
  const size_t order_at = HeaderValue(header, "fortran_order");
  if (order_at == std::string::npos) return fail("fortran_order", "missing in header");
  if (header.compare(order_at, 4, "True") == 0)
    return fail("fortran_order", "Fortran-order arrays are not supported");
  if (header.compare(order_at, 5, "False") != 0) return fail("fortran_order", "missing in header");
  const size_t shape_at = HeaderValue(header, "shape");
  if (shape_at == std::string::npos || header[shape_at] != '(')
    return fail("shape", "missing in header");
  const size_t shape_end = header.find(')', shape_at);
  if (shape_end == std::string::npos) return fail("shape", "missing in header");
  NpyArray a;
  size_t count = 1;
  // "(3, 4)", "(5,)", "()": sizes separated by commas, a trailing comma allowed.
  for (size_t i = shape_at + 1; i < shape_end;) {
    while (i < shape_end && IsSpace(header[i])) ++i;
    if (i == shape_end) break;
    size_t dim = 0, digits = 0;
    for (; i < shape_end && header[i] >= '0' && header[i] <= '9'; ++i, ++digits)
      if (__builtin_mul_overflow(dim, size_t{10}, &dim) ||
          __builtin_add_overflow(dim, size_t(header[i] - '0'), &dim))
        return fail("shape", "a size does not fit in 64 bits");
    while (i < shape_end && IsSpace(header[i])) ++i;
    if (digits == 0 || (i < shape_end && header[i] != ','))
      return fail("shape",
                  "not a tuple of sizes: (" +
                      header.substr(shape_at + 1, std::min<size_t>(shape_end - shape_at - 1, 40)) +
                      ")");
    ++i;  // the comma
    a.shape.push_back(dim);
    if (__builtin_mul_overflow(count, dim, &count))
      return fail("shape", "the array has more than 2^64 values");
  }
  size_t item = 0;
  bool integer = false;
  if (descr == "<f8" || descr == "float64") {
    item = 8;
  } else if (descr == "<f4" || descr == "float32") {
    item = 4;
  } else if (descr == "<i8" || descr == "int64") {
    item = 8;
    integer = true;
  } else if (descr == "<i4" || descr == "int32") {
    item = 4;
    integer = true;
  } else {
    return fail("descr", "unsupported dtype '" + Printable(descr) +
                             "' (need little-endian float32/64 or int32/64)");
  }
  const size_t data_off = offset + header_len;
  // Written as a division so that a huge shape cannot overflow into a small byte count.
  if ((b.size() - data_off) / item < count)
    return fail("", "data is truncated (expected " + std::to_string(count) + " values)");
  a.data.resize(count);
  const char* p = b.data() + data_off;
  for (size_t i = 0; i < count; ++i, p += item) {
    if (integer && item == 8) {
      int64_t v;
      std::memcpy(&v, p, 8);
      a.data[i] = static_cast<double>(v);
    } else if (integer) {
      int32_t v;
      std::memcpy(&v, p, 4);
      a.data[i] = v;
    } else if (item == 8) {
      double v;
      std::memcpy(&v, p, 8);
      a.data[i] = v;
    } else {
      float v;
      std::memcpy(&v, p, 4);
      a.data[i] = v;
    }
  }
  return a;
}

NpyArray ReadNpy(const std::filesystem::path& path) {
  return ParseNpy(ReadFile(path), path.string());
}

}  // namespace grop
