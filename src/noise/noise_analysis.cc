#include "src/noise/noise_analysis.h"

#include <algorithm>
#include <cmath>

#include <glog/logging.h>

#include "src/base/error.h"
#include "src/data/io/file_util.h"
#include "src/data/sensor_units.h"
#include "src/model/earth.h"

namespace simucal {

namespace {

constexpr size_t kHeldIntervals = 64;  // intervals that set the nominal interval

std::string Fixed(double v, int decimals) { return FormatFixed(v, decimals); }
std::string General(double v) { return FormatGeneral(v, 4); }

}  // namespace

const char* NoiseChannelName(int channel) {
  static const char* const kNames[kNoiseChannels] = {"gx", "gy", "gz", "ax", "ay", "az"};
  CHECK(channel >= 0 && channel < kNoiseChannels);
  return kNames[channel];
}

StaticLogNoise::StaticLogNoise(OutputKind kind, const NoiseOptions& options, const std::string& path)
    : options_(options), path_(path), kind_(kind), allan_(options.allan) {
  if (!(options_.from_s < options_.to_s)) {
    throw InputError("the time range is empty: --from_s " + General(options_.from_s) + " is not before --to_s " +
                     General(options_.to_s));
  }
  held_.reserve(kHeldIntervals);
}

bool StaticLogNoise::Add(const ImuBlock& b) {
  for (size_t i = 0; i < b.size; ++i) {
    const double t = b.t[i];
    if (!have_previous_) {
      have_previous_ = true;
      t_previous_ = t;
      continue;
    }
    const double t0 = t_previous_;
    t_previous_ = t;
    if (t > options_.to_s) {
      past_end_ = true;
      return false;
    }
    if (t0 < options_.from_s) continue;
    Use(t0, t, b.line[i], b.v[i]);
  }
  return true;
}

void StaticLogNoise::Use(double t0, double t1, int line, const std::array<double, 6>& v) {
  if (!started_) {
    held_.push_back({t0, t1, line, v});
    if (held_.size() == kHeldIntervals) Start();
    return;
  }
  const double dt = t1 - t0;
  if (dt > 1.5 * nominal_dt_ || dt < 0.5 * nominal_dt_) {
    const std::string where = "the interval (" + Fixed(t0, 6) + ", " + Fixed(t1, 6) + "] s is " +
                              General(dt / nominal_dt_) + " times the sample interval " + General(nominal_dt_) + " s";
    throw InputError(path_, line,
                     std::string(dt > nominal_dt_ ? "a gap: " : "uneven sampling: ") + where +
                         "; the Allan deviation needs evenly spaced samples: give a stretch without it with "
                         "--from_s/--to_s (evenly spaced from t = " + Fixed(used_ > 0 ? t_first_ : t0, 3) + " to " +
                         Fixed(t0, 3) + " s)");
  }
  ChannelValues y;
  std::copy(v.begin(), v.end(), y.begin());
  allan_.Add(y);
  for (int j = 0; j < 3; ++j) dv_sum_[j] += kind_ == OutputKind::kIncrement ? v[3 + j] : v[3 + j] * dt;
  dt_sum_ += dt;
  if (check_) {
    ChannelValues rate = y;
    if (kind_ == OutputKind::kIncrement) {
      for (double& r : rate) r /= dt;
    }
    check_->Add(t0, t1, line, rate);
  }
  if (used_ == 0) t_first_ = t0;
  t_last_ = t1;
  ++used_;
}

void StaticLogNoise::Start() {
  started_ = true;
  std::vector<double> dt;
  for (const Held& h : held_) dt.push_back(h.t1 - h.t0);
  std::nth_element(dt.begin(), dt.begin() + static_cast<std::ptrdiff_t>(dt.size() / 2), dt.end());
  nominal_dt_ = dt[dt.size() / 2];
  if (options_.check_static) check_ = std::make_unique<StaticCheck>(options_.static_check, nominal_dt_, path_);
  std::vector<Held> held;
  held.swap(held_);
  for (const Held& h : held) Use(h.t0, h.t1, h.line, h.v);
}

NoiseResult StaticLogNoise::Finish() {
  if (!started_ && !held_.empty()) Start();
  NoiseResult r;
  r.source = path_;
  r.kind = kind_;
  r.options = options_;
  r.intervals = used_;
  r.t_first = t_first_;
  r.t_last = t_last_;
  const std::string range = std::isfinite(options_.from_s) || std::isfinite(options_.to_s)
                                ? " in --from_s " + General(options_.from_s) + " .. --to_s " + General(options_.to_s)
                                : "";
  if (used_ < 18) {
    throw InputError(path_, 0,
                     "too short: " + std::to_string(used_) + " sample intervals" + range +
                         "; the Allan deviation needs at least 18 (its longest averaging time is a ninth of the log)");
  }
  // At rest the accelerometers measure g: a mean specific force far from it
  // is a log in other units than those given (g read as m/s^2 made every
  // accelerometer noise figure 9.8 times too small, with exit 0).
  const double f = std::sqrt(dv_sum_[0] * dv_sum_[0] + dv_sum_[1] * dv_sum_[1] + dv_sum_[2] * dv_sum_[2]) / dt_sum_;
  if (!ReadsAsGravity(f, kStandardGravityMps2)) {
    throw InputError(path_, 0,
                     "the mean specific force over the log" + range + " is " + General(f) +
                         " m/s^2 in SI, not about g (9.80665): a static log measures 1 g, so the accelerometers "
                         "are in other units than given (g or counts read as m/s^2, or m/s^2 read as g): check "
                         "--acc_unit, or campaign.yaml imu.acc_unit and imu.nominal");
  }
  r.tau0_s = (t_last_ - t_first_) / static_cast<double>(used_);
  if (check_) {
    r.static_windows = check_->Finish();
    r.static_note = check_->TiltNote();
    r.window_s = std::max<double>(2.0, std::round(options_.static_check.window_s / nominal_dt_)) * nominal_dt_;
  }
  const double longest = static_cast<double>(used_) * r.tau0_s * options_.allan.max_tau_fraction;
  if (options_.max_tau_s > 0.0 && options_.max_tau_s > longest * (1.0 + 1e-9)) {
    throw InputError(path_, 0,
                     "too short for an averaging time of " + General(options_.max_tau_s) + " s: the log" + range +
                         " is " + General(r.duration_s()) + " s (" + std::to_string(used_) +
                         " intervals), and an averaging time needs at least " +
                         General(1.0 / options_.allan.max_tau_fraction) + " times its length (" +
                         General(options_.max_tau_s / options_.allan.max_tau_fraction) + " s); the longest here is " +
                         General(longest) + " s");
  }
  std::vector<AllanPoint> points = allan_.Finish();
  if (options_.max_tau_s > 0.0) {
    points.erase(std::remove_if(points.begin(), points.end(),
                                [&](const AllanPoint& p) {
                                  return static_cast<double>(p.m) * r.tau0_s > options_.max_tau_s * (1.0 + 1e-9);
                                }),
                 points.end());
  }
  const double per = kind_ == OutputKind::kIncrement ? 1.0 / (r.tau0_s * r.tau0_s) : 1.0;
  const AllanCovarianceModel model(points, r.tau0_s, options_.fit.correlation_ratio);
  for (int c = 0; c < kNoiseChannels; ++c) {
    ChannelNoise& ch = r.channels[c];
    ch.points = points;
    for (const AllanPoint& p : points) {
      const double m = static_cast<double>(p.m);
      ch.tau_s.push_back(m * r.tau0_s);
      ch.avar.push_back(p.sum_sq[c] * per / (2.0 * m * m * static_cast<double>(p.terms)));
      ch.adev.push_back(std::sqrt(ch.avar.back()));
    }
    // A channel without noise (a constant column) has nothing to fit.
    const bool any = std::any_of(ch.avar.begin(), ch.avar.end(), [](double a) { return a > 0.0; });
    if (any) {
      ch.fit = FitNoiseTerms(model, ch.avar, options_.fit);
    } else {
      ch.fit.edf.assign(points.size(), std::numeric_limits<double>::infinity());
    }
    ch.edf = ch.fit.edf;
    for (size_t i = 0; i < points.size(); ++i) {
      double low, high;
      AdevInterval(ch.avar[i], ch.edf[i], options_.confidence_z, &low, &high);
      ch.adev_low.push_back(low);
      ch.adev_high.push_back(high);
    }
  }
  return r;
}

NoiseResult AnalyzeNoise(const ImuLog& log, const NoiseOptions& options, const std::string& path) {
  StaticLogNoise noise(log.kind, options, path);
  std::vector<int> lines(log.size());
  for (size_t i = 0; i < log.size(); ++i) lines[i] = i < log.line.size() ? log.line[i] : static_cast<int>(i) + 2;
  noise.Add(ImuBlock{log.t.data(), log.v.data(), lines.data(), log.size()});
  return noise.Finish();
}

}  // namespace simucal
