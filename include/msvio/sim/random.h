#pragma once
/// @file Deterministic random numbers for the simulator.
///
/// std::normal_distribution (and the other std distributions) are implementation-defined, so
/// the same seed gives different numbers on libstdc++ and libc++. The generator here uses only
/// std::mt19937_64 (fully specified by the standard) plus explicit transforms: 53-bit uniform
/// doubles and the Box-Muller transform. Results are bit-identical wherever std::log, std::sqrt
/// and std::cos are (one toolchain + libm: guaranteed; across libms: usually, not promised).

#include <cmath>
#include <cstdint>
#include <random>

namespace msvio::sim {

class Rng {
 public:
  explicit Rng(uint64_t seed) : eng_(seed) {}
  /// Raw 64-bit output.
  uint64_t bits() { return eng_(); }
  /// Uniform in (0, 1), never 0 or 1 (53-bit mantissa, offset by half a step).
  double uniform() { return (static_cast<double>(eng_() >> 11) + 0.5) * (1.0 / 9007199254740992.0); }
  /// Uniform in [a, b).
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  /// Uniform integer in [0, n) (n > 0; modulo bias is < 2^-40 for the n used here).
  uint64_t index(uint64_t n) { return eng_() % n; }
  /// Standard normal N(0, 1) by the Box-Muller transform (pairs cached).
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double r = std::sqrt(-2.0 * std::log(uniform()));
    const double a = 2.0 * M_PI * uniform();
    spare_ = r * std::sin(a);
    has_spare_ = true;
    return r * std::cos(a);
  }

 private:
  std::mt19937_64 eng_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

/// SplitMix64 finalizer: decorrelates derived seeds, e.g. mixSeed(seed ^ (frame << 8 | cam)).
inline uint64_t mixSeed(uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

}  // namespace msvio::sim
