#include "grop/random.h"

#include <cmath>
#include <limits>
#include <numbers>

namespace grop {

uint64_t DeriveSeed(uint64_t seed, std::string_view key) {
  uint64_t h = 0xCBF29CE484222325ull;  // FNV-1a 64-bit offset basis
  for (unsigned char c : key) {
    h ^= c;
    h *= 0x100000001B3ull;  // FNV prime
  }
  return Mix64(Mix64(seed) ^ h);
}

uint64_t Rng::Below(uint64_t n) {
  // Reject the top partial block so that every residue is equally likely.
  const uint64_t limit =
      std::numeric_limits<uint64_t>::max() - std::numeric_limits<uint64_t>::max() % n;
  uint64_t x;
  do {
    x = engine_();
  } while (x >= limit);
  return x % n;
}

double Rng::Normal() {
  double u1;
  do {
    u1 = Uniform();
  } while (u1 <= 0.0);
  const double u2 = Uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

}  // namespace grop
