// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Small deterministic random numbers (simulator, manufacturing tolerances, experiments): SplitMix64
// streams keyed by (seed, purpose, index), so a result does not depend on thread scheduling or call
// order and is the same on every platform (the standard distributions are implementation-defined).

#include <cmath>
#include <cstdint>
#include <string_view>

namespace waymark {

inline std::uint64_t SplitMix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

// Combines a seed with further keys into a new seed.
inline std::uint64_t MixSeed(std::uint64_t seed, std::uint64_t key) {
  return SplitMix64(seed ^ SplitMix64(key + 0x632BE59BD9B4E019ULL));
}

// FNV-1a of a name, to key streams by purpose ("plate", "noise_left").
inline std::uint64_t HashName(std::string_view name) {
  std::uint64_t h = 1469598103934665603ULL;
  for (const char c : name) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ULL;
  }
  return h;
}

class Random {
 public:
  explicit Random(std::uint64_t seed) : state_(SplitMix64(seed)) {}
  std::uint64_t Next() {
    state_ += 0x9E3779B97F4A7C15ULL;
    std::uint64_t z = state_;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  // Uniform in [0, 1).
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Standard normal (Marsaglia's polar method; the second value is cached).
  double Normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u, v, s;
    do {
      u = 2.0 * Uniform() - 1.0;
      v = 2.0 * Uniform() - 1.0;
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    const double f = std::sqrt(-2.0 * std::log(s) / s);
    spare_ = v * f;
    has_spare_ = true;
    return u * f;
  }

 private:
  std::uint64_t state_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace waymark
