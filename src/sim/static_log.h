// A simulated long static log (issue 14): a unit at rest whose six channels
// carry the noise terms of src/noise/noise_model.h, generated one sample at
// a time and streamed to disk, so a 10 h, 2 kHz log (72 M samples, 9 GB of
// text) never is in memory.
//
// Per channel, over each sample interval (t_{k-1}, t_k] of dt = 1 / rate_hz
// the increment is
//   level dt                                  a constant rate (bias, Earth rate, g)
//   + N sqrt(dt) n                            white noise
//   + e_k - e_{k-1}                           quantization: a white angle
//       (velocity) error e, uniform over a step of sqrt(12) Q, the error of
//       a counter read out as increments
//   + b_{k-1} dt + K dt^1.5 (n1 / 2 + n2 / (2 sqrt 3)),  b_k = b_{k-1} + K sqrt(dt) n1
//                                             random walk: the exact integral
//                                             of a Brownian rate
//   + R (t_{k-1} + dt / 2) dt                 ramp R t
//   + sum_j integral of x_j                   bias instability
// with n, n1, n2 independent standard normals from seeded streams
// (MixSeed(seed, channel, term)). The bias instability (flicker, S(f) =
// B^2 / (pi f) one-sided, Allan deviation 0.664 B) is a sum of first-order
// Gauss-Markov processes x_j with correlation times spaced
// flicker_per_decade a decade from flicker_tc_min_s to flicker_tc_max_s,
// each of variance B^2 ln(r) / pi (r the spacing ratio): equal variances at
// geometric spacing sum to a 1/f spectrum between 1 / (2 pi tc_max) and
// 1 / (2 pi tc_min), so the Allan deviation is flat at 0.664 B for
// averaging times between a few tc_min and tc_max / 3 (ripple about 1 % at
// three a decade). A process with tc up to 128 samples is advanced every
// sample with its exact integral over the sample (the state and the
// integral are jointly normal given the state before); a longer one every
// 2^floor(log2(tc rate / 64)) samples, exactly, and integrated linearly in
// between (it moves by under 1/64 of its range over a step), which keeps
// the cost at a few normals a sample.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "src/data/campaign.h"
#include "src/noise/noise_model.h"
#include "src/sim/random.h"

namespace simucal {

struct StaticLogOptions {
  double rate_hz = 100.0;  // 1e6 / rate_hz must be a whole number (microsecond times)
  double duration_s = 3600.0;
  OutputKind output = OutputKind::kIncrement;
  uint64_t seed = 1;
  std::array<NoiseCoefficients, 6> noise{};  // per channel gx gy gz ax ay az, SI
  std::array<double, 6> level{{1.2e-5, -3.4e-5, 5.6e-5, 0.012, -0.034, 9.80665}};  // rad/s, m/s^2
  double flicker_tc_min_s = 0.1;
  double flicker_tc_max_s = 0.0;  // 0: the duration
  int flicker_per_decade = 3;
};

// The Gauss-Markov correlation times and the 1-sigma of each (per unit B).
void FlickerComponents(const StaticLogOptions& o, std::vector<double>* tc_s, double* sigma_per_b);

class StaticLogGenerator {
 public:
  explicit StaticLogGenerator(const StaticLogOptions& options);

  // Sample intervals in the log (the file has one sample more: the first
  // stands for (-dt, 0] and is not used, contract.md).
  int64_t intervals() const { return intervals_; }
  // Time of sample k (k / rate_hz), s.
  double Time(int64_t k) const { return static_cast<double>(k) / options_.rate_hz; }
  // The values of the next sample, k = 0, 1, ...: increments over
  // (t_{k-1}, t_k] (rad, m/s), or for rate output the increment / dt.
  void Next(std::array<double, 6>* v);

 private:
  struct Markov {
    double phi = 0.0, q = 0.0;  // x' = phi x + q sigma n over a step
    int64_t step = 1;           // samples between updates
    // step 1: the integral over the sample, tc (1 - phi) x + sigma (a n + b n'),
    // with n the normal of the state's update (jointly normal).
    double mean_integral = 0.0, a = 0.0, b = 0.0;
    int64_t at = 0;             // samples since the last update
    std::array<double, 6> prev{}, next{};
  };
  StaticLogOptions options_;
  double dt_ = 0.0;
  int64_t intervals_ = 0;
  int64_t k_ = 0;
  std::vector<NormalStream> white_, walk_, quant_, flicker_;
  std::array<double, 6> walk_rate_{}, quant_error_{};
  std::vector<Markov> markov_;
  double flicker_sigma_per_b_ = 0.0;
};

// The whole log in memory (tests, benchmarks): samples 0 .. intervals(),
// file lines 2, 3, ... as WriteStaticCampaign would write them.
ImuLog SimulateStaticLog(const StaticLogOptions& options);

// Writes a campaign of one run, DIR/campaign.yaml (handheld: no plan),
// DIR/run01/imu.csv (imu.csv.gz with gzip) and DIR/noise_truth.json (the
// coefficients, SI, in NOISE.json's names), streaming the log. Built in a
// sibling temporary folder and renamed: nothing partial is left. progress
// (may be empty) gets the fraction done now and then.
void WriteStaticCampaign(const StaticLogOptions& options, const std::string& dir, bool gzip,
                         const std::function<void(double)>& progress = {});

}  // namespace simucal
