// simucal apply: the reference way to correct raw samples with a
// calibration, x = A^-1 (y - b) per triad, and the inverse of the extended
// terms the calibration holds (CorrectLog, src/data/sensor_units.h).
// Raw units (counts, deg/s, g ...) are first converted to SI by the nominal
// conversion the calibration was made against (REPORT.json "units"), and
// back when --out_units input asks.
#include <cstdio>
#include <optional>
#include <string>

#include <gflags/gflags.h>

#include "src/base/error.h"
#include "src/data/io/campaign_io.h"
#include "src/data/io/file_util.h"
#include "src/data/sensor_units.h"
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
DECLARE_string(calibration);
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
  const RunReport* run = &SelectRun(report, FLAGS_calibration, FLAGS_run);
  // The units of the samples: the parameters are deviations from their
  // nominal conversion, so raw samples are converted to SI first.
  SensorUnits units;
  if (FLAGS_in_units.empty()) {
    std::optional<SensorUnits> from_campaign;
    const std::string campaign_yaml = JoinPath(FLAGS_campaign, "campaign.yaml");
    if (!FLAGS_campaign.empty()) from_campaign = ReadCampaignYaml(campaign_yaml).Units();
    if (report.units) {
      units = *report.units;
      if (from_campaign && !(*from_campaign == units)) {
        throw InputError(campaign_yaml, 0,
                         "its units (imu.output, gyro_unit, acc_unit, nominal) differ from those " +
                             FLAGS_calibration + " was calibrated against; drop --campaign to use the report's");
      }
    } else if (from_campaign) {
      units = *from_campaign;
    } else {
      throw InputError(FLAGS_calibration, 0,
                       "records no units (\"units\"; an older simucal wrote none), so the units of --in are "
                       "unknown: give the campaign it calibrated with --campaign DIR (its "
                       "campaign.yaml says them), or --in_units si for a log in rad/s and m/s^2");
    }
  }
  const OutputKind kind = ImuCsvKind(FLAGS_in);  // from the header
  ImuLog log = ReadImuCsv(FLAGS_in, kind);
  ConvertLogToSi(units, &log);
  const Extended extended = run->ExtendedValues();
  CorrectLog(run->Values(), extended, kind, &log, FLAGS_calibration);
  const bool to_input = FLAGS_out_units == "input";
  if (to_input) ConvertLogFromSi(units, &log);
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
