// simucal export: one run of a calibration in the formats other tools
// read: a Kalibr-style imu.yaml (src/report/export.h says how the models differ)
// or a plain matrix-and-vector file.
#include <cstdio>
#include <string>

#include <gflags/gflags.h>

#include "src/base/error.h"
#include "src/report/export.h"
#include "src/data/io/file_util.h"
#include "src/report/report.h"
#include "tools/commands.h"

DEFINE_string(format, "", "kalibr (Kalibr-style imu.yaml) | matrix (A, A^-1 and b per triad, plain text) (required)");
DEFINE_string(rostopic, "/imu0", "kalibr: the rostopic key");
DEFINE_double(update_rate_hz, 0.0, "kalibr: update_rate, Hz (0: the run's sample rate from REPORT.json)");
DEFINE_double(acc_random_walk, -1.0,
              "kalibr: accelerometer_random_walk, m/s^3/sqrt(Hz); simucal does not estimate it (negative: written .nan)");
DEFINE_double(gyro_random_walk, -1.0,
              "kalibr: gyroscope_random_walk, rad/s^2/sqrt(Hz); simucal does not estimate it (negative: written .nan)");
DECLARE_string(calibration);
DECLARE_string(out);
DECLARE_string(run);

namespace simucal::tools {

int RunExport() {
  if (FLAGS_calibration.empty() || FLAGS_out.empty() || FLAGS_format.empty()) {
    throw InputError("--calibration, --format and --out are required");
  }
  if (FLAGS_format != "kalibr" && FLAGS_format != "matrix") {
    throw InputError("--format must be kalibr or matrix, not '" + FLAGS_format + "'");
  }
  if (FLAGS_out == FLAGS_calibration) throw InputError("--out must not be --calibration: inputs are never modified");
  const Report report = ReadReportJson(FLAGS_calibration);
  const RunReport& run = SelectRun(report, FLAGS_calibration, FLAGS_run);
  std::string text;
  if (FLAGS_format == "kalibr") {
    KalibrExportOptions o;
    o.rostopic = FLAGS_rostopic;
    o.update_rate_hz = FLAGS_update_rate_hz;
    o.acc_random_walk = FLAGS_acc_random_walk;
    o.gyro_random_walk = FLAGS_gyro_random_walk;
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
