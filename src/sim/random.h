// Seeded, portable random streams for the simulator: std::mt19937_64 is
// specified bit-exactly by the standard, but std::normal_distribution is
// not, so normals are drawn here by Box-Muller from the raw 64-bit outputs.
// Same seed, same numbers, on every platform.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

namespace simucal {

// SplitMix64 finaliser: decorrelates (seed, run, stream) into one seed.
inline uint64_t MixSeed(uint64_t seed, uint64_t run, uint64_t stream) {
  uint64_t z = seed * 0x9E3779B97F4A7C15ULL + run * 0xBF58476D1CE4E5B9ULL +
               stream * 0x94D049BB133111EBULL + 0x2545F4914F6CDD1DULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

class NormalStream {
 public:
  explicit NormalStream(uint64_t seed) : engine_(seed) {}

  // Uniform on (0, 1), 53 random bits.
  double Uniform() {
    return (static_cast<double>(engine_() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  }

  // Standard normal.
  double Normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double r = std::sqrt(-2.0 * std::log(Uniform()));
    const double a = 2.0 * 3.14159265358979323846 * Uniform();
    spare_ = r * std::sin(a);
    has_spare_ = true;
    return r * std::cos(a);
  }

 private:
  std::mt19937_64 engine_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace simucal
