// The overlapping Allan variance of the six channels of a static log, in one
// streaming pass with memory independent of the log's length (issue 14).
//
// With y_i the value of sample interval i (an increment, or a rate) and
// X_n = sum_{i < n} (y_i - y_0) its cumulative sum (X_0 = 0; the first
// value y_0 is subtracted so the sums stay small however large the bias,
// and they are compensated (Neumaier) sums, so 72 M samples lose no digits),
// the estimator at a cluster of m samples is
//
//   S(m) = sum_e d_e^2,   d_e = X_e - 2 X_{e-m} + X_{e-2m},
//   AVAR(m tau0) = S(m) / (2 m^2 M)             (rates)
//                = S(m) / (2 m^2 tau0^2 M)      (increments),
//
// d_e being m times the difference of the means of the two clusters of m
// samples ending at e. Fully overlapping (e every sample, M = N - 2m + 1
// terms of a log of N intervals) is the textbook estimator (IEEE Std 952
// annex C). The cluster sizes are log-spaced (taus_per_decade), from 1 to
// the log's length / 9.
//
// Memory: X is kept only where a cluster needs it. Clusters of up to
// `exact_clusters` samples read a history of the last 2 exact_clusters + 1
// sums. A longer cluster m uses X at every s-th sample only (s = 2^L, level
// L of a pyramid: level L + 1 keeps every second sum of level L), with m a
// multiple of s and m / s between exact_clusters / 2 and exact_clusters: its
// terms are taken every s samples (M = (N - 2m) / s + 1), a partially
// overlapping estimator whose degrees of freedom the stride enters exactly
// (src/noise/noise_model.h: Greenhall and Riley's stride factor m / s). At
// m / s >= 32 it is within a fraction of a percent of the fully overlapping
// one's. Each level holds 2 exact_clusters + 1 sums per channel plus a block.
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <utility>
#include <vector>

namespace simucal {

constexpr int kNoiseChannels = 6;  // gx gy gz ax ay az
using ChannelValues = std::array<double, kNoiseChannels>;

struct AllanOptions {
  int taus_per_decade = 10;   // cluster sizes round(10^(k / taus_per_decade)), unique
  int exact_clusters = 64;    // longest cluster at stride 1; a power of 2, at least 8
  double max_tau_fraction = 1.0 / 9.0;  // longest cluster, as a fraction of the log
};

// One averaging time of a finished accumulation.
struct AllanPoint {
  int64_t m = 0;       // cluster, samples
  int64_t stride = 1;  // samples between successive terms
  int64_t terms = 0;   // M
  ChannelValues sum_sq{};  // S(m) per channel, in the values' units squared
};

// The cluster sizes of the grid, ascending: (m, stride) with m <= max_m.
std::vector<std::pair<int64_t, int64_t>> AllanClusters(const AllanOptions& options, int64_t max_m);

class AllanAccumulator {
 public:
  explicit AllanAccumulator(const AllanOptions& options = {});
  ~AllanAccumulator();
  AllanAccumulator(const AllanAccumulator&) = delete;
  AllanAccumulator& operator=(const AllanAccumulator&) = delete;

  // The values of the next sample interval.
  void Add(const ChannelValues& y);
  int64_t intervals() const { return n_; }

  // The points of clusters m <= intervals() * max_tau_fraction with at least
  // one term. Ends the accumulation (Add afterwards is an error).
  std::vector<AllanPoint> Finish();

 private:
  struct Level;
  void Process(int level);  // the pending sums of a level: its terms, and feeding the next level

  AllanOptions options_;
  std::vector<std::pair<int64_t, int64_t>> grid_;  // AllanClusters up to 2^50
  std::deque<Level> levels_;  // a deque: a new level leaves references to the others valid
  int64_t n_ = 0;
  bool finished_ = false;
  ChannelValues reference_{};
  ChannelValues sum_{}, compensation_{};  // X_n, Neumaier-compensated
};

}  // namespace simucal
