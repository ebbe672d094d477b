#include "grop/npy.h"

#include <bit>
#include <cstdint>
#include <cstring>
#include <regex>

#include "grop/error.h"
#include "grop/files.h"

namespace grop {

static_assert(std::endian::native == std::endian::little,
              "the .npy reader assumes a little-endian host");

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
  std::smatch m;
  if (!std::regex_search(header, m, std::regex(R"('descr'\s*:\s*'([^']*)')")))
    return fail("descr", "missing in header");
  const std::string descr = m[1];
  if (!std::regex_search(header, m, std::regex(R"('fortran_order'\s*:\s*(True|False))")))
    return fail("fortran_order", "missing in header");
  if (m[1] == "True") return fail("fortran_order", "Fortran-order arrays are not supported");
  if (!std::regex_search(header, m, std::regex(R"('shape'\s*:\s*\(([^)]*)\))")))
    return fail("shape", "missing in header");
  NpyArray a;
  const std::string dims = m[1];
  size_t count = 1;
  static const std::regex kDim(R"(\d+)");
  for (std::sregex_iterator it(dims.begin(), dims.end(), kDim), end; it != end; ++it) {
    a.shape.push_back(std::stoul(it->str()));
    count *= a.shape.back();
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
    return fail("descr",
                "unsupported dtype '" + descr + "' (need little-endian float32/64 or int32/64)");
  }
  const size_t data_off = offset + header_len;
  if (b.size() < data_off + count * item)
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
