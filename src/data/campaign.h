// A calibration campaign in memory (contract.md "A campaign on disk").
// The readers and writers are in src/io/; they fill these types and throw
// InputError (file, line, problem) on bad input.
#pragma once

#include <array>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "src/base/huge_page_allocator.h"
#include "src/model/earth.h"
#include "src/model/extended_params.h"
#include "src/model/params.h"
#include "src/model/thermal.h"
#include "src/plan/plan.h"

namespace simucal {

enum class OutputKind { kRate, kIncrement };
const char* OutputKindName(OutputKind kind);

// imu.csv's seven columns for each output kind: t, then gx gy gz ax ay az
// (rate) or dthx dthy dthz dvx dvy dvz (increment); entry 1 + c names
// channel c of ImuLog::v.
using ImuCsvColumnNames = std::array<const char*, 7>;
const ImuCsvColumnNames& ImuCsvColumns(OutputKind kind);

// Sensor white noise, in the contract's units.
struct NoiseSpec {
  double arw_deg_sqrt_h = 0.0;  // gyro angle random walk
  double vrw_mps_sqrt_h = 0.0;  // accelerometer velocity random walk

  // SI: rad/sqrt(s) and m/s/sqrt(s); a white rate noise sampled at dt has
  // sigma = arw_si / sqrt(dt), an increment sigma = arw_si * sqrt(dt).
  double arw_rad_sqrt_s() const;
  double vrw_mps_sqrt_s() const;
};

// 1-sigma magnitudes of the parameters (campaign.yaml imu.expected), SI.
struct ExpectedMagnitudes {
  double acc_bias_mps2 = 0.0;
  double acc_scale = 0.0;
  double acc_misalign_rad = 0.0;
  double gyro_bias_radps = 0.0;
  double gyro_scale = 0.0;
  double gyro_misalign_rad = 0.0;

  // The magnitude that applies to parameter i of ParamTable().
  double ForParam(int i) const;
};

// Nominal conversions of raw sensor units: si = (raw - offset) / scale.
struct NominalConversion {
  std::array<double, 3> gyro_offset{{0, 0, 0}};
  std::array<double, 3> gyro_scale{{1, 1, 1}};
  std::array<double, 3> acc_offset{{0, 0, 0}};
  std::array<double, 3> acc_scale{{1, 1, 1}};

  bool operator==(const NominalConversion& o) const {
    return gyro_offset == o.gyro_offset && gyro_scale == o.gyro_scale && acc_offset == o.acc_offset &&
           acc_scale == o.acc_scale;
  }
};

// The units of a log's sample columns (campaign.yaml imu.output,
// gyro_unit, acc_unit, nominal; REPORT.json "units"). Units in their rate
// spelling: rad/s, deg/s, deg/h, counts; m/s^2, g, counts.
struct SensorUnits {
  OutputKind output = OutputKind::kRate;
  std::string gyro_unit = "rad/s";
  std::string acc_unit = "m/s^2";
  std::optional<NominalConversion> nominal;  // for counts

  // rad/s (rad) and m/s^2 (m/s): nothing to convert.
  bool IsSi() const { return gyro_unit == "rad/s" && acc_unit == "m/s^2"; }
  bool operator==(const SensorUnits& o) const {
    return output == o.output && gyro_unit == o.gyro_unit && acc_unit == o.acc_unit && nominal == o.nominal;
  }
};

// First-order Gauss-Markov bias instability (contract.md "Extensions",
// campaign.yaml imu.bias_instability, unit.yaml bias_instability), in the
// files' units: stationary 1-sigma (0: none) and correlation time.
struct BiasInstabilitySpec {
  double acc_ug = 0.0;
  double gyro_deg_h = 0.0;
  double tau_s = 300.0;

  double acc_mps2() const;
  double gyro_radps() const;
};

// Defined in src/data/grade.h (which needs the types above); declared here
// so that campaign.yaml's imu.grade can be held without a cycle.
enum class UnitGrade;

struct CampaignConfig {
  // site:
  std::optional<double> latitude_deg;  // required for a turntable campaign
  double height_m = 0.0;
  std::optional<double> gravity_mps2;  // default: WGS-84 normal gravity
  // imu:
  OutputKind output = OutputKind::kRate;
  double turntable_accuracy_deg = 2.0;  // positive
  // Extensions (contract.md): a prior on each turn angle, the sandwich covariance.
  std::optional<double> turn_angle_accuracy_deg;  // 1-sigma of each programmed turn angle, positive
  std::optional<BiasInstabilitySpec> bias_instability;
  std::optional<NoiseSpec> noise;
  // imu.noise_json: a NOISE.json of simucal noise, as written (relative to
  // the campaign folder unless absolute); it gives noise and bias_instability once resolved
  // (ResolveNoiseJson, src/noise/noise_json.h), which then sets
  // noise_source to say so.
  std::string noise_json;
  std::string noise_source;  // empty: campaign.yaml imu.noise (or none)
  bool bias_instability_from_noise_json = false;
  std::optional<ExpectedMagnitudes> expected;
  // imu.grade (nav, mems, consumer): the unit's grade for the default
  // expected magnitudes and the plausibility limits; absent: inferred from
  // the white noise (InferGrade).
  std::optional<UnitGrade> grade;
  std::string gyro_unit = "rad/s";
  std::string acc_unit = "m/s^2";
  std::optional<NominalConversion> nominal;
  std::vector<std::string> runs;
  // runs entries written as maps {name, temperature_c} (extension): the
  // run's temperature when its log has no temperature column, degC.
  std::map<std::string, double> run_temperature_c;
  // Free-form provenance written by the simulator (simulation: key).
  std::map<std::string, std::string> simulation;

  // The site as the model uses it (g given, or normal gravity). Without
  // latitude_deg (a handheld session giving gravity_mps2) its latitude is 0
  // and means nothing: Earth rate must then be left out (HasLatitude).
  Site MakeSite() const;
  bool HasLatitude() const { return latitude_deg.has_value(); }
  SensorUnits Units() const { return {output, gyro_unit, acc_unit, nominal}; }
};

// One run's samples as read from imu.csv. Column order gx gy gz ax ay az
// (rate: rad/s, m/s^2) or dthx dthy dthz dvx dvy dvz (increment: rad, m/s).
// Sample i > 0 stands for the interval (t[i-1], t[i]]; sample 0 is unused.
// The storage of a log's samples: on huge pages when large (a page fault
// per 2 MiB instead of per 4 KiB, src/base/huge_page_allocator.h).
template <class T>
using SampleVector = std::vector<T, HugePageAllocator<T>>;

// Above any IMU's operating range (rated to 85-125 degC, 150 at most) and
// below the kelvin value of its coldest (-40 degC is 233.15 K): a
// temperature over it (a log's thermometer, a run's temperature_c) is in
// kelvin, not degC, and is refused.
inline constexpr double kMaxImuTemperatureC = 200.0;
// Empty for a temperature up to kMaxImuTemperatureC; else why it is refused
// ("298.15 degC is beyond any IMU's operating temperature ...").
std::string TooHotForAnImu(double temp_c);
// Empty for a temperature at or above absolute zero (-273.15 degC); else
// why it is refused. A thermometer column's two checks, imu.csv's and the
// Python module's apply (one text for both).
std::string BelowAbsoluteZero(double temp_c);
// Both, in that order: why a thermometer's reading is no IMU's temperature
// in degC, or empty (imu.csv's thermometer columns, the Python module's).
std::string ImplausibleTemperature(double temp_c);

struct ImuLog {
  OutputKind kind = OutputKind::kRate;
  SampleVector<double> t;                  // s, strictly ascending
  SampleVector<std::array<double, 6>> v;   // values as in the file
  SampleVector<int> line;                  // file line of each sample (for messages)
  // The unit's thermometers (contract "Extensions"), degC, one value a
  // sample; empty when the file has none. temp_gyro_c holds the column
  // temp_c (one thermometer for both triads) or temp_gyro_c; temp_acc_c
  // holds temp_acc_c and is empty when there is one thermometer.
  std::vector<double> temp_gyro_c;
  std::vector<double> temp_acc_c;

  bool HasTemperature() const { return !temp_gyro_c.empty(); }
  // The temperature of each triad at sample i (HasTemperature()).
  double GyroTempC(size_t i) const { return temp_gyro_c[i]; }
  double AccTempC(size_t i) const { return temp_acc_c.empty() ? temp_gyro_c[i] : temp_acc_c[i]; }

  size_t size() const { return t.size(); }
  // Gyro and accelerometer increments of sample i > 0 over (t[i-1], t[i]].
  void Increment(size_t i, Vec3<double>* dtheta, Vec3<double>* dv) const;
};

// The increments of a sample of `kind` with values s over an interval dt_s
// (ImuLog::Increment, for samples not held in an ImuLog).
inline void SampleIncrement(OutputKind kind, double dt_s, const std::array<double, 6>& s, Vec3<double>* dtheta,
                            Vec3<double>* dv) {
  const double scale = kind == OutputKind::kRate ? dt_s : 1.0;
  *dtheta = Vec3<double>(s[0], s[1], s[2]) * scale;
  *dv = Vec3<double>(s[3], s[4], s[5]) * scale;
}

// One row of segments.csv.
struct Segment {
  std::string step;
  double t_start = 0.0;
  double t_end = 0.0;
  int line = 0;
  // Written as "# " comment lines before the row (one a line of text);
  // never read back (simucal segment marks disagreements with it).
  std::string comment;
  // "t_start .. t_end" for messages.
  std::string TimeRange() const;
};

struct Segments {
  std::vector<Segment> rows;
  std::string path;  // the segments.csv they were read from, for messages (empty: found in the samples)
  // Written as "# " comment lines before the header and after the last row
  // (never read back; simucal segment says with them where the log and the
  // plan disagree).
  std::string comment;
  std::string trailing_comment;
  // Row for a step id, or nullptr.
  const Segment* Find(const std::string& step) const;
};

// A row of `segments` (read from segments.path) that lies wholly outside
// the time span [first_t_s, last_t_s] of the log read from imu_path: the
// two files keep time on different bases (times from the log's start
// against absolute ones, say), or the log was cut short; refused naming
// the row. For a log held in memory and a streamed one alike.
void CheckSegmentsWithinSpan(const Segments& segments, double first_t_s, double last_t_s,
                             const std::string& imu_path);

// truth.json: true parameters per run, plus (extension) the realised
// attitude of every static for scoring attitude estimates.
struct RunTruth {
  Params params;
  Extended extended;  // the extended terms simulated (none modelled: the paper's model)
  std::map<std::string, Mat3<double>> attitudes;  // step id -> realised L
};
struct Truth {
  std::map<std::string, RunTruth> runs;
  // Extension (issue 17): the unit's thermal polynomials (truth.json
  // "thermal": reference_c, degree, parameters P, P_tc1, ...); each run's
  // params are then these at its temperature plus its run-to-run spread.
  std::optional<ThermalParams> thermal;
};

}  // namespace simucal
