// Fuzzes the .npy reader (grop/npy.h: ParseNpy, what ReadNpy runs on Zero123's poses and the
// networks' reference outputs).
#include "fuzz_util.h"
#include "grop/npy.h"

using namespace grop;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  fuzz::ExpectOnly(
      [&] {
        const NpyArray a = ParseNpy(bytes, "fuzz.npy");
        size_t count = 1;
        for (size_t d : a.shape)
          if (__builtin_mul_overflow(count, d, &count)) fuzz::Bug("a shape of over 2^64 values");
        if (count != a.data.size()) fuzz::Bug("the data does not have the shape's size");
      },
      "fuzz.npy");
  return 0;
}
