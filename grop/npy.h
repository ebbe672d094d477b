// A reader for NumPy .npy files (format versions 1.0-3.0), enough for Zero123's poses and the
// networks' reference outputs (index arrays included).
//
// Hand-written: Debian ships no C++ .npy library (cnpy is not packaged), and the format is a
// magic string, a Python-dict header and raw data. Supported: little-endian float32 ('<f4'),
// float64 ('<f8'), int32 ('<i4') and int64 ('<i8'; exact in the double data up to 2^53), C order
// (fortran_order False). Anything else is a clear error naming the file.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace grop {

struct NpyArray {
  std::vector<size_t> shape;
  std::vector<double> data;  // C order, converted to double
};

NpyArray ReadNpy(const std::filesystem::path& path);
// Parses the bytes of a .npy file; `file` names it in errors.
NpyArray ParseNpy(const std::string& bytes, const std::string& file);

}  // namespace grop
