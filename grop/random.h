// Seeded randomness for GROP.
//
// Every draw in GROP comes from an explicitly seeded engine derived from the run's seed and the
// item's id (DeriveSeed), so that an item's draws do not depend on thread count or work order.
//
// Why not std::uniform_real_distribution & co: the C++ standard fixes the engines' output
// (std::mt19937_64 is bit-exact everywhere) but leaves the distributions implementation-defined,
// so libstdc++ and libc++ draw different numbers from the same engine. Published pair lists must be
// byte-identical on any platform, so the few distributions we need are written here on top of the
// raw 64-bit engine output.
//
// Order of draws. C++ leaves the order in which a call's arguments are evaluated unspecified:
// GCC on x86-64 evaluates `Vec3(rng.Normal(), rng.Normal(), rng.Normal())` last argument first,
// clang first argument first, so such an expression gives a different vector, and every render,
// pair list or result drawn after it differs, by compiler. Two or more draws therefore never share
// a call's arguments; each is its own declarator (`const double z = rng.Normal(), y = ...;`, which
// C++ sequences left to right) or statement. Where an expression once shared them, the separate
// draws keep the order GCC gave it, last argument first, so that the published lists, renders and
// weights made with GCC stay byte-identical. Tests pin the streams that feed the published data
// (tests/grop/rotation_test.cc, tests/renderers/view_folders_test.cc), and CI runs them built by
// clang too (scripts/fuzz.sh).
#pragma once

#include <cstdint>
#include <random>
#include <string_view>

namespace grop {

// SplitMix64 finaliser (Steele, Lea, Flood, OOPSLA 2014): a bijective 64-bit mixer.
constexpr uint64_t Mix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// A seed for one item: mixes the run's seed with a key such as "jitter/pair-000123".
// FNV-1a over the key's bytes, then SplitMix64 with the seed; stable across platforms.
uint64_t DeriveSeed(uint64_t seed, std::string_view key);

class Rng {
 public:
  explicit Rng(uint64_t seed) : engine_(Mix64(seed)) {}
  Rng(uint64_t seed, std::string_view key) : Rng(DeriveSeed(seed, key)) {}

  uint64_t NextU64() { return engine_(); }
  // Uniform in [0, 1) with 53 random bits.
  double Uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  // Uniform in [lo, hi).
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Uniform integer in [0, n), n > 0, without modulo bias (rejection sampling).
  uint64_t Below(uint64_t n);
  // Standard normal (Box-Muller; the second value is discarded to keep the stream simple).
  double Normal();

 private:
  std::mt19937_64 engine_;
};

}  // namespace grop
