// simucal apply: the reference way to correct raw samples with a
// calibration. For each triad the model is y = A x + b with
// A = diag(1 + k) M (rows of M the unit axes of method.md (P1)), so
//   rate:       x = A^-1 (y - b)
//   increment:  integral(x dt) = A^-1 (dy - b dt),  dt = t - t_previous
// (the first sample, which has no interval, uses the next sample's dt).
#include <cstdio>
#include <string>

#include <gflags/gflags.h>

#include "src/base/error.h"
#include "src/data/io/campaign_io.h"
#include "src/report/report.h"
#include "src/model/sensor_model.h"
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
  const bool increment = kind == OutputKind::kIncrement;
  ImuLog log = ReadImuCsv(FLAGS_in, kind);
  const Params p = run->Values();
  for (size_t i = 0; i < log.size(); ++i) {
    const double dt = i > 0 ? log.t[i] - log.t[i - 1] : log.t[1] - log.t[0];
    Vec3<double> g(log.v[i][0], log.v[i][1], log.v[i][2]), a(log.v[i][3], log.v[i][4], log.v[i][5]);
    g = increment ? CorrectIncrement(p.gyro, g, dt) : Correct(p.gyro, g);
    a = increment ? CorrectIncrement(p.acc, a, dt) : Correct(p.acc, a);
    log.v[i] = {g[0], g[1], g[2], a[0], a[1], a[2]};
  }
  WriteImuCsv(log, FLAGS_out);
  std::printf("wrote %s: %zu %s samples corrected with run '%s' of %s (x = A^-1 (y - b))\n", FLAGS_out.c_str(),
              log.size(), OutputKindName(kind), run->name.c_str(), FLAGS_calibration.c_str());
  return 0;
}

}  // namespace simucal::tools
