// simucal apply: the reference way to correct raw samples with a
// calibration, x = A^-1 (y - b) per triad, and the inverse of the extended
// terms the calibration holds (CorrectLog, src/data/sensor_units.h).
#include <cstdio>
#include <string>

#include <gflags/gflags.h>

#include "src/base/error.h"
#include "src/data/io/campaign_io.h"
#include "src/report/report.h"
#include "src/data/sensor_units.h"
#include "tools/commands.h"

DEFINE_string(in, "", "imu.csv (or .gz) to correct, in SI units, rate or increment (required)");
DECLARE_string(calibration);
DECLARE_string(out);
DECLARE_string(run);

namespace simucal::tools {

int RunApply() {
  if (FLAGS_calibration.empty() || FLAGS_in.empty() || FLAGS_out.empty()) {
    throw InputError("--calibration, --in and --out are required");
  }
  if (FLAGS_out == FLAGS_in) throw InputError("--out must not be --in: inputs are never modified");
  const Report report = ReadReportJson(FLAGS_calibration);
  const RunReport* run = &SelectRun(report, FLAGS_calibration, FLAGS_run);
  const OutputKind kind = ImuCsvKind(FLAGS_in);  // from the header
  ImuLog log = ReadImuCsv(FLAGS_in, kind);
  const Extended extended = run->ExtendedValues();
  CorrectLog(run->Values(), extended, kind, &log, FLAGS_calibration);
  WriteImuCsv(log, FLAGS_out);
  std::string terms;
  for (ExtGroup g : kExtGroups) {
    if (extended.Has(g)) terms += std::string(", ") + ExtGroupName(g);
  }
  std::printf("wrote %s: %zu %s samples corrected with run '%s' of %s (x = A^-1 (y - b)%s)\n", FLAGS_out.c_str(),
              log.size(), OutputKindName(kind), run->name.c_str(), FLAGS_calibration.c_str(), terms.c_str());
  return 0;
}

}  // namespace simucal::tools
