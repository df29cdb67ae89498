// simucal apply: the reference way to correct raw samples with a
// calibration, x = A^-1 (y - b) per triad, and the inverse of the extended
// terms the calibration holds (ApplyCalibration, src/data/sensor_units.h;
// the Python module's apply calls the same).
// Raw units (counts, deg/s, g ...) are first converted to SI by the nominal
// conversion the calibration was made against (REPORT.json "units"), and
// back when --out_units input asks.
#include <cstdio>
#include <string>

#include <gflags/gflags.h>

#include "src/base/error.h"
#include "src/data/io/campaign_io.h"
#include "src/data/sensor_units.h"
#include "src/report/apply.h"
#include "src/report/report.h"
#include "tools/commands.h"

DEFINE_string(in, "", "imu.csv (or .gz) to correct, rate or increment (by its header) (required)");
DEFINE_string(in_units, "",
              "units of --in: empty: those the calibration was made against (REPORT.json \"units\"; for an older "
              "report without them, campaign.yaml of --campaign); si: rad/s and m/s^2 (rad, m/s) whatever the "
              "report says");
DEFINE_string(out_units, "si",
              "units of --out: si (rad/s and m/s^2; increments rad, m/s) | input (the units of --in: raw counts "
              "through the nominal conversion, deg/s, g ...)");
DEFINE_bool(thermal, false,
            "correct each sample with the thermal calibration of --calibration (REPORT.json \"thermal\") at the "
            "sample's temperature (imu.csv temp_c, or temp_gyro_c and temp_acc_c) instead of one run's parameters");
DECLARE_string(calibration);
DECLARE_bool(allow_failed);
DECLARE_bool(allow_extrapolation);
DECLARE_string(campaign);
DECLARE_string(out);
DECLARE_string(run);

namespace simucal::tools {

int RunApply() {
  if (FLAGS_calibration.empty() || FLAGS_in.empty() || FLAGS_out.empty()) {
    throw InputError("--calibration, --in and --out are required");
  }
  if (FLAGS_out == FLAGS_in) throw InputError("--out must not be --in: inputs are never modified");
  if (FLAGS_out_units != "si" && FLAGS_out_units != "input") {
    throw InputError("--out_units must be si or input, not '" + FLAGS_out_units + "'");
  }
  if (!FLAGS_in_units.empty() && FLAGS_in_units != "si") {
    throw InputError("--in_units must be empty (the calibration's units) or si, not '" + FLAGS_in_units + "'");
  }
  const Report report = ReadReportJson(FLAGS_calibration);
  if (FLAGS_thermal && !report.thermal) {
    throw InputError(FLAGS_calibration, 0, "--thermal: no thermal calibration in this report (calibrate --thermal_degree)");
  }
  const RunReport* run = FLAGS_thermal ? nullptr : &SelectRun(report, FLAGS_calibration, FLAGS_run);
  RequireNotFailed(report, run, FLAGS_calibration, FLAGS_allow_failed, "--allow_failed");
  // The units of the samples (src/report/apply.h): the parameters are
  // deviations from their nominal conversion.
  const SensorUnits units = ApplyInputUnits(report, FLAGS_calibration, FLAGS_in_units == "si",
                                            FLAGS_in_units.empty() ? FLAGS_campaign : "");
  const OutputKind kind = ImuCsvKind(FLAGS_in);  // from the header
  ImuLog log = ReadImuCsv(FLAGS_in, kind);
  const Extended extended = run != nullptr ? run->ExtendedValues() : Extended{};
  const bool to_input = FLAGS_out_units == "input";
  if (FLAGS_thermal) {
    if (!log.HasTemperature()) {
      throw InputError(FLAGS_in, 0, "--thermal: no temperature column (temp_c, or temp_gyro_c and temp_acc_c)");
    }
    for (const RunReport& r : report.runs) {
      if (!r.ExtendedValues().Any()) continue;
      throw InputError(FLAGS_calibration, 0,
                       "--thermal: run '" + r.name + "' also holds extended terms, which the thermal calibration "
                       "does not model; apply without --thermal");
    }
    // Beyond the soaks the polynomials are extrapolated (a cubic's error
    // grows as dT^3 there): refused unless asked, like a failed verdict.
    RequireWithinThermalRange(*report.thermal, log, FLAGS_in, FLAGS_calibration, FLAGS_allow_extrapolation,
                              "--allow_extrapolation");
    ApplyThermalCalibration(report.thermal->Values(), units, to_input, &log, FLAGS_calibration);
    WriteImuCsv(log, FLAGS_out);
    std::printf("wrote %s: %zu %s samples corrected with the thermal calibration of %s at each sample's "
                "temperature (degree %d, T0 = %g degC)\n",
                FLAGS_out.c_str(), log.size(), OutputKindName(kind), FLAGS_calibration.c_str(), report.thermal->degree,
                report.thermal->reference_c);
    return 0;
  }
  ApplyCalibration(run->Values(), units, to_input, &log, extended, FLAGS_calibration);
  WriteImuCsv(log, FLAGS_out);
  std::string terms;
  for (ExtGroup g : kExtGroups) {
    if (extended.Has(g)) terms += std::string(", ") + ExtGroupName(g);
  }
  std::string how;
  if (!units.IsSi()) {
    how = std::string(", read in gyro ") + units.gyro_unit + ", acc " + units.acc_unit +
          (units.nominal ? " through the nominal conversion" : "") +
          (to_input ? ", written in the same units" : ", written in SI");
  }
  std::printf("wrote %s: %zu %s samples corrected with run '%s' of %s (x = A^-1 (y - b)%s)%s\n", FLAGS_out.c_str(),
              log.size(), OutputKindName(kind), run->name.c_str(), FLAGS_calibration.c_str(), terms.c_str(),
              how.c_str());
  return 0;
}

}  // namespace simucal::tools
