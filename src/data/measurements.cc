#include "src/data/measurements.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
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

std::string GapText(const ImuLog& log, size_t i, double median_dt, const std::string& where) {
  const double dt = log.t[i] - log.t[i - 1];
  return "time gap of " + Seconds(dt) + " s (median dt " + Seconds(median_dt) + " s, " +
         std::to_string(MissingSamples(dt, median_dt)) + " missing samples) inside " + where + " between t = " +
         Seconds(log.t[i - 1]) + " and " + Seconds(log.t[i]);
}

int LineOf(const ImuLog& log, size_t i) { return log.line.empty() ? 0 : log.line[i]; }

// Saturated samples: a channel flat at its extreme value over the whole
// log for at least five samples of a step while another channel still
// changes (a noise-free log, flat in every channel at rest, is not
// saturated). Throws naming the step, the channel and the time.
void CheckSaturation(const ImuLog& log, size_t b, size_t e, const std::array<double, 6>& lo,
                     const std::array<double, 6>& hi, const std::string& id, const std::string& imu_path) {
  static const char* const kChannel[6] = {"gyro x", "gyro y", "gyro z", "accelerometer x", "accelerometer y",
                                          "accelerometer z"};
  constexpr size_t kMinRun = 5;
  constexpr size_t kNone = static_cast<size_t>(-1);
  // One pass over the step for the six channels (a pass per channel read
  // the samples six times over); the error is the first channel's, in
  // channel order, at its first saturated sample, as channel by channel.
  std::array<size_t, 6> run{}, found;
  std::array<bool, 6> others_move{};
  found.fill(kNone);
  for (size_t i = b; i < e; ++i) {
    const std::array<double, 6>& v = log.v[i];
    for (int c = 0; c < 6; ++c) {
      if (lo[c] == hi[c] || found[c] != kNone) continue;
      const bool flat_at_limit = (v[c] == hi[c] || v[c] == lo[c]) && i > b && v[c] == log.v[i - 1][c];
      if (!flat_at_limit) {
        run[c] = 0;
        others_move[c] = false;
        continue;
      }
      ++run[c];
      for (int o = 0; o < 6; ++o) others_move[c] = others_move[c] || (o != c && v[o] != log.v[i - 1][o]);
      if (run[c] + 1 >= kMinRun && others_move[c]) found[c] = i;
    }
  }
  for (int c = 0; c < 6; ++c) {
    const size_t i = found[c];
    if (i == kNone) continue;
    char buf[96];
    std::snprintf(buf, sizeof(buf), "%.6f", log.t[i]);
    throw InputError(imu_path, log.line.empty() ? 0 : log.line[i],
                     std::string("saturated samples in step '") + id + "': " + kChannel[c] + " flat at " +
                         std::to_string(log.v[i][c]) + " (its limit in this log) up to t = " + buf + " s");
  }
}

// The dt-weighted mean temperature of each triad over some samples.
class TemperatureMean {
 public:
  explicit TemperatureMean(const ImuLog& log) : log_(log) {
    CHECK(!log.HasTemperature() || log.temp_gyro_c.size() == log.size());
    CHECK(log.temp_acc_c.empty() || log.temp_acc_c.size() == log.size());
  }
  void Add(size_t i) {
    if (!log_.HasTemperature()) return;
    const double dt = log_.t[i] - log_.t[i - 1];
    gyro_ += log_.GyroTempC(i) * dt;
    acc_ += log_.AccTempC(i) * dt;
    dt_ += dt;
  }
  void Set(std::optional<double>* gyro_c, std::optional<double>* acc_c) const {
    if (!(dt_ > 0.0)) return;
    *gyro_c = gyro_ / dt_;
    *acc_c = acc_ / dt_;
  }

 private:
  const ImuLog& log_;
  double gyro_ = 0.0, acc_ = 0.0, dt_ = 0.0;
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

// The white-noise densities of static m from the scatter of the means of
// blocks of its used samples (those its mean uses: not the one after a
// gap, none of a knock left out): blocks of kNoiseBlockS, at least
// kMinNoiseBlocks of them; the remainder of samples joins no block. A block
// over a gap is the mean of its samples, of variance N^2 / (their dt sum)
// like any other.
void MeasureNoiseByBlocks(const ImuLog& log, const std::vector<size_t>& used, StaticMeasurement* m) {
  const int samples = static_cast<int>(used.size());
  if (samples < kMinNoiseBlocks) return;
  const int per_block = std::clamp(static_cast<int>(std::lround(kNoiseBlockS / m->mean_dt_s)), 1,
                                   samples / kMinNoiseBlocks);
  const int blocks = samples / per_block;
  std::vector<Vec3<double>> gyro(blocks), acc(blocks);
  std::vector<double> duration(blocks, 0.0);
  Vec3<double> sum_g = Vec3<double>::Zero(), sum_a = Vec3<double>::Zero();
  double total = 0.0;
  for (int k = 0; k < blocks; ++k) {
    Vec3<double> g = Vec3<double>::Zero(), a = Vec3<double>::Zero();
    for (int n = k * per_block; n < (k + 1) * per_block; ++n) {
      const size_t i = used[n];
      Vec3<double> dth, dv;
      log.Increment(i, &dth, &dv);
      g += dth;
      a += dv;
      duration[k] += log.t[i] - log.t[i - 1];
    }
    sum_g += g;
    sum_a += a;
    total += duration[k];
    gyro[k] = g / duration[k];
    acc[k] = a / duration[k];
  }
  // A block mean of white noise of density N over T has variance N^2 / T.
  const Vec3<double> mean_g = sum_g / total, mean_a = sum_a / total;
  Vec3<double> ss_g = Vec3<double>::Zero(), ss_a = Vec3<double>::Zero();
  for (int k = 0; k < blocks; ++k) {
    ss_g += (gyro[k] - mean_g).cwiseAbs2() * duration[k];
    ss_a += (acc[k] - mean_a).cwiseAbs2() * duration[k];
  }
  m->gyro_density_rad_sqrt_s = (ss_g / (blocks - 1)).cwiseSqrt();
  m->acc_density_mps_sqrt_s = (ss_a / (blocks - 1)).cwiseSqrt();
  m->noise_blocks = blocks;
}

}  // namespace

int RunMeasurements::StaticOfStep(int step) const {
  for (size_t i = 0; i < statics.size(); ++i) {
    if (statics[i].step == step) return static_cast<int>(i);
  }
  return -1;
}

double MedianDt(const ImuLog& log) {
  if (log.t.size() < 2) return 0.0;
  const size_t n = log.t.size() - 1;
  // The intervals of a log take few distinct values (its rate, rounding of
  // the printed times, the odd gap): counted in a small open-addressing
  // table, the median is the value whose cumulative count passes n / 2 in
  // sorted order, the same element nth_element finds, in one pass and
  // without an array of n intervals. Too many distinct values: nth_element.
  constexpr size_t kSlots = 512, kMaxDistinct = 256;
  std::array<double, kSlots> value;
  std::array<size_t, kSlots> count{};
  size_t distinct = 0;
  bool few = true;
  for (size_t i = 1; i <= n && few; ++i) {
    const double dt = log.t[i] - log.t[i - 1];
    uint64_t bits;
    std::memcpy(&bits, &dt, sizeof(bits));
    size_t slot = static_cast<size_t>((bits * 0x9E3779B97F4A7C15ull) >> 55);  // 9 bits: kSlots
    while (count[slot] != 0 && value[slot] != dt) slot = (slot + 1) % kSlots;
    if (count[slot] == 0) {
      value[slot] = dt;
      few = ++distinct <= kMaxDistinct;
    }
    ++count[slot];
  }
  if (few) {
    std::vector<std::pair<double, size_t>> sorted;
    for (size_t k = 0; k < kSlots; ++k) {
      if (count[k] != 0) sorted.emplace_back(value[k], count[k]);
    }
    std::sort(sorted.begin(), sorted.end());
    size_t below = 0;  // intervals smaller than sorted[k]
    for (const auto& [dt, c] : sorted) {
      if (below + c > n / 2) return dt;
      below += c;
    }
  }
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
  auto [b, e] = StepRange(log, t_start, t_end);
  b = SkipGapAtStart(log, b, e, median_dt_s);
  const double limit = 1.5 * median_dt_s;
  // Gaps inside: tolerated up to max_static_gap_samples each, the sample
  // after one not used (its interval is not a sample's).
  int gaps = 0, missing = 0;
  double first_gap_t = 0.0;
  for (size_t i = b + 1; i < e; ++i) {
    const double dt = log.t[i] - log.t[i - 1];
    if (!(dt > limit)) continue;
    const int k = MissingSamples(dt, median_dt_s);
    if (k > options.max_static_gap_samples) {
      throw InputError(imu_path, LineOf(log, i),
                       GapText(log, i, median_dt_s, "step '" + id + "'") + ": up to " +
                           std::to_string(options.max_static_gap_samples) +
                           " missing samples are tolerated inside a static (--max_static_gap_samples)");
    }
    if (gaps++ == 0) first_gap_t = log.t[i - 1];
    missing += k;
  }
  // Samples left out: after a gap, or in an excluded interval (a knock).
  auto after_gap = [&](size_t i) { return i > b && log.t[i] - log.t[i - 1] > limit; };
  auto excluded = [&](size_t i) {
    for (const auto& [t0, t1] : options.excluded) {
      if (log.t[i] > t0 && log.t[i - 1] < t1) return true;
    }
    return false;
  };
  const bool all = gaps == 0 && options.excluded.empty();
  auto used = [&](size_t i) { return all || (!after_gap(i) && !excluded(i)); };
  int left_out = 0;
  for (size_t i = b; i < e && !all; ++i) left_out += !after_gap(i) && excluded(i);
  StaticMeasurement m;
  m.id = id;
  m.t_start = t_start;
  m.t_end = t_end;
  Vec3<double> sum_g = Vec3<double>::Zero(), sum_a = Vec3<double>::Zero();
  std::vector<size_t> used_samples;
  TemperatureMean temp(log);
  for (size_t i = b; i < e; ++i) {
    if (!used(i)) continue;
    temp.Add(i);
    Vec3<double> dth, dv;
    log.Increment(i, &dth, &dv);
    sum_g += dth;
    sum_a += dv;
    m.duration_s += log.t[i] - log.t[i - 1];
    ++m.samples;
    used_samples.push_back(i);
  }
  if (m.samples < 2) {
    throw InputError(imu_path, 0,
                     "static '" + id + "' (" + Seconds(t_start) + " to " + Seconds(t_end) +
                         " s) holds fewer than two usable samples");
  }
  temp.Set(&m.temp_gyro_c, &m.temp_acc_c);
  m.gyro_radps = sum_g / m.duration_s;
  m.acc_mps2 = sum_a / m.duration_s;
  m.mean_dt_s = m.duration_s / m.samples;
  // Scatter of single-sample rates (increment / dt) about the mean.
  Vec3<double> ss_g = Vec3<double>::Zero(), ss_a = Vec3<double>::Zero();
  for (size_t i = b; i < e; ++i) {
    if (!used(i)) continue;
    Vec3<double> dth, dv;
    log.Increment(i, &dth, &dv);
    const double dt = log.t[i] - log.t[i - 1];
    ss_g += (dth / dt - m.gyro_radps).cwiseAbs2();
    ss_a += (dv / dt - m.acc_mps2).cwiseAbs2();
  }
  m.gyro_sample_sigma_radps = (ss_g / (m.samples - 1)).cwiseSqrt();
  m.acc_sample_sigma_mps2 = (ss_a / (m.samples - 1)).cwiseSqrt();
  if (notes != nullptr && gaps > 0) {
    notes->push_back("static '" + id + "': " + std::to_string(missing) + " samples missing in " + std::to_string(gaps) +
                     (gaps == 1 ? " gap" : " gaps") + " (the first at t = " + Seconds(first_gap_t) +
                     " s); its mean uses the " + std::to_string(m.samples) + " samples there");
  }
  if (notes != nullptr && left_out > 0) {
    notes->push_back("static '" + id + "': " + std::to_string(left_out) +
                     " samples of a knock left out of its mean (--knock downweight)");
  }
  MeasureNoiseByBlocks(log, used_samples, &m);
  return m;
}

RunMeasurements ExtractMeasurements(const ImuLog& log, const Segments& segments, const Plan& plan,
                                    const std::string& imu_path, const MeasurementOptions& options) {
  RunMeasurements out;
  out.median_dt_s = MedianDt(log);
  if (log.size() > 0) {
    out.t_begin_s = log.t.front();
    out.t_end_s = log.t.back();
  }
  std::array<double, 6> lo, hi;
  ChannelExtremes(log, &lo, &hi);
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
  if (log.size() > 0) {
    out.t_begin_s = log.t.front();
    out.t_end_s = log.t.back();
  }
  std::vector<Segment> rows = segments.rows;
  std::sort(rows.begin(), rows.end(), [](const Segment& a, const Segment& b) { return a.t_start < b.t_start; });
  std::array<double, 6> lo, hi;
  ChannelExtremes(log, &lo, &hi);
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
    t.static_before = static_cast<int>(k);
    t.static_after = static_cast<int>(k + 1);
    out.turns.push_back(std::move(t));
  }
  return out;
}

}  // namespace simucal
