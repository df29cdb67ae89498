// Seeded, portable random streams for the simulator: std::mt19937_64 is
// specified bit-exactly by the standard, but std::normal_distribution is
// not, so normals are drawn here by Box-Muller from the raw 64-bit outputs.
// Same seed, same numbers, on every platform.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

namespace simucal {

// SplitMix64's finaliser (Steele, Lea and Flood 2014).
inline uint64_t SplitMix64Finalize(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// Decorrelates (seed, run, stream) into one seed.
inline uint64_t MixSeed(uint64_t seed, uint64_t run, uint64_t stream) {
  return SplitMix64Finalize(seed * 0x9E3779B97F4A7C15ULL + run * 0xBF58476D1CE4E5B9ULL +
                            stream * 0x94D049BB133111EBULL + 0x2545F4914F6CDD1DULL);
}

// How a NormalStream turns uniform draws into normals. Box-Muller is the
// stream of every written campaign (simulate, study, model-study: their
// numbers are fixed by it). The ziggurat (Marsaglia and Tsang 2000, with
// Doornik's 2005 independent layer bits) draws the same standard normal
// distribution about four times faster (BM_Issue18_Normals: 5.9 against
// 24.5 ns a normal; one engine output for 99 % of the draws, no log, sqrt
// or sin/cos), from SplitMix64's outputs (Steele et al. 2014; passes
// BigCrush, a few times faster than mt19937_64): for Monte Carlo noise
// that is never written (consistency, issue 18), where only the
// distribution matters.
enum class NormalMethod { kBoxMuller, kZiggurat };

class NormalStream {
 public:
  explicit NormalStream(uint64_t seed, NormalMethod method = NormalMethod::kBoxMuller)
      : engine_(seed), ziggurat_(method == NormalMethod::kZiggurat), splitmix_(seed) {}

  // Uniform on (0, 1), 53 random bits.
  double Uniform() {
    return (static_cast<double>(Next() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  }

  // Standard normal.
  double Normal() {
    if (ziggurat_) return Ziggurat();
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
  // 128 layers of equal area v under exp(-x^2/2) (unnormalised), the base
  // layer holding the tail beyond r (Doornik's ZIGNOR constants).
  struct ZigguratTables {
    static constexpr int kLayers = 128;
    static constexpr double kR = 3.442619855899;
    static constexpr double kV = 9.91256303526217e-3;
    double x[kLayers + 1];
    double ratio[kLayers];  // x[i + 1] / x[i]
    ZigguratTables() {
      double f = std::exp(-0.5 * kR * kR);
      x[0] = kV / f;
      x[1] = kR;
      x[kLayers] = 0.0;
      for (int i = 2; i < kLayers; ++i) {
        x[i] = std::sqrt(-2.0 * std::log(kV / x[i - 1] + f));
        f = std::exp(-0.5 * x[i] * x[i]);
      }
      for (int i = 0; i < kLayers; ++i) ratio[i] = x[i + 1] / x[i];
    }
  };

  double Ziggurat() {
    static const ZigguratTables t;
    for (;;) {
      const uint64_t bits = Next();
      // u uniform on (-1, 1) from the high 53 bits, the layer from the low 7.
      const double u = 2.0 * ((static_cast<double>(bits >> 11) + 0.5) * (1.0 / 9007199254740992.0)) - 1.0;
      const int i = static_cast<int>(bits & 0x7F);
      if (std::abs(u) < t.ratio[i]) return u * t.x[i];  // inside the layer's rectangle
      if (i == 0) {  // the tail beyond r (Marsaglia 1964)
        double x, y;
        do {
          x = std::log(Uniform()) / ZigguratTables::kR;
          y = std::log(Uniform());
        } while (-2.0 * y < x * x);
        return u < 0.0 ? x - ZigguratTables::kR : ZigguratTables::kR - x;
      }
      // The wedge between the rectangles of layers i and i + 1.
      const double x = u * t.x[i];
      const double f0 = std::exp(-0.5 * (t.x[i] * t.x[i] - x * x));
      const double f1 = std::exp(-0.5 * (t.x[i + 1] * t.x[i + 1] - x * x));
      if (f1 + Uniform() * (f0 - f1) < 1.0) return x;
    }
  }

  // The next 64 random bits: mt19937_64's (Box-Muller) or SplitMix64's
  // (the ziggurat).
  uint64_t Next() {
    if (!ziggurat_) return engine_();
    return SplitMix64Finalize(splitmix_ += 0x9E3779B97F4A7C15ULL);
  }

  std::mt19937_64 engine_;
  bool ziggurat_ = false;
  uint64_t splitmix_ = 0;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace simucal
