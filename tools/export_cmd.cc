// simucal export: one run of a calibration in the formats other tools
// read: a Kalibr-style imu.yaml (src/report/export.h says how the models differ)
// or a plain matrix-and-vector file.
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include <gflags/gflags.h>

#include "src/base/error.h"
#include "src/noise/noise_json.h"
#include "src/report/export.h"
#include "src/data/io/file_util.h"
#include "src/report/report.h"
#include "tools/commands.h"

DEFINE_string(format, "",
              "kalibr (Kalibr-style imu.yaml) | matrix (A, A^-1 and b per triad, plain text) | thermal_table (the "
              "parameters at --temperatures_c from a thermal calibration, CSV) (required)");
DEFINE_string(rostopic, "/imu0", "kalibr: the rostopic key");
DEFINE_double(update_rate_hz, 0.0, "kalibr: update_rate, Hz (0: the run's sample rate from REPORT.json)");
DEFINE_double(acc_random_walk, -1.0,
              "kalibr: accelerometer_random_walk, m/s^3/sqrt(Hz) (negative: from --noise_json, else written .nan)");
DEFINE_double(gyro_random_walk, -1.0,
              "kalibr: gyroscope_random_walk, rad/s^2/sqrt(Hz) (negative: from --noise_json, else written .nan)");
DEFINE_bool(report_noise_density, false,
            "kalibr with --noise_json: keep the report's whitening noise as the noise densities");
DECLARE_string(calibration);
DECLARE_bool(allow_failed);
DECLARE_bool(allow_extrapolation);
DECLARE_string(out);
DECLARE_string(noise_json);
DECLARE_string(run);
DECLARE_string(temperatures_c);

namespace simucal::tools {

int RunExport() {
  if (FLAGS_calibration.empty() || FLAGS_out.empty() || FLAGS_format.empty()) {
    throw InputError("--calibration, --format and --out are required");
  }
  if (FLAGS_format != "kalibr" && FLAGS_format != "matrix" && FLAGS_format != "thermal_table") {
    throw InputError("--format must be kalibr, matrix or thermal_table, not '" + FLAGS_format + "'");
  }
  if (FLAGS_out == FLAGS_calibration) throw InputError("--out must not be --calibration: inputs are never modified");
  const Report report = ReadReportJson(FLAGS_calibration);
  if (FLAGS_format == "thermal_table") {
    if (!report.thermal) {
      throw InputError(FLAGS_calibration, 0, "no thermal calibration in this report (calibrate --thermal_degree)");
    }
    RequireNotFailed(report, nullptr, FLAGS_calibration, FLAGS_allow_failed, "--allow_failed");
    std::vector<double> temps;
    if (!FLAGS_temperatures_c.empty()) {
      std::vector<std::string_view> fields;
      SplitCsvLine(FLAGS_temperatures_c, &fields);
      for (std::string_view f : fields) {
        double t = 0.0;
        const NumberStatus status = ParseNumber(f, &t);
        if (status != NumberStatus::kOk) throw InputError("--temperatures_c: " + DescribeNumberError(f, status));
        const std::string outside = OutsideThermalRange(*report.thermal, t, FLAGS_calibration);
        if (!outside.empty() && !FLAGS_allow_extrapolation) {
          throw InputError("--temperatures_c: " + outside +
                           "; give temperatures the soaks tested, or --allow_extrapolation to write them anyway");
        }
        temps.push_back(t);
      }
    }
    if (temps.empty()) {
      for (const ThermalRunTemperature& r : report.thermal->runs) temps.push_back(0.5 * (r.gyro_c + r.acc_c));
    }
    WriteFileAtomic(FLAGS_out, ThermalCompensationCsv(*report.thermal, temps, FLAGS_calibration));
    std::printf("wrote %s: the parameters of %s at %zu temperature%s\n", FLAGS_out.c_str(), FLAGS_calibration.c_str(),
                temps.size(), temps.size() == 1 ? "" : "s");
    return 0;
  }
  const RunReport& run = SelectRun(report, FLAGS_calibration, FLAGS_run);
  RequireNotFailed(report, &run, FLAGS_calibration, FLAGS_allow_failed, "--allow_failed");
  std::string text;
  if (FLAGS_format == "kalibr") {
    KalibrExportOptions o;
    o.rostopic = FLAGS_rostopic;
    o.update_rate_hz = FLAGS_update_rate_hz;
    o.acc_random_walk = FLAGS_acc_random_walk;
    o.gyro_random_walk = FLAGS_gyro_random_walk;
    if (!FLAGS_noise_json.empty()) {
      const NoiseSummary noise = ReadNoiseJson(FLAGS_noise_json);
      std::string what = "From " + FLAGS_noise_json + " (simucal noise, largest axis):";
      bool bound = false;
      if (o.gyro_random_walk < 0.0) {
        if (const auto k = TriadValue(noise, true, kRandomWalk, true, &bound)) {
          o.gyro_random_walk = *k;
          what += std::string(" gyroscope_random_walk") + (bound ? " (its upper bound: not resolved by the log)" : "");
        }
      }
      if (o.acc_random_walk < 0.0) {
        if (const auto k = TriadValue(noise, false, kRandomWalk, true, &bound)) {
          o.acc_random_walk = *k;
          what += std::string(" accelerometer_random_walk") + (bound ? " (its upper bound: not resolved by the log)" : "");
        }
      }
      if (!FLAGS_report_noise_density) {
        if (const auto n = TriadValue(noise, true, kWhite, false, nullptr)) {
          o.gyro_noise_density = *n;
          what += " gyroscope_noise_density";
        }
        if (const auto n = TriadValue(noise, false, kWhite, false, nullptr)) {
          o.acc_noise_density = *n;
          what += " accelerometer_noise_density";
        }
      }
      o.noise_source = what;
    }
    std::string missing;
    text = KalibrImuYaml(run, FLAGS_calibration, o, &missing);
    if (!missing.empty()) std::fprintf(stderr, "simucal export: warning: written .nan: %s\n", missing.c_str());
  } else {
    text = CalibrationMatrixText(run, FLAGS_calibration, report.units ? &*report.units : nullptr);
  }
  WriteFileAtomic(FLAGS_out, text);
  std::printf("wrote %s: run '%s' of %s as %s\n", FLAGS_out.c_str(), run.name.c_str(), FLAGS_calibration.c_str(),
              FLAGS_format.c_str());
  return 0;
}

}  // namespace simucal::tools
