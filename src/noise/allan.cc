#include "src/noise/allan.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Core>
#include <glog/logging.h>

namespace simucal {

namespace {

constexpr int64_t kBlock = 4096;          // sums processed at once per level
constexpr int64_t kLongestGridM = int64_t{1} << 50;

}  // namespace

std::vector<std::pair<int64_t, int64_t>> AllanClusters(const AllanOptions& o, int64_t max_m) {
  CHECK_GE(o.taus_per_decade, 1);
  CHECK(o.exact_clusters >= 8 && (o.exact_clusters & (o.exact_clusters - 1)) == 0)
      << "exact_clusters must be a power of 2, at least 8";
  std::vector<std::pair<int64_t, int64_t>> out;
  const double e = o.exact_clusters;
  for (int k = 0;; ++k) {
    const double raw = std::pow(10.0, static_cast<double>(k) / o.taus_per_decade);
    if (raw > static_cast<double>(max_m) + 0.5) break;
    const int level = raw <= e ? 0 : static_cast<int>(std::ceil(std::log2(raw / e) - 1e-12));
    const int64_t stride = int64_t{1} << level;
    const int64_t m = std::max<int64_t>(1, std::llround(raw / static_cast<double>(stride))) * stride;
    if (m > max_m) break;
    if (!out.empty() && out.back().first >= m) continue;
    out.emplace_back(m, stride);
  }
  return out;
}

// One level of the pyramid: the sums X at every stride-th sample, a history
// of the last `history` of them before the pending ones, and the clusters
// (in units of the stride) that read them.
struct AllanAccumulator::Level {
  int64_t stride = 1;
  std::vector<int64_t> j;  // clusters m = j * stride
  std::vector<ChannelValues> sum_sq;
  int64_t history = 0;  // sums kept before the pending ones
  std::array<std::vector<double>, kNoiseChannels> buf;  // [kept history | pending]
  int64_t kept = 0, pending = 0;
  int64_t count = 0;  // sums received (the next one's index at this level)

  Level(int64_t stride_in, const std::vector<std::pair<int64_t, int64_t>>& grid, int64_t history_in)
      : stride(stride_in), history(history_in) {
    for (const auto& [m, s] : grid) {
      if (s == stride) j.push_back(m / s);
    }
    sum_sq.assign(j.size(), ChannelValues{});
    for (auto& b : buf) b.assign(static_cast<size_t>(history + kBlock), 0.0);
    // X_0 = 0: the first sum of every level.
    kept = 0;
    pending = 1;
    count = 1;
  }

  void Push(const double* x) {
    for (int c = 0; c < kNoiseChannels; ++c) buf[c][static_cast<size_t>(kept + pending)] = x[c];
    ++pending;
    ++count;
  }
  bool full() const { return pending == kBlock; }
};

AllanAccumulator::AllanAccumulator(const AllanOptions& options)
    : options_(options), grid_(AllanClusters(options_, kLongestGridM)) {
  levels_.emplace_back(1, grid_, 2 * options_.exact_clusters);
}

AllanAccumulator::~AllanAccumulator() = default;

void AllanAccumulator::Add(const ChannelValues& y) {
  CHECK(!finished_) << "Add after Finish";
  if (n_ == 0) reference_ = y;
  ChannelValues x;
  for (int c = 0; c < kNoiseChannels; ++c) {
    // Neumaier's compensated sum of y - y_0.
    const double v = y[c] - reference_[c];
    const double t = sum_[c] + v;
    compensation_[c] += std::abs(sum_[c]) >= std::abs(v) ? (sum_[c] - t) + v : (v - t) + sum_[c];
    sum_[c] = t;
    x[c] = t + compensation_[c];
  }
  ++n_;
  Level& level0 = levels_[0];
  level0.Push(x.data());
  if (level0.full()) Process(0);
}

void AllanAccumulator::Process(int index) {
  Level& lv = levels_[static_cast<size_t>(index)];
  if (lv.pending == 0) return;
  const int64_t before = lv.count - lv.pending;  // index of the first pending sum
  for (size_t k = 0; k < lv.j.size(); ++k) {
    const int64_t j = lv.j[k];
    const int64_t first = std::max(before, 2 * j);
    const int64_t len = lv.count - first;
    if (len <= 0) continue;
    const int64_t p = lv.kept + first - before;
    for (int c = 0; c < kNoiseChannels; ++c) {
      const double* b = lv.buf[c].data();
      using Map = Eigen::Map<const Eigen::ArrayXd>;
      const Map x0(b + p, len), x1(b + p - j, len), x2(b + p - 2 * j, len);
      lv.sum_sq[k][c] += (x0 - 2.0 * x1 + x2).square().sum();
    }
  }
  // Every second sum goes up a level (index n here is n / 2 there); the next
  // level starts when it would get its second sum (its first is X_0 = 0).
  const int64_t first_up = std::max<int64_t>(2, before + (before % 2));
  if (first_up < lv.count) {
    if (static_cast<size_t>(index) + 1 == levels_.size()) {
      levels_.emplace_back(2 * lv.stride, grid_, 2 * options_.exact_clusters);
    }
    Level& up = levels_[static_cast<size_t>(index) + 1];
    double x[kNoiseChannels];
    for (int64_t n = first_up; n < lv.count; n += 2) {
      for (int c = 0; c < kNoiseChannels; ++c) x[c] = lv.buf[c][static_cast<size_t>(lv.kept + n - before)];
      up.Push(x);
      if (up.full()) Process(index + 1);
    }
  }
  const int64_t total = lv.kept + lv.pending;
  const int64_t keep = std::min(lv.history, total);
  for (auto& b : lv.buf) std::copy(b.begin() + (total - keep), b.begin() + total, b.begin());
  lv.kept = keep;
  lv.pending = 0;
}

std::vector<AllanPoint> AllanAccumulator::Finish() {
  CHECK(!finished_) << "Finish twice";
  finished_ = true;
  for (size_t i = 0; i < levels_.size(); ++i) Process(static_cast<int>(i));
  const auto max_m = static_cast<int64_t>(std::floor(static_cast<double>(n_) * options_.max_tau_fraction));
  std::vector<AllanPoint> out;
  for (const Level& lv : levels_) {
    for (size_t k = 0; k < lv.j.size(); ++k) {
      AllanPoint p;
      p.m = lv.j[k] * lv.stride;
      p.stride = lv.stride;
      p.terms = lv.count - 2 * lv.j[k];
      p.sum_sq = lv.sum_sq[k];
      if (p.m <= max_m && p.terms > 0) out.push_back(p);
    }
  }
  std::sort(out.begin(), out.end(), [](const AllanPoint& a, const AllanPoint& b) { return a.m < b.m; });
  return out;
}

}  // namespace simucal
