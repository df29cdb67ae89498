#include "src/data/campaign.h"

#include <algorithm>
#include <cmath>

#include <glog/logging.h>

#include "src/base/enum_names.h"
#include "src/base/error.h"
#include "src/base/format.h"

namespace simucal {

const char* OutputKindName(OutputKind kind) {
  static constexpr const char* kNames[] = {"rate", "increment"};  // OutputKind order
  return EnumName(kind, kNames);
}

std::string TooHotForAnImu(double temp_c) {
  if (!(temp_c > kMaxImuTemperatureC)) return "";
  return FormatShortest(temp_c) + " degC is beyond any IMU's operating temperature (" +
         FormatShortest(kMaxImuTemperatureC) + " degC at most): kelvin? temperatures are in degC (subtract 273.15 "
         "from kelvin)";
}

std::string BelowAbsoluteZero(double temp_c) {
  constexpr double kAbsoluteZeroC = -273.15;
  if (temp_c >= kAbsoluteZeroC) return "";
  return FormatShortest(temp_c) + " degC is below absolute zero (-273.15 degC): temperatures are in degC";
}

std::string ImplausibleTemperature(double temp_c) {
  const std::string cold = BelowAbsoluteZero(temp_c);
  return cold.empty() ? TooHotForAnImu(temp_c) : cold;
}

const ImuCsvColumnNames& ImuCsvColumns(OutputKind kind) {
  static constexpr ImuCsvColumnNames kRate = {"t", "gx", "gy", "gz", "ax", "ay", "az"};
  static constexpr ImuCsvColumnNames kIncrement = {"t", "dthx", "dthy", "dthz", "dvx", "dvy", "dvz"};
  return kind == OutputKind::kRate ? kRate : kIncrement;
}

// deg/sqrt(h) -> rad/sqrt(s): deg -> rad, sqrt(3600 s) = 60 sqrt(s).
double NoiseSpec::arw_rad_sqrt_s() const { return arw_deg_sqrt_h * kDegToRad / 60.0; }

// m/s/sqrt(h) -> m/s/sqrt(s).
double NoiseSpec::vrw_mps_sqrt_s() const { return vrw_mps_sqrt_h / 60.0; }

double BiasInstabilitySpec::acc_mps2() const { return acc_ug * 1e-6 * kStandardGravityMps2; }
double BiasInstabilitySpec::gyro_radps() const { return gyro_deg_h * kDegToRad / 3600.0; }

double ExpectedMagnitudes::ForParam(int i) const {
  const ParamInfo& info = ParamTable().at(i);
  const bool acc = info.sensor == Sensor::kAcc;
  switch (info.field) {
    case Field::kBias:
      return acc ? acc_bias_mps2 : gyro_bias_radps;
    case Field::kScale:
      return acc ? acc_scale : gyro_scale;
    case Field::kMisalign:
      break;
  }
  return acc ? acc_misalign_rad : gyro_misalign_rad;
}

Site CampaignConfig::MakeSite() const {
  Site site;
  site.latitude_rad = latitude_deg.value_or(0.0) * kDegToRad;
  site.height_m = height_m;
  site.gravity_mps2 = gravity_mps2 ? *gravity_mps2 : NormalGravity(site.latitude_rad, height_m);
  return site;
}

void ImuLog::Increment(size_t i, Vec3<double>* dtheta, Vec3<double>* dv) const {
  CHECK(i > 0 && i < t.size()) << "sample " << i << " of " << t.size() << " has no interval";
  SampleIncrement(kind, t[i] - t[i - 1], v[i], dtheta, dv);
}

std::string Segment::TimeRange() const { return FormatShortest(t_start) + " .. " + FormatShortest(t_end); }

void CheckSegmentsWithinSpan(const Segments& segments, double first_t_s, double last_t_s,
                             const std::string& imu_path) {
  const auto inside = [&](const Segment& s) { return s.t_end > first_t_s && s.t_start < last_t_s; };
  const bool any_inside = std::any_of(segments.rows.begin(), segments.rows.end(), inside);
  const std::string span = imu_path + " (" + FormatShortest(first_t_s) + " .. " + FormatShortest(last_t_s) + " s)";
  for (const Segment& s : segments.rows) {
    if (inside(s)) continue;
    const std::string step = "step '" + s.step + "' (" + s.TimeRange() + " s) lies ";
    if (!any_inside) {
      throw InputError(segments.path, s.line,
                       step + "outside the time span of " + span +
                           ", as every step does: the two files keep time on different bases (times from the "
                           "log's start against absolute times?); segments.csv must use the times of imu.csv's "
                           "column t");
    }
    throw InputError(segments.path, s.line,
                     step + (s.t_start >= last_t_s ? "after the end of " : "before the start of ") + span +
                         ", where other steps lie within it: the log was " +
                         (s.t_start >= last_t_s ? "cut short (the recording stopped early, or the file was truncated)"
                                                : "started late") +
                         ", or this row's times are wrong");
  }
}

const Segment* Segments::Find(const std::string& step) const {
  for (const Segment& row : rows) {
    if (row.step == step) return &row;
  }
  return nullptr;
}

}  // namespace simucal
