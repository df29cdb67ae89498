#include "src/data/sensor_units.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include <glog/logging.h>

#include "src/base/error.h"
#include "src/base/statistics.h"
#include "src/model/extended_model.h"
#include "src/model/sensor_model.h"

namespace simucal {

namespace {

// SI per raw unit of a non-count unit.
double UnitFactor(const std::string& unit) {
  if (unit == "deg/s") return kDegToRad;
  if (unit == "deg/h") return kDegToRad / 3600.0;
  if (unit == "g") return kStandardGravityMps2;
  return 1.0;  // rad/s, m/s^2 (counts are handled with nominal)
}

std::string Fixed(double x, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, x);
  return buf;
}

// The hint for a specific force at rest of norm_si (SI as read) that is
// not g: g units read as m/s^2 give about 1, raw counts hundreds or more.
std::string AccUnitHint(double norm_si) {
  if (std::abs(norm_si - 1.0) < 0.3) return "the accelerometers look like g units: set imu.acc_unit: g in campaign.yaml";
  if (norm_si > 100.0) return "the accelerometers look like raw counts: set imu.acc_unit: counts and imu.nominal";
  return "check imu.acc_unit, imu.nominal and site.gravity_mps2";
}

// The hint for gyros that integrate to `ratio` times the programmed turns,
// where the samples may hold up to `allowance` times those turns in SI
// (1 for a turn alone; a whole log adds the free moves between set-ups):
// degrees read as radians give 180/pi times that, radians read as degrees
// pi/180 times it, raw counts hundreds or more.
std::string GyroUnitHint(double ratio, double allowance = 1.0) {
  const double deg = 180.0 / kPi;
  if (ratio > 0.75 * deg && ratio < 1.25 * deg * allowance) {
    return "the gyros look like degrees: set imu.gyro_unit: deg/s (deg for increments)";
  }
  if (ratio > 0.75 / deg && ratio < 1.25 * allowance / deg) {
    return "the gyros look like radians: set imu.gyro_unit: rad/s (rad for increments)";
  }
  if (ratio > std::max(100.0, 1.25 * deg * allowance)) {
    return "the gyros look like raw counts: set imu.gyro_unit: counts and imu.nominal";
  }
  return "check imu.gyro_unit and imu.nominal";
}

// No gyro rests at 0.2 rad/s (11 deg/s): a consumer MEMS gyro's bias
// before calibration is a few deg/s at most.
constexpr double kNoGyroRestsAtRadps = 0.2;

// Whether the gyro and accelerometer columns hold the same raw numbers
// (read back through units) in every mean, to rounding.
bool SameRawColumns(const std::vector<Vec3<double>>& gyro_radps, const std::vector<Vec3<double>>& acc_mps2,
                    const SensorUnits& units) {
  const SiConversion si(units, OutputKind::kRate);
  double largest = 0.0, differ = 0.0;
  for (size_t k = 0; k < gyro_radps.size(); ++k) {
    std::array<double, 6> v = {gyro_radps[k][0], gyro_radps[k][1], gyro_radps[k][2],
                               acc_mps2[k][0],   acc_mps2[k][1],   acc_mps2[k][2]};
    si.Unapply(1.0, &v);
    for (int j = 0; j < 3; ++j) {
      largest = std::max({largest, std::abs(v[j]), std::abs(v[3 + j])});
      differ = std::max(differ, std::abs(v[j] - v[3 + j]));
    }
  }
  return largest > 0.0 && differ <= 1e-9 * largest;
}

// The median specific force the gyro columns would give as accelerometers:
// each mean rate back to the raw columns (units), then read through the
// accelerometers' conversion.
double GyroColumnsAsAccelerometers(const std::vector<Vec3<double>>& gyro_radps, const SensorUnits& units) {
  const SiConversion si(units, OutputKind::kRate);  // means are rates
  std::vector<double> buf;
  for (const Vec3<double>& w : gyro_radps) {
    std::array<double, 6> v = {w[0], w[1], w[2], 0.0, 0.0, 0.0};
    si.Unapply(1.0, &v);
    std::array<double, 6> as_acc = {0.0, 0.0, 0.0, v[0], v[1], v[2]};
    si.Apply(1.0, &as_acc);
    buf.push_back(Vec3<double>(as_acc[3], as_acc[4], as_acc[5]).norm());
  }
  return Median(buf);
}

// Refuses gyro columns that hold accelerometer data (swapped, or one
// sensor's data given twice), from means over stretches that rest most of
// the time (1 s windows of the log, or the statics): `over` says which.
void CheckSensorsNotSwapped(const std::vector<Vec3<double>>& gyro_radps, const std::vector<Vec3<double>>& acc_mps2,
                            const SensorUnits& units, double g, const std::string& over,
                            const std::string& imu_path) {
  if (gyro_radps.empty()) return;
  if (SameRawColumns(gyro_radps, acc_mps2, units)) {
    throw InputError(imu_path, 0,
                     "the gyro and accelerometer columns hold the same numbers (" + over +
                         ", read back through imu.gyro_unit, imu.acc_unit and imu.nominal): one sensor's data given "
                         "for both (the same file for import-imutk's --acc and --gyro, or columns copied)");
  }
  std::vector<double> buf;
  for (const Vec3<double>& w : gyro_radps) buf.push_back(w.norm());
  const double rest_radps = Median(buf);
  buf.clear();
  for (const Vec3<double>& a : acc_mps2) buf.push_back(a.norm());
  const double f = Median(buf);
  const double gyro_as_acc = GyroColumnsAsAccelerometers(gyro_radps, units);
  if (rest_radps <= kNoGyroRestsAtRadps || !ReadsAsGravity(gyro_as_acc, g)) return;
  const std::string gyros = "the gyro columns rest at " + Fixed(rest_radps, 3) +
                            " rad/s in SI, a level no gyro has, and read as accelerometers (back to raw, through "
                            "imu.acc_unit and imu.nominal) give " + Fixed(gyro_as_acc, 4) + " m/s^2 (median of " +
                            over + "), about g = " + Fixed(g, 4) + ": ";
  throw InputError(imu_path, 0,
                   ReadsAsGravity(f, g)
                       ? gyros + "they hold accelerometer data, as the accelerometer columns do (another "
                                 "accelerometer's file given for import-imutk's --gyro, or columns copied)"
                       : gyros + "the accelerometer columns (" + Fixed(f, 4) +
                             " m/s^2) do not: the accelerometer and gyro data look swapped (import-imutk's "
                             "--acc and --gyro files, or imu.csv's columns)");
}

}  // namespace

const std::vector<UnitName>& GyroUnitNames() {
  static const std::vector<UnitName> names = {
      {"rad/s", "rad"}, {"deg/s", "deg"}, {"deg/h", nullptr}, {"counts", "counts*s"}};
  return names;
}

const std::vector<UnitName>& AccUnitNames() {
  static const std::vector<UnitName> names = {{"m/s^2", "m/s"}, {"g", "g*s"}, {"counts", "counts*s"}};
  return names;
}

SiConversion::SiConversion(const SensorUnits& units, OutputKind kind)
    : increment_(kind == OutputKind::kIncrement),
      gyro_counts_(units.gyro_unit == "counts"),
      acc_counts_(units.acc_unit == "counts"),
      gyro_factor_(UnitFactor(units.gyro_unit)),
      acc_factor_(UnitFactor(units.acc_unit)),
      nominal_(units.nominal.value_or(NominalConversion{})) {
  identity_ = !gyro_counts_ && !acc_counts_ && gyro_factor_ == 1.0 && acc_factor_ == 1.0;
}

// Both directions in one place, so that each equation is written once:
// raw = si scale + offset per <-> si = (raw - offset per) / scale, or a factor.
void SiConversion::Convert(bool to_si, double dt_s, std::array<double, 6>* v) const {
  const double per = increment_ ? dt_s : 1.0;
  auto convert = [to_si](double x, bool counts, double factor, double offset, double scale) {
    if (!counts) return to_si ? x * factor : x / factor;
    return to_si ? (x - offset) / scale : x * scale + offset;
  };
  for (int j = 0; j < 3; ++j) {
    (*v)[j] = convert((*v)[j], gyro_counts_, gyro_factor_, nominal_.gyro_offset[j] * per, nominal_.gyro_scale[j]);
    (*v)[3 + j] = convert((*v)[3 + j], acc_counts_, acc_factor_, nominal_.acc_offset[j] * per, nominal_.acc_scale[j]);
  }
}

namespace {

void ConvertLog(const SensorUnits& units, bool to_si, ImuLog* log) {
  const SiConversion si(units, log->kind);
  if (si.identity()) return;
  for (size_t i = 0; i < log->size(); ++i) {
    // The first sample has no interval; its dt only matters for increments.
    const double dt = i > 0 ? log->t[i] - log->t[i - 1] : (log->size() > 1 ? log->t[1] - log->t[0] : 0.0);
    to_si ? si.Apply(dt, &log->v[i]) : si.Unapply(dt, &log->v[i]);
  }
}

}  // namespace

void ConvertLogToSi(const SensorUnits& units, ImuLog* log) { ConvertLog(units, true, log); }
void ConvertLogFromSi(const SensorUnits& units, ImuLog* log) { ConvertLog(units, false, log); }

AffineConversion AffineOf(const SensorUnits& units) {
  AffineConversion a;
  const NominalConversion nominal = units.nominal.value_or(NominalConversion{});
  const bool gyro_counts = units.gyro_unit == "counts", acc_counts = units.acc_unit == "counts";
  a.gyro_offset = gyro_counts ? nominal.gyro_offset : std::array<double, 3>{0, 0, 0};
  a.acc_offset = acc_counts ? nominal.acc_offset : std::array<double, 3>{0, 0, 0};
  a.gyro_scale = nominal.gyro_scale;
  a.acc_scale = nominal.acc_scale;
  if (!gyro_counts) a.gyro_scale.fill(1.0 / UnitFactor(units.gyro_unit));
  if (!acc_counts) a.acc_scale.fill(1.0 / UnitFactor(units.acc_unit));
  return a;
}

void CheckPlausibleUnits(const RunMeasurements& m, const Plan* plan, const Site& site,
                         const std::string& imu_path, const SensorUnits& units) {
  const double g = site.gravity_mps2;
  std::vector<Vec3<double>> gyro_means, acc_means;
  for (const StaticMeasurement& s : m.statics) {
    gyro_means.push_back(s.gyro_radps);
    acc_means.push_back(s.acc_mps2);
  }
  CheckSensorsNotSwapped(gyro_means, acc_means, units, g, "the statics' means", imu_path);
  for (const StaticMeasurement& s : m.statics) {
    if (ReadsAsGravity(s.acc_mps2.norm(), g)) continue;
    const std::string hint = AccUnitHint(s.acc_mps2.norm());
    throw InputError(imu_path, 0,
                     "static '" + s.id + "' (t " + Fixed(s.t_start, 3) + " to " + Fixed(s.t_end, 3) +
                         " s) measures a specific force of " + Fixed(s.acc_mps2.norm(), 4) +
                         " in SI, not g = " + Fixed(g, 4) + " m/s^2: " + hint);
  }
  if (plan == nullptr) return;
  for (const TurnMeasurement& t : m.turns) {
    const Step& st = plan->steps[t.step];
    // The turn is about one axis: the summed increment lengths are its
    // angle (plus Earth rate and sensor errors, far below the bounds).
    double summed = 0.0;
    for (const Vec3<double>& d : t.dtheta) summed += d.norm();
    const double programmed = std::abs(st.angle_rad);
    const double ratio = summed / programmed;
    if (ratio > 0.8 && ratio < 1.25) continue;
    const std::string hint = GyroUnitHint(ratio);
    throw InputError(imu_path, 0,
                     "rotation '" + t.id + "' integrates to " + Fixed(summed / kDegToRad, 2) +
                         " deg of motion, the plan turns " + Fixed(programmed / kDegToRad, 2) + " deg: " + hint);
  }
}

namespace {

// What a whole log in SI shows of its units, from means over windows of
// about 1 s (none across a gap): the median specific force (at rest or in
// a slow turn, |f| = g either way), the motion the gyros integrate beyond
// their rest level (per axis the median rate: bias and Earth rate, or a
// raw offset), and the 99th percentile of the windows' turn rates (so a
// glitch does not count). valid false: too few samples.
struct LogMotion {
  bool valid = false;
  double specific_force_mps2 = 0.0;
  double motion_rad = 0.0;
  double fast_radps = 0.0;
  std::vector<Vec3<double>> gyro_radps;  // each window's mean rate
  std::vector<Vec3<double>> acc_mps2;    // each window's mean specific force
};

LogMotion MeasureLogMotion(const ImuLog& log) {
  LogMotion out;
  if (log.size() < 3) return out;
  std::vector<double> dts;
  dts.reserve(log.size() - 1);
  for (size_t i = 1; i < log.size(); ++i) dts.push_back(log.t[i] - log.t[i - 1]);
  const double gap_s = 1.5 * Median(dts);
  struct Window {
    Vec3<double> dtheta = Vec3<double>::Zero(), dv = Vec3<double>::Zero();
    double dt_s = 0.0;
  };
  std::vector<Window> windows(1);
  for (size_t i = 1; i < log.size(); ++i) {
    if (log.t[i] - log.t[i - 1] > gap_s) {
      if (windows.back().dt_s > 0.0) windows.emplace_back();
      continue;
    }
    Vec3<double> dtheta, dv;
    log.Increment(i, &dtheta, &dv);
    Window& w = windows.back();
    w.dtheta += dtheta;
    w.dv += dv;
    w.dt_s += log.t[i] - log.t[i - 1];
    if (w.dt_s >= 1.0) windows.emplace_back();
  }
  if (windows.back().dt_s <= 0.0) windows.pop_back();
  if (windows.empty()) return out;
  out.valid = true;
  for (const Window& w : windows) {
    out.gyro_radps.push_back(w.dtheta / w.dt_s);
    out.acc_mps2.push_back(w.dv / w.dt_s);
  }
  std::vector<double> buf;
  for (const Vec3<double>& f : out.acc_mps2) buf.push_back(f.norm());
  out.specific_force_mps2 = Median(buf);
  Vec3<double> level;
  for (int axis = 0; axis < 3; ++axis) {
    buf.clear();
    for (const Vec3<double>& w : out.gyro_radps) buf.push_back(w[axis]);
    level[axis] = Median(buf);
  }
  buf.clear();
  for (const Window& w : windows) {
    const Vec3<double> turned = w.dtheta - level * w.dt_s;
    out.motion_rad += turned.norm();
    buf.push_back(turned.norm() / w.dt_s);
  }
  out.fast_radps = Quantile(&buf, 0.99);
  return out;
}

// 35 rad/s (2000 deg/s) is the widest range of common gyros.
constexpr double kWidestGyroRangeRadps = 35.0;
}  // namespace

void CheckPlausibleLogUnits(const ImuLog& log, const Plan* plan, const Site& site, const std::string& imu_path,
                            const SensorUnits& units) {
  const LogMotion m = MeasureLogMotion(log);
  if (!m.valid) return;
  const double f = m.specific_force_mps2;
  const double g = site.gravity_mps2;
  CheckSensorsNotSwapped(m.gyro_radps, m.acc_mps2, units, g, "1 s means", imu_path);
  if (!ReadsAsGravity(f, g)) {
    throw InputError(imu_path, 0,
                     "the specific force over the log (median of 1 s means) is " + Fixed(f, 4) +
                         " in SI, not g = " + Fixed(g, 4) + " m/s^2: " + AccUnitHint(f));
  }
  // With a plan that turns, against its turns first (the hint is sharper).
  double programmed_rad = 0.0;
  if (plan != nullptr) {
    for (int k : plan->RotationIndices()) programmed_rad += std::abs(plan->steps[k].angle_rad);
  }
  // In SI the log holds the programmed turns and the free moves between
  // set-ups, 1 to 5 times the turns; beyond 20 times, or below a twentieth,
  // the unit is wrong.
  const double ratio = programmed_rad > 0.0 ? m.motion_rad / programmed_rad : 0.0;
  if (programmed_rad > 0.0 && (ratio > 20.0 || ratio < 0.05)) {
    throw InputError(imu_path, 0,
                     "the gyros integrate to " + Fixed(m.motion_rad / kDegToRad, 0) +
                         " deg of motion over the log, " + Fixed(ratio, 3) + " times the " +
                         Fixed(programmed_rad / kDegToRad, 0) + " deg the plan turns: " +
                         GyroUnitHint(ratio, 5.0));
  }
  if (m.fast_radps > kWidestGyroRangeRadps) {
    throw InputError(imu_path, 0,
                     "the gyros turn at " + Fixed(m.fast_radps, 1) +
                         " rad/s in SI (99th percentile of 1 s means), beyond the 35 rad/s (2000 deg/s) of any "
                         "gyro's range: check imu.gyro_unit (degrees? raw counts?) and imu.nominal");
  }
}

void CheckAppliedUnits(const ImuLog& si_log, const SensorUnits& units, const std::string& calibration_path) {
  const LogMotion m = MeasureLogMotion(si_log);
  if (!m.valid) return;
  const double f = m.specific_force_mps2;
  const bool force_ok = ReadsAsGravity(f, kStandardGravityMps2);
  if (force_ok && m.fast_radps <= kWidestGyroRangeRadps) return;
  const std::string read = "read in the units " + calibration_path + " was made against (gyro " + units.gyro_unit +
                           ", acc " + units.acc_unit + (units.nominal ? " through its nominal conversion" : "") + ")";
  const std::string what =
      force_ok ? "turn at " + Fixed(m.fast_radps, 1) + " rad/s (99th percentile of 1 s means), beyond the 35 rad/s "
                 "(2000 deg/s) of any gyro's range"
               : "hold a specific force of " + Fixed(f, 4) + " m/s^2 (median of 1 s means), not about g";
  throw InputError(calibration_path, 0,
                   "the samples to correct, " + read + ", " + what +
                       ": they are in other units than the calibration's campaign (samples already in SI: in_units "
                       "si), or the calibration is another unit's; nothing was corrected");
}

namespace {

// Every sample corrected with the parameters params_of(i) gives for it.
template <typename ParamsOf>
void CorrectSamples(OutputKind kind, ImuLog* log, const ParamsOf& params_of) {
  const bool increment = kind == OutputKind::kIncrement;
  for (size_t i = 0; i < log->size(); ++i) {
    const double dt = i > 0 ? log->t[i] - log->t[i - 1] : log->t[1] - log->t[0];
    const Params& calibration = params_of(i);
    std::array<double, 6>& v = log->v[i];
    Vec3<double> g(v[0], v[1], v[2]), a(v[3], v[4], v[5]);
    g = increment ? CorrectIncrement(calibration.gyro, g, dt) : Correct(calibration.gyro, g);
    a = increment ? CorrectIncrement(calibration.acc, a, dt) : Correct(calibration.acc, a);
    v = {g[0], g[1], g[2], a[0], a[1], a[2]};
  }
}

}  // namespace

void CorrectLog(const Params& calibration, OutputKind kind, ImuLog* log) {
  CorrectSamples(kind, log, [&](size_t) -> const Params& { return calibration; });
}

void CorrectLogThermal(const ThermalParams& calibration, OutputKind kind, ImuLog* log) {
  CHECK(log->HasTemperature() && log->temp_gyro_c.size() == log->size());
  Params at;
  CorrectSamples(kind, log, [&](size_t i) -> const Params& {
    at.gyro = calibration.At(log->GyroTempC(i)).gyro;
    at.acc = calibration.At(log->AccTempC(i)).acc;
    return at;
  });
}

void CorrectLog(const Params& calibration, const Extended& extended, OutputKind kind, ImuLog* log,
                const std::string& calibration_path) {
  if (!extended.Any()) {
    CorrectLog(calibration, kind, log);
    return;
  }
  const int n = static_cast<int>(log->size());
  if (n < 2) return;
  const bool increment = kind == OutputKind::kIncrement;
  auto dt_of = [&](int i) { return i > 0 ? log->t[i] - log->t[i - 1] : log->t[1] - log->t[0]; };
  // A corrected sample depends on the samples within a few rows of it, and
  // of the rows the time offset spans: chunks overlap by that margin.
  double min_dt = dt_of(0);
  for (int i = 1; i < n; ++i) min_dt = std::min(min_dt, dt_of(i));
  const int margin = 8 + static_cast<int>(std::ceil(std::abs(extended.time_offset_s) / min_dt));
  constexpr int kChunk = 1 << 16;
  std::vector<double> dt;
  std::vector<Vec3<double>> dtheta, dv, c, d;
  // A chunk's corrected samples wait until the next chunk has read its
  // margin, which reaches back into them, from the raw log.
  std::vector<std::array<double, 6>> pending;
  int pending_from = 0;
  auto flush = [&] {
    std::copy(pending.begin(), pending.end(), log->v.begin() + pending_from);
    pending.clear();
  };
  for (int k0 = 0; k0 < n; k0 += kChunk) {
    const int k1 = std::min(n, k0 + kChunk);
    const int lo = std::max(0, k0 - margin), hi = std::min(n, k1 + margin);
    const int m = hi - lo;
    dt.resize(m);
    dtheta.resize(m);
    dv.resize(m);
    c.resize(m);
    d.resize(m);
    for (int i = 0; i < m; ++i) {
      const std::array<double, 6>& v = log->v[lo + i];
      dt[i] = dt_of(lo + i);
      const double per = increment ? 1.0 : dt[i];
      dtheta[i] = Vec3<double>(v[0], v[1], v[2]) * per;
      dv[i] = Vec3<double>(v[3], v[4], v[5]) * per;
    }
    flush();
    CorrectStretch(calibration, extended, m, dt.data(), dtheta.data(), dv.data(), c.data(), d.data());
    pending_from = k0;
    for (int k = k0; k < k1; ++k) {
      const int i = k - lo;
      const double per = increment ? 1.0 : dt[i];
      const Vec3<double> g = c[i] / per, a = d[i] / per;
      if (!g.allFinite() || !a.allFinite()) {
        throw InputError(calibration_path, 0,
                         "its extended model has no inverse at the sample of line " +
                             std::to_string(log->line.empty() ? k + 2 : log->line[k]) +
                             " (a second-order scale acc_k2 beyond any unit?)");
      }
      pending.push_back({g[0], g[1], g[2], a[0], a[1], a[2]});
    }
  }
  flush();
}

void ApplyCalibration(const Params& calibration, const SensorUnits& units, bool to_input_units, ImuLog* log,
                      const Extended& extended, const std::string& calibration_path) {
  CHECK_GE(log->size(), 2u) << "a log to correct needs 2 samples or more";
  ConvertLogToSi(units, log);
  CheckAppliedUnits(*log, units, calibration_path);
  CorrectLog(calibration, extended, log->kind, log, calibration_path);
  if (to_input_units) ConvertLogFromSi(units, log);
}

void ApplyThermalCalibration(const ThermalParams& calibration, const SensorUnits& units, bool to_input_units,
                             ImuLog* log, const std::string& calibration_path) {
  CHECK_GE(log->size(), 2u) << "a log to correct needs 2 samples or more";
  // The rate term needs each sample's temperature rate, which a noisy
  // thermometer gives only over a window the calibration did not fix:
  // refused rather than dropped (the gyro biases would be corrected for
  // temperature but not for its rate, silently).
  if (calibration.gyro_bias_tdot != Vec3<double>::Zero()) {
    throw InputError(
        calibration_path, 0,
        "the thermal calibration holds the rate term gyro_bias_x_tdot .. z_tdot (calibrate --thermal_tdot), which "
        "apply does not take yet (it needs each sample's temperature rate); applied without it the gyro biases "
        "would miss their rate term: calibrate without --thermal_tdot to apply the polynomials alone");
  }
  ConvertLogToSi(units, log);
  CheckAppliedUnits(*log, units, calibration_path);
  CorrectLogThermal(calibration, log->kind, log);
  if (to_input_units) ConvertLogFromSi(units, log);
}

}  // namespace simucal
