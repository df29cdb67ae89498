#include "src/data/measurements.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <optional>
#include <utility>
#include <vector>

#include <glog/logging.h>

#include "src/base/error.h"
#include "src/base/statistics.h"

namespace simucal {

namespace {

// Samples i of a step: t_start < t[i] <= t_end, i >= 1.
std::pair<size_t, size_t> StepRange(const ImuLog& log, double t_start, double t_end) {
  const auto begin = std::upper_bound(log.t.begin(), log.t.end(), t_start);
  const auto end = std::upper_bound(log.t.begin(), log.t.end(), t_end);
  size_t b = static_cast<size_t>(begin - log.t.begin());
  const size_t e = static_cast<size_t>(end - log.t.begin());
  if (b == 0) b = 1;
  return {b, std::max(b, e)};
}

std::string Seconds(double t) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.6f", t);
  return buf;
}

// First usable sample of [b, e): skips a first sample that follows a gap
// (a gap between steps, contract.md).
size_t SkipGapAtStart(const ImuLog& log, size_t b, size_t e, double median_dt) {
  return b < e && log.t[b] - log.t[b - 1] > 1.5 * median_dt ? b + 1 : b;
}

// The gap between samples at t_prev and t.
std::string GapText(double t_prev, double t, double median_dt, const std::string& where) {
  const double dt = t - t_prev;
  return "time gap of " + Seconds(dt) + " s (median dt " + Seconds(median_dt) + " s, " +
         std::to_string(MissingSamples(dt, median_dt)) + " missing samples) inside " + where + " between t = " +
         Seconds(t_prev) + " and " + Seconds(t);
}
std::string GapText(const ImuLog& log, size_t i, double median_dt, const std::string& where) {
  return GapText(log.t[i - 1], log.t[i], median_dt, where);
}

int LineOf(const ImuLog& log, size_t i) { return log.line.empty() ? 0 : log.line[i]; }

// Saturated samples: a channel flat at its extreme value over the whole
// log for at least five samples of a step while another channel still
// changes (a noise-free log, flat in every channel at rest, is not
// saturated). Finish throws naming the step, the channel and the time.
// The step's samples are handed to Add in order (one pass for the six
// channels: a pass per channel read the samples six times over); the error
// is the first channel's, in channel order, at its first saturated sample,
// as channel by channel.
class SaturationScan {
 public:
  SaturationScan(const std::array<double, 6>& lo, const std::array<double, 6>& hi) : lo_(lo), hi_(hi) {
    found_.fill(kNone);
  }
  // Sample n (0: the step's first) with values v; prev: the sample before
  // it (n > 0).
  void Add(size_t n, const std::array<double, 6>& v, const std::array<double, 6>& prev, double t, int line) {
    for (int c = 0; c < 6; ++c) {
      if (lo_[c] == hi_[c] || found_[c] != kNone) continue;
      const bool flat_at_limit = (v[c] == hi_[c] || v[c] == lo_[c]) && n > 0 && v[c] == prev[c];
      if (!flat_at_limit) {
        run_[c] = 0;
        others_move_[c] = false;
        continue;
      }
      ++run_[c];
      for (int o = 0; o < 6; ++o) others_move_[c] = others_move_[c] || (o != c && v[o] != prev[o]);
      if (run_[c] + 1 >= kMinRun && others_move_[c]) {
        found_[c] = n;
        found_t_[c] = t;
        found_line_[c] = line;
        found_value_[c] = v[c];
      }
    }
  }
  void Finish(const std::string& id, const std::string& imu_path) const {
    static const char* const kChannel[6] = {"gyro x", "gyro y", "gyro z", "accelerometer x", "accelerometer y",
                                            "accelerometer z"};
    for (int c = 0; c < 6; ++c) {
      if (found_[c] == kNone) continue;
      char buf[96];
      std::snprintf(buf, sizeof(buf), "%.6f", found_t_[c]);
      throw InputError(imu_path, found_line_[c],
                       std::string("saturated samples in step '") + id + "': " + kChannel[c] + " flat at " +
                           std::to_string(found_value_[c]) + " (its limit in this log) up to t = " + buf + " s");
    }
  }

 private:
  static constexpr size_t kMinRun = 5;
  static constexpr size_t kNone = static_cast<size_t>(-1);
  std::array<double, 6> lo_, hi_;
  std::array<size_t, 6> run_{}, found_;
  std::array<bool, 6> others_move_{};
  std::array<double, 6> found_t_{}, found_value_{};
  std::array<int, 6> found_line_{};
};

void CheckSaturation(const ImuLog& log, size_t b, size_t e, const std::array<double, 6>& lo,
                     const std::array<double, 6>& hi, const std::string& id, const std::string& imu_path) {
  SaturationScan scan(lo, hi);
  for (size_t i = b; i < e; ++i) scan.Add(i - b, log.v[i], log.v[i - 1], log.t[i], log.line.empty() ? 0 : log.line[i]);
  scan.Finish(id, imu_path);
}

// The dt-weighted mean temperature of each triad over some samples.
class TemperatureSum {
 public:
  void Add(double dt, double gyro_c, double acc_c) {
    gyro_ += gyro_c * dt;
    acc_ += acc_c * dt;
    dt_ += dt;
  }
  void Set(std::optional<double>* gyro_c, std::optional<double>* acc_c) const {
    if (!(dt_ > 0.0)) return;
    *gyro_c = gyro_ / dt_;
    *acc_c = acc_ / dt_;
  }

 private:
  double gyro_ = 0.0, acc_ = 0.0, dt_ = 0.0;
};

// TemperatureSum over samples i of a log (nothing when it has no thermometer).
class TemperatureMean {
 public:
  explicit TemperatureMean(const ImuLog& log) : log_(log) {
    CHECK(!log.HasTemperature() || log.temp_gyro_c.size() == log.size());
    CHECK(log.temp_acc_c.empty() || log.temp_acc_c.size() == log.size());
  }
  void Add(size_t i) {
    if (log_.HasTemperature()) sum_.Add(log_.t[i] - log_.t[i - 1], log_.GyroTempC(i), log_.AccTempC(i));
  }
  void Set(std::optional<double>* gyro_c, std::optional<double>* acc_c) const { sum_.Set(gyro_c, acc_c); }

 private:
  const ImuLog& log_;
  TemperatureSum sum_;
};

// The raw increments of samples [b, e) as a turn (no gap inside).
// Sample i's increments appended to a turn.
void AddSample(const ImuLog& log, size_t i, TurnMeasurement* t) {
  Vec3<double> dth, dv;
  log.Increment(i, &dth, &dv);
  t->dtheta.push_back(dth);
  t->dv.push_back(dv);
  t->dt_s.push_back(log.t[i] - log.t[i - 1]);
  t->duration_s += t->dt_s.back();
}

TurnMeasurement CollectMotion(const ImuLog& log, size_t b, size_t e, const std::string& id) {
  TurnMeasurement t;
  t.id = id;
  t.dtheta.reserve(e - b);
  t.dv.reserve(e - b);
  t.dt_s.reserve(e - b);
  t.t_start = log.t[b - 1];
  t.t_end = log.t[e - 1];
  TemperatureMean temp(log);
  for (size_t i = b; i < e; ++i) {
    AddSample(log, i, &t);
    temp.Add(i);
  }
  temp.Set(&t.temp_gyro_c, &t.temp_acc_c);
  return t;
}

// A turn whose gaps inside are bridged (rate samples, at most
// max_turn_gap_samples missing a gap) or refused (increment samples, or
// longer gaps): the k missing samples and the one after the gap become k + 1
// equal intervals whose rates go linearly from the sample before the gap
// to the one after it.
TurnMeasurement CollectTurn(const ImuLog& log, size_t b, size_t e, const std::string& id, double median_dt,
                            const MeasurementOptions& options, const std::string& imu_path,
                            std::vector<std::string>* notes) {
  const double limit = 1.5 * median_dt;
  std::vector<size_t> gaps;
  for (size_t i = b + 1; i < e; ++i) {
    if (log.t[i] - log.t[i - 1] > limit) gaps.push_back(i);
  }
  if (gaps.empty()) return CollectMotion(log, b, e, id);
  const std::string where = "rotation '" + id + "'";
  for (size_t i : gaps) {
    const int k = MissingSamples(log.t[i] - log.t[i - 1], median_dt);
    if (log.kind == OutputKind::kIncrement) {
      throw InputError(imu_path, LineOf(log, i),
                       GapText(log, i, median_dt, where) +
                           ": an increment log that lost samples inside a turn lost the angle they held, which "
                           "nothing can recover (re-record the run, or leave the turn out of plan.yaml)");
    }
    if (k > options.max_turn_gap_samples) {
      throw InputError(imu_path, LineOf(log, i),
                       GapText(log, i, median_dt, where) + ": up to " + std::to_string(options.max_turn_gap_samples) +
                           " missing rate samples are bridged inside a turn (--max_turn_gap_samples)");
    }
  }
  TurnMeasurement t;
  t.id = id;
  t.t_start = log.t[b - 1];
  t.t_end = log.t[e - 1];
  size_t next_gap = 0;
  TemperatureMean temp(log);
  for (size_t i = b; i < e; ++i) temp.Add(i);
  temp.Set(&t.temp_gyro_c, &t.temp_acc_c);
  std::string bridged;
  double bound_rad = 0.0;
  int missing = 0;
  for (size_t i = b; i < e; ++i) {
    if (next_gap < gaps.size() && gaps[next_gap] == i) {
      ++next_gap;
      const double dt = log.t[i] - log.t[i - 1];
      const int k = MissingSamples(dt, median_dt);
      const double sub = dt / (k + 1);
      const Vec3<double> g0(log.v[i - 1][0], log.v[i - 1][1], log.v[i - 1][2]), g1(log.v[i][0], log.v[i][1], log.v[i][2]);
      const Vec3<double> a0(log.v[i - 1][3], log.v[i - 1][4], log.v[i - 1][5]), a1(log.v[i][3], log.v[i][4], log.v[i][5]);
      for (int j = 1; j <= k + 1; ++j) {
        const double w = static_cast<double>(j) / (k + 1);
        t.dtheta.push_back((g0 + (g1 - g0) * w) * sub);
        t.dv.push_back((a0 + (a1 - a0) * w) * sub);
        t.dt_s.push_back(sub);
      }
      t.duration_s += dt;
      // Between the two rates when the rate moves monotonically across the
      // gap: the interpolated angle is off by at most half their difference
      // times the missing span.
      const double bound = 0.5 * (g1 - g0).norm() * k * sub;
      bound_rad += bound;
      missing += k;
      bridged += (bridged.empty() ? "" : ", ") + std::to_string(k) + " at t = " + Seconds(log.t[i - 1]) + " s";
      continue;
    }
    AddSample(log, i, &t);
  }
  if (notes != nullptr) {
    char buf[160];
    std::snprintf(buf, sizeof(buf), "%.3g deg (%.3g arcsec)", bound_rad / kDegToRad, bound_rad / kDegToRad * 3600.0);
    notes->push_back(where + ": " + std::to_string(missing) + " missing rate samples bridged (" + bridged +
                     ") by interpolating the rate linearly; the turn angle's error from it is at most " + buf +
                     " (half the rate change across each gap times its length, for a rate that moves "
                     "monotonically across it)");
  }
  return t;
}

// A channel that holds one value over the whole log while another changes:
// a dead or unconnected sensor (the turns move every gyro axis, the
// attitudes every accelerometer), refused before its constant is taken for
// the axis's reading. lo, hi: ChannelExtremes of a log of `kind` and
// `samples` samples (its first, which stands for no interval, included).
void CheckDeadChannels(OutputKind kind, size_t samples, const std::array<double, 6>& lo,
                       const std::array<double, 6>& hi, const std::string& imu_path) {
  bool any_moves = false;
  for (int c = 0; c < 6; ++c) any_moves = any_moves || lo[c] != hi[c];
  if (!any_moves) return;
  for (int c = 0; c < 6; ++c) {
    if (lo[c] != hi[c]) continue;
    const char* name = ImuCsvColumns(kind)[1 + c];
    char value[32];
    std::snprintf(value, sizeof(value), "%.9g", lo[c]);
    throw InputError(imu_path, 0,
                     std::string("column '") + name + "' holds " + value + " in all " +
                         std::to_string(samples - 1) + " samples while the others change: a dead or unconnected " +
                         (c < 3 ? "gyro" : "accelerometer") +
                         " channel (every axis sees the turns and the attitudes of a campaign); check the unit "
                         "and the logger's channel map");
  }
}

// Per channel the smallest and largest value of the log.
void ChannelExtremes(const ImuLog& log, std::array<double, 6>* lo, std::array<double, 6>* hi) {
  lo->fill(0.0);
  hi->fill(0.0);
  if (log.v.size() < 2) return;
  *lo = *hi = log.v[1];
  for (size_t i = 1; i < log.v.size(); ++i) {
    for (int c = 0; c < 6; ++c) {
      (*lo)[c] = std::min((*lo)[c], log.v[i][c]);
      (*hi)[c] = std::max((*hi)[c], log.v[i][c]);
    }
  }
}

// One static reduced as its samples pass, memory independent of its
// length: three passes over the step's samples i (t_start < t[i] <= t_end,
// i >= 1), each in order. Pass 0: the gaps, the sums of the mean and the
// temperatures; 1: the scatter of single-sample rates (increment / dt)
// about the mean, and the sums of the noise blocks; 2: the scatter of the
// block means about their mean (the white-noise densities: blocks of
// kNoiseBlockS of the used samples, at least kMinNoiseBlocks of them, the
// remainder joining no block; a block over a gap is the mean of its samples,
// of variance N^2 / (their dt sum) like any other). Samples left out of
// every sum: the first when it follows a gap (a gap between steps,
// contract.md), the one after a gap inside (its interval is not a
// sample's), those of an excluded interval (a knock).
class StaticReducer {
 public:
  StaticReducer(OutputKind kind, double t_start, double t_end, double median_dt_s, const std::string& id,
                const MeasurementOptions& options)
      : kind_(kind), median_dt_(median_dt_s), limit_(1.5 * median_dt_s), options_(options) {
    m_.id = id;
    m_.t_start = t_start;
    m_.t_end = t_end;
  }

  // Whether pass `pass` is needed (after the passes before it).
  bool NeedsPass(int pass) const { return pass < 2 || (pass == 2 && blocks_ > 0); }

  // The next sample of the step in this pass: its time t, the time of the
  // sample before it, its values, file line and thermometers (null: none;
  // temp_acc_c null with one thermometer).
  void Add(double t_prev, double t, const std::array<double, 6>& v, int line, const double* temp_gyro_c,
           const double* temp_acc_c) {
    const size_t n = n_++;
    const double dt = t - t_prev;
    if (n == 0) {
      if (pass_ == 0) skip_first_ = dt > limit_;
      if (skip_first_) return;
    }
    const bool after_gap = n > (skip_first_ ? 1u : 0u) && dt > limit_;
    if (pass_ == 0) {
      if (failed_) return;
      if (after_gap) {
        const int k = MissingSamples(dt, median_dt_);
        if (k > options_.max_static_gap_samples) {
          failed_ = true;
          error_line_ = line;
          error_ = GapText(t_prev, t, median_dt_, "step '" + m_.id + "'") + ": up to " +
                   std::to_string(options_.max_static_gap_samples) +
                   " missing samples are tolerated inside a static (--max_static_gap_samples)";
          return;
        }
        if (gaps_++ == 0) first_gap_t_ = t_prev;
        missing_ += k;
      }
    }
    bool excluded = false;
    for (const auto& [t0, t1] : options_.excluded) excluded = excluded || (t > t0 && t_prev < t1);
    if (after_gap || excluded) {
      if (pass_ == 0) left_out_ += !after_gap;
      return;
    }
    Vec3<double> dth, dv;
    SampleIncrement(kind_, dt, v, &dth, &dv);
    if (pass_ == 0) {
      if (temp_gyro_c != nullptr) temp_.Add(dt, *temp_gyro_c, temp_acc_c != nullptr ? *temp_acc_c : *temp_gyro_c);
      sum_g_ += dth;
      sum_a_ += dv;
      m_.duration_s += dt;
      ++m_.samples;
      return;
    }
    const int u = used_++;
    if (pass_ == 1) {
      ss_g_ += (dth / dt - m_.gyro_radps).cwiseAbs2();
      ss_a_ += (dv / dt - m_.acc_mps2).cwiseAbs2();
    }
    if (u >= blocks_ * per_block_) return;
    block_g_ += dth;
    block_a_ += dv;
    block_dt_ += dt;
    if ((u + 1) % per_block_ != 0) return;
    if (pass_ == 1) {
      blocks_g_ += block_g_;
      blocks_a_ += block_a_;
      blocks_dt_ += block_dt_;
    } else {
      // A block mean of white noise of density N over T has variance N^2 / T.
      ss_g_ += (block_g_ / block_dt_ - blocks_g_).cwiseAbs2() * block_dt_;
      ss_a_ += (block_a_ / block_dt_ - blocks_a_).cwiseAbs2() * block_dt_;
    }
    block_g_ = block_a_ = Vec3<double>::Zero();
    block_dt_ = 0.0;
  }

  // Ends the pass; after pass 0 throws InputError naming imu_path for a gap
  // too long and for fewer than two usable samples.
  void EndPass(const std::string& imu_path) {
    if (pass_ == 0) {
      if (failed_) throw InputError(imu_path, error_line_, error_);
      if (m_.samples < 2) {
        throw InputError(imu_path, 0,
                         "static '" + m_.id + "' (" + Seconds(m_.t_start) + " to " + Seconds(m_.t_end) +
                             " s) holds fewer than two usable samples");
      }
      temp_.Set(&m_.temp_gyro_c, &m_.temp_acc_c);
      m_.gyro_radps = sum_g_ / m_.duration_s;
      m_.acc_mps2 = sum_a_ / m_.duration_s;
      m_.mean_dt_s = m_.duration_s / m_.samples;
      if (m_.samples >= kMinNoiseBlocks) {
        per_block_ = std::clamp(static_cast<int>(std::lround(kNoiseBlockS / m_.mean_dt_s)), 1,
                                m_.samples / kMinNoiseBlocks);
        blocks_ = m_.samples / per_block_;
      }
    } else if (pass_ == 1) {
      m_.gyro_sample_sigma_radps = (ss_g_ / (m_.samples - 1)).cwiseSqrt();
      m_.acc_sample_sigma_mps2 = (ss_a_ / (m_.samples - 1)).cwiseSqrt();
      blocks_g_ /= blocks_dt_;  // the mean of the block means (weighted by their durations)
      blocks_a_ /= blocks_dt_;
      ss_g_ = ss_a_ = Vec3<double>::Zero();
    } else {
      m_.gyro_density_rad_sqrt_s = (ss_g_ / (blocks_ - 1)).cwiseSqrt();
      m_.acc_density_mps_sqrt_s = (ss_a_ / (blocks_ - 1)).cwiseSqrt();
      m_.noise_blocks = blocks_;
    }
    ++pass_;
    n_ = 0;
    used_ = 0;
  }

  // The measurement (after the passes needed); what it tolerated goes to
  // notes when given.
  StaticMeasurement Finish(std::vector<std::string>* notes) const {
    if (notes != nullptr && gaps_ > 0) {
      notes->push_back("static '" + m_.id + "': " + std::to_string(missing_) + " samples missing in " +
                       std::to_string(gaps_) + (gaps_ == 1 ? " gap" : " gaps") + " (the first at t = " +
                       Seconds(first_gap_t_) + " s); its mean uses the " + std::to_string(m_.samples) +
                       " samples there");
    }
    if (notes != nullptr && left_out_ > 0) {
      notes->push_back("static '" + m_.id + "': " + std::to_string(left_out_) +
                       " samples of a knock left out of its mean (--knock downweight)");
    }
    return m_;
  }

 private:
  OutputKind kind_;
  double median_dt_, limit_;
  const MeasurementOptions& options_;
  StaticMeasurement m_;
  int pass_ = 0;
  size_t n_ = 0;       // samples of the step seen in this pass
  int used_ = 0;       // used samples seen in this pass (passes 1, 2)
  bool skip_first_ = false;
  bool failed_ = false;
  int error_line_ = 0;
  std::string error_;
  int gaps_ = 0, missing_ = 0, left_out_ = 0;
  double first_gap_t_ = 0.0;
  TemperatureSum temp_;
  Vec3<double> sum_g_ = Vec3<double>::Zero(), sum_a_ = Vec3<double>::Zero();
  Vec3<double> ss_g_ = Vec3<double>::Zero(), ss_a_ = Vec3<double>::Zero();
  int per_block_ = 1, blocks_ = 0;
  Vec3<double> block_g_ = Vec3<double>::Zero(), block_a_ = Vec3<double>::Zero();
  double block_dt_ = 0.0;
  // Pass 1: the sums of the blocks; pass 2: the mean of the block means.
  Vec3<double> blocks_g_ = Vec3<double>::Zero(), blocks_a_ = Vec3<double>::Zero();
  double blocks_dt_ = 0.0;
};

// The thermometers of sample i of a log, as StaticReducer::Add takes them.
const double* GyroTempOf(const ImuLog& log, size_t i) {
  return log.HasTemperature() ? &log.temp_gyro_c[i] : nullptr;
}
const double* AccTempOf(const ImuLog& log, size_t i) {
  return log.temp_acc_c.empty() ? nullptr : &log.temp_acc_c[i];
}

}  // namespace

int RunMeasurements::StaticOfStep(int step) const {
  for (size_t i = 0; i < statics.size(); ++i) {
    if (statics[i].step == step) return static_cast<int>(i);
  }
  return -1;
}

namespace {

// The median of a log's intervals counted as they pass. The intervals of a
// log take few distinct values (its rate, rounding of the printed times,
// the odd gap): counted in a small open-addressing table, the median is the
// value whose cumulative count passes n / 2 in sorted order, the same
// element nth_element finds, in one pass and without an array of n
// intervals. Too many distinct values: Median() says so (nullopt).
class IntervalMedian {
 public:
  void Add(double dt) {
    ++n_;
    if (!few_) return;
    uint64_t bits;
    std::memcpy(&bits, &dt, sizeof(bits));
    size_t slot = static_cast<size_t>((bits * 0x9E3779B97F4A7C15ull) >> 55);  // 9 bits: kSlots
    while (count_[slot] != 0 && value_[slot] != dt) slot = (slot + 1) % kSlots;
    if (count_[slot] == 0) {
      value_[slot] = dt;
      few_ = ++distinct_ <= kMaxDistinct;
    }
    ++count_[slot];
  }
  bool few() const { return few_; }
  std::optional<double> Median() const {
    if (!few_) return std::nullopt;
    std::vector<std::pair<double, size_t>> sorted;
    for (size_t k = 0; k < kSlots; ++k) {
      if (count_[k] != 0) sorted.emplace_back(value_[k], count_[k]);
    }
    std::sort(sorted.begin(), sorted.end());
    size_t below = 0;  // intervals smaller than sorted[k]
    for (const auto& [dt, c] : sorted) {
      if (below + c > n_ / 2) return dt;
      below += c;
    }
    return std::nullopt;
  }

 private:
  static constexpr size_t kSlots = 512, kMaxDistinct = 256;
  std::array<double, kSlots> value_;
  std::array<size_t, kSlots> count_{};
  size_t distinct_ = 0, n_ = 0;
  bool few_ = true;
};

}  // namespace

double MedianDt(const ImuLog& log) {
  if (log.t.size() < 2) return 0.0;
  const size_t n = log.t.size() - 1;
  IntervalMedian median;
  for (size_t i = 1; i <= n && median.few(); ++i) median.Add(log.t[i] - log.t[i - 1]);
  if (const std::optional<double> m = median.Median()) return *m;
  std::vector<double> dt(n);
  for (size_t i = 1; i <= n; ++i) dt[i - 1] = log.t[i] - log.t[i - 1];
  return Median(std::move(dt));
}

int MissingSamples(double dt_s, double median_dt_s) {
  return std::max(1, static_cast<int>(std::lround(dt_s / median_dt_s)) - 1);
}

StaticMeasurement MeasureStatic(const ImuLog& log, double t_start, double t_end, double median_dt_s,
                                const std::string& id, const std::string& imu_path, const MeasurementOptions& options,
                                std::vector<std::string>* notes) {
  const auto [b, e] = StepRange(log, t_start, t_end);
  StaticReducer reducer(log.kind, t_start, t_end, median_dt_s, id, options);
  for (int pass = 0; reducer.NeedsPass(pass); ++pass) {
    for (size_t i = b; i < e; ++i) {
      reducer.Add(log.t[i - 1], log.t[i], log.v[i], LineOf(log, i), GyroTempOf(log, i), AccTempOf(log, i));
    }
    reducer.EndPass(imu_path);
  }
  return reducer.Finish(notes);
}

double TimingSigmaRad(const TurnMeasurement& turn, double median_dt_s) {
  const size_t n = turn.dt_s.size();
  if (n < 2) return 0.0;
  double scatter2 = 0.0;
  for (double dt : turn.dt_s) scatter2 += (dt - median_dt_s) * (dt - median_dt_s);
  // Below 1 ns RMS the scatter is the rounding of the stamps' doubles (1e-13
  // s at t = 1000 s), not a clock: regular stamps.
  constexpr double kRegularRmsS = 1e-9;
  const double stamp_var = scatter2 / static_cast<double>(n) / 2.0;
  if (stamp_var < kRegularRmsS * kRegularRmsS / 2.0) return 0.0;
  double steps2 = 0.0;
  Vec3<double> before = Vec3<double>::Zero();
  for (size_t i = 0; i < n; ++i) {
    const Vec3<double> rate = turn.dtheta[i] / turn.dt_s[i];
    steps2 += (rate - before).squaredNorm();
    before = rate;
  }
  steps2 += before.squaredNorm();
  return std::sqrt(stamp_var * steps2);
}

RunMeasurements ExtractMeasurements(const ImuLog& log, const Segments& segments, const Plan& plan,
                                    const std::string& imu_path, const MeasurementOptions& options) {
  RunMeasurements out;
  out.median_dt_s = MedianDt(log);
  out.log_samples = log.size();
  if (log.size() > 0) {
    out.t_begin_s = log.t.front();
    out.t_end_s = log.t.back();
  }
  std::array<double, 6> lo, hi;
  ChannelExtremes(log, &lo, &hi);
  CheckDeadChannels(log.kind, log.size(), lo, hi, imu_path);
  for (size_t s = 0; s < plan.steps.size(); ++s) {
    const Step& st = plan.steps[s];
    const Segment* seg = segments.Find(st.id);
    if (seg == nullptr) throw InputError(imu_path, 0, "no segment for plan step '" + st.id + "'");
    {
      const auto [b, e] = StepRange(log, seg->t_start, seg->t_end);
      CheckSaturation(log, b, e, lo, hi, st.id, imu_path);
    }
    if (st.is_static()) {
      StaticMeasurement m =
          MeasureStatic(log, seg->t_start, seg->t_end, out.median_dt_s, st.id, imu_path, options, &out.notes);
      m.step = static_cast<int>(s);
      out.statics.push_back(std::move(m));
      continue;
    }
    auto [b, e] = StepRange(log, seg->t_start, seg->t_end);
    b = SkipGapAtStart(log, b, e, out.median_dt_s);
    if (e - b < 2) {
      throw InputError(imu_path, 0, "rotation '" + st.id + "' holds fewer than two usable samples");
    }
    TurnMeasurement t = CollectTurn(log, b, e, st.id, out.median_dt_s, options, imu_path, &out.notes);
    if (log.kind == OutputKind::kRate) t.timing_sigma_rad = TimingSigmaRad(t, out.median_dt_s);
    t.step = static_cast<int>(s);
    t.static_before = static_cast<int>(out.statics.size()) - 1;  // plan order: static, turn, static
    t.static_after = t.static_before + 1;
    out.turns.push_back(std::move(t));
  }
  return out;
}

RunMeasurements ExtractHandheld(const ImuLog& log, const Segments& segments, const std::string& imu_path,
                                const MeasurementOptions& options) {
  RunMeasurements out;
  out.median_dt_s = MedianDt(log);
  out.log_samples = log.size();
  if (log.size() > 0) {
    out.t_begin_s = log.t.front();
    out.t_end_s = log.t.back();
  }
  std::vector<Segment> rows = segments.rows;
  std::sort(rows.begin(), rows.end(), [](const Segment& a, const Segment& b) { return a.t_start < b.t_start; });
  std::array<double, 6> lo, hi;
  ChannelExtremes(log, &lo, &hi);
  CheckDeadChannels(log.kind, log.size(), lo, hi, imu_path);
  for (const Segment& row : rows) {
    const auto [b, e] = StepRange(log, row.t_start, row.t_end);
    CheckSaturation(log, b, e, lo, hi, row.step, imu_path);
    out.statics.push_back(
        MeasureStatic(log, row.t_start, row.t_end, out.median_dt_s, row.step, imu_path, options, &out.notes));
  }
  const double limit = 1.5 * out.median_dt_s;
  for (size_t k = 0; k + 1 < out.statics.size(); ++k) {
    // The motion between two statics: samples over (t_end_k, t_start_k+1].
    auto [b, e] = StepRange(log, out.statics[k].t_end, out.statics[k + 1].t_start);
    bool gap = false;
    for (size_t i = b; i < e; ++i) gap = gap || log.t[i] - log.t[i - 1] > limit;
    if (gap || e <= b) continue;
    TurnMeasurement t = CollectMotion(log, b, e, out.statics[k].id + "-" + out.statics[k + 1].id);
    if (log.kind == OutputKind::kRate) t.timing_sigma_rad = TimingSigmaRad(t, out.median_dt_s);
    t.static_before = static_cast<int>(k);
    t.static_after = static_cast<int>(k + 1);
    out.turns.push_back(std::move(t));
  }
  return out;
}


namespace {

// The element of rank n / 2 of the intervals of a streamed log by radix
// selection on their bit patterns (positive doubles order as their bits):
// four more passes of 16-bit digits, memory independent of n.
double StreamedMedianDt(const SampleStream& stream, size_t n) {
  const size_t rank = n / 2;
  size_t below = 0;  // intervals under the prefix found so far
  uint64_t prefix = 0;
  for (int shift = 48; shift >= 0; shift -= 16) {
    std::vector<size_t> count(1u << 16, 0);
    const uint64_t high_mask = shift == 48 ? 0 : ~uint64_t{0} << (shift + 16);
    bool first = true;
    double t_prev = 0.0;
    stream([&](const ImuBlock& b) {
      for (size_t j = 0; j < b.size; ++j) {
        if (!first) {
          const double dt = b.t[j] - t_prev;
          uint64_t bits;
          std::memcpy(&bits, &dt, sizeof(bits));
          if ((bits & high_mask) == prefix) ++count[(bits >> shift) & 0xFFFF];
        }
        first = false;
        t_prev = b.t[j];
      }
      return true;
    });
    size_t d = 0;
    while (below + count[d] <= rank) below += count[d++];
    prefix |= static_cast<uint64_t>(d) << shift;
  }
  double dt;
  std::memcpy(&dt, &prefix, sizeof(dt));
  return dt;
}

// One plan step as the samples stream past (ExtractMeasurementsStreamed).
struct StreamedStep {
  const Step* step = nullptr;
  const Segment* segment = nullptr;  // null: no row for the step (an error)
  std::optional<SaturationScan> saturation;
  std::optional<StaticReducer> reducer;  // a static step
  ImuLog turn;                           // a rotation's samples, from the one before its first
  size_t seen = 0;                       // samples of the step in this pass
  std::optional<TurnMeasurement> measured_turn;
  std::vector<std::string> turn_notes;
  // The thermometer's slope: a static's over passes 0 and 1, a turn's from its samples.
  TemperatureSlopeSums temperature_slope;
  TemperatureSlope turn_slope;
};

// The previous sample of a stream, kept across blocks.
struct PreviousSample {
  double t = 0.0;
  std::array<double, 6> v{};
  int line = 0;
  double temp_gyro_c = 0.0, temp_acc_c = 0.0;
};

}  // namespace

RunMeasurements ExtractMeasurementsStreamed(const SampleStream& stream, OutputKind kind, const Segments& segments,
                                            const Plan& plan, const std::string& imu_path,
                                            const MeasurementOptions& options) {
  RunMeasurements out;
  // Pass: the span, the median interval, the channels' extremes (from sample 1 on).
  size_t n = 0;
  IntervalMedian median;
  std::array<double, 6> lo{}, hi{};
  // The thermometers' whole-log numbers: pass 0 here, pass 1 with the steps'.
  LogTemperatureReducer temperature;
  bool thermometers = false;
  stream([&](const ImuBlock& b) {
    thermometers = b.temp_gyro_c != nullptr;
    for (size_t j = 0; j < b.size; ++j, ++n) {
      if (thermometers) temperature.Add(0, b.temp_gyro_c[j], b.temp_acc_c != nullptr ? &b.temp_acc_c[j] : nullptr);
      if (n == 0) {
        out.t_begin_s = b.t[j];
      } else {
        median.Add(b.t[j] - out.t_end_s);
        const std::array<double, 6>& v = b.v[j];
        if (n == 1) lo = hi = v;
        for (int c = 0; c < 6; ++c) {
          lo[c] = std::min(lo[c], v[c]);
          hi[c] = std::max(hi[c], v[c]);
        }
      }
      out.t_end_s = b.t[j];
    }
    return true;
  });
  out.log_samples = n;
  if (n >= 2) {
    CheckSegmentsWithinSpan(segments, out.t_begin_s, out.t_end_s, imu_path);
    CheckDeadChannels(kind, n, lo, hi, imu_path);
  }
  if (thermometers) temperature.EndPass(0);
  if (n >= 2) {
    const std::optional<double> m = median.Median();
    out.median_dt_s = m ? *m : StreamedMedianDt(stream, n - 1);
  }

  std::vector<StreamedStep> steps(plan.steps.size());
  std::vector<size_t> by_start;  // the steps with a segment, by t_start
  for (size_t s = 0; s < plan.steps.size(); ++s) {
    StreamedStep& st = steps[s];
    st.step = &plan.steps[s];
    st.segment = segments.Find(st.step->id);
    if (st.segment == nullptr) continue;
    st.saturation.emplace(lo, hi);
    if (st.step->is_static()) {
      st.reducer.emplace(kind, st.segment->t_start, st.segment->t_end, out.median_dt_s, st.step->id, options);
    } else {
      st.turn.kind = kind;
    }
    by_start.push_back(s);
  }
  std::stable_sort(by_start.begin(), by_start.end(),
                   [&](size_t a, size_t b) { return steps[a].segment->t_start < steps[b].segment->t_start; });

  // A pass over the samples: each sample i >= 1 to the steps whose interval
  // (t_start, t_end] holds it.
  auto pass = [&](int k) {
    size_t next = 0, i = 0;
    std::vector<size_t> active;
    PreviousSample prev;
    for (StreamedStep& st : steps) st.seen = 0;
    stream([&](const ImuBlock& b) {
      for (size_t j = 0; j < b.size; ++j, ++i) {
        const double t = b.t[j];
        const std::array<double, 6>& v = b.v[j];
        const double* tg = b.temp_gyro_c != nullptr ? &b.temp_gyro_c[j] : nullptr;
        const double* ta = b.temp_acc_c != nullptr ? &b.temp_acc_c[j] : nullptr;
        if (k == 0 && tg != nullptr) temperature.Add(1, *tg, ta);
        if (i > 0) {
          while (next < by_start.size() && steps[by_start[next]].segment->t_start < t) {
            active.push_back(by_start[next++]);
          }
          for (size_t a = 0; a < active.size();) {
            StreamedStep& st = steps[active[a]];
            if (t > st.segment->t_end) {
              active.erase(active.begin() + static_cast<std::ptrdiff_t>(a));
              continue;
            }
            ++a;
            if (st.reducer) {
              if (st.reducer->NeedsPass(k)) st.reducer->Add(prev.t, t, v, b.line[j], tg, ta);
              if (k <= 1 && tg != nullptr) st.temperature_slope.Add(k, t, *tg);
            }
            if (k == 0) {
              st.saturation->Add(st.seen, v, prev.v, t, b.line[j]);
              if (!st.reducer) {
                ImuLog& log = st.turn;
                const bool thermometers = tg != nullptr;
                if (log.size() == 0) {  // the sample before the first
                  log.t.push_back(prev.t);
                  log.v.push_back(prev.v);
                  log.line.push_back(prev.line);
                  if (thermometers) log.temp_gyro_c.push_back(prev.temp_gyro_c);
                  if (ta != nullptr) log.temp_acc_c.push_back(prev.temp_acc_c);
                }
                log.t.push_back(t);
                log.v.push_back(v);
                log.line.push_back(b.line[j]);
                if (thermometers) log.temp_gyro_c.push_back(*tg);
                if (ta != nullptr) log.temp_acc_c.push_back(*ta);
              }
            }
            ++st.seen;
          }
        }
        prev.t = t;
        prev.v = v;
        prev.line = b.line[j];
        if (tg != nullptr) prev.temp_gyro_c = *tg;
        if (ta != nullptr) prev.temp_acc_c = *ta;
      }
      return true;
    });
  };

  // The statics' sums, the turns' samples, saturation; then what
  // ExtractMeasurements checks, step by step in plan order.
  pass(0);
  if (thermometers) temperature.EndPass(1);
  for (StreamedStep& st : steps) {
    if (st.segment == nullptr) throw InputError(imu_path, 0, "no segment for plan step '" + st.step->id + "'");
    st.saturation->Finish(st.step->id, imu_path);
    if (st.reducer) {
      st.reducer->EndPass(imu_path);
      st.temperature_slope.EndPass(0);
      continue;
    }
    const ImuLog& log = st.turn;
    // The samples [1, size) are the step's, sample 0 the one before.
    size_t b = log.size() == 0 ? 0 : 1;
    const size_t e = log.size();
    b = b < e ? SkipGapAtStart(log, b, e, out.median_dt_s) : b;
    if (e - b < 2) {
      throw InputError(imu_path, 0, "rotation '" + st.step->id + "' holds fewer than two usable samples");
    }
    st.measured_turn = CollectTurn(log, b, e, st.step->id, out.median_dt_s, options, imu_path, &st.turn_notes);
    // (t_start, t_end] of the turn holds the same samples here as in the whole log.
    if (thermometers) st.turn_slope = TemperatureSlopeOf(log, st.measured_turn->t_start, st.measured_turn->t_end);
    st.turn = ImuLog();  // the raw samples are in the measurement now
  }
  // The statics' scatter and noise blocks.
  for (int k = 1; k <= 2; ++k) {
    bool needed = k == 1 && thermometers;  // the statics' temperature slopes
    for (const StreamedStep& st : steps) needed = needed || (st.reducer && st.reducer->NeedsPass(k));
    if (!needed) continue;
    pass(k);
    for (StreamedStep& st : steps) {
      if (st.reducer && st.reducer->NeedsPass(k)) st.reducer->EndPass(imu_path);
    }
  }
  if (thermometers) out.temperature = temperature.Result();
  for (size_t s = 0; s < steps.size(); ++s) {
    StreamedStep& st = steps[s];
    if (st.reducer) {
      if (out.temperature) out.temperature->static_slope.push_back(st.temperature_slope.Result());
      StaticMeasurement m = st.reducer->Finish(&out.notes);
      m.step = static_cast<int>(s);
      out.statics.push_back(std::move(m));
      continue;
    }
    if (out.temperature) out.temperature->turn_slope.push_back(st.turn_slope);
    TurnMeasurement t = std::move(*st.measured_turn);
    if (kind == OutputKind::kRate) t.timing_sigma_rad = TimingSigmaRad(t, out.median_dt_s);
    out.notes.insert(out.notes.end(), st.turn_notes.begin(), st.turn_notes.end());
    t.step = static_cast<int>(s);
    t.static_before = static_cast<int>(out.statics.size()) - 1;  // plan order: static, turn, static
    t.static_after = t.static_before + 1;
    out.turns.push_back(std::move(t));
  }
  return out;
}

}  // namespace simucal
