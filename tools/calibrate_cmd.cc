// simucal calibrate: one calibration per run of a campaign, REPORT.json and
// a readable table on stdout.
#include <cstdio>
#include <string>

#include <gflags/gflags.h>

#include "src/closed_form.h"
#include "src/error.h"
#include "src/io/campaign_io.h"
#include "src/io/file_util.h"
#include "src/measurements.h"
#include "src/report.h"
#include "tools/commands.h"

DEFINE_string(method, "sequential", "sequential | scalar (closed-form methods of the paper)");
DEFINE_int32(iterations, 2, "closed-form iterations (the paper uses 2)");
DEFINE_string(run, "", "calibrate only this run (default: every run of campaign.yaml)");
DEFINE_bool(scalar_all_statics, false, "scalar method: use every static, not only the nine set-up attitudes");
DEFINE_bool(scalar_programmed, false,
            "scalar method: coefficients from the programmed attitudes instead of the measured direction");
DEFINE_bool(programmed_azimuth, false,
            "gyro stages: north from the plan instead of the gyros' Earth-rate reading (MEMS units)");
DEFINE_bool(series_in_direct, false, "the statics of the rotation series join stages 1 and 3");
DEFINE_bool(quiet, false, "no table on stdout");

DECLARE_string(campaign);
DECLARE_string(out);

namespace simucal::tools {

int RunCalibrate() {
  if (FLAGS_campaign.empty()) throw InputError("--campaign is required (the campaign folder)");
  if (FLAGS_out.empty()) throw InputError("--out is required (the REPORT.json to write)");
  ClosedFormMethod method;
  if (FLAGS_method == "sequential") {
    method = ClosedFormMethod::kSequential;
  } else if (FLAGS_method == "scalar") {
    method = ClosedFormMethod::kScalar;
  } else if (FLAGS_method == "joint") {
    throw InputError("--method joint: the joint estimator is not available in this version; "
                     "use sequential or scalar");
  } else {
    throw InputError("--method must be sequential or scalar, not '" + FLAGS_method + "'");
  }
  ClosedFormOptions options;
  options.iterations = FLAGS_iterations;
  options.scalar_all_statics = FLAGS_scalar_all_statics;
  options.scalar_programmed = FLAGS_scalar_programmed;
  options.programmed_azimuth = FLAGS_programmed_azimuth;
  options.series_in_direct = FLAGS_series_in_direct;
  if (options.iterations < 1 || options.iterations > 20) {
    throw InputError("--iterations must be between 1 and 20");
  }

  std::fprintf(stderr, "reading %s ...\n", FLAGS_campaign.c_str());
  const Campaign campaign = LoadCampaign(FLAGS_campaign);
  if (!campaign.plan) {
    throw InputError(FLAGS_campaign, 0,
                     "no plan.yaml: a handheld session needs the joint method, not available in this version");
  }
  Report report;
  report.method = FLAGS_method;
  report.campaign = FLAGS_campaign;
  for (const RunData& run : campaign.runs) {
    if (!FLAGS_run.empty() && run.name != FLAGS_run) continue;
    if (!run.segments) {
      throw InputError(JoinPath(JoinPath(FLAGS_campaign, run.name), "segments.csv"), 0,
                       "missing: this version needs the segments of every run");
    }
    const RunMeasurements m = ExtractMeasurements(run.log, *run.segments, *campaign.plan, run.imu_path);
    std::fprintf(stderr, "%s: %zu statics, %zu turns, %s method, %d iterations\n", run.name.c_str(),
                 m.statics.size(), m.turns.size(), FLAGS_method.c_str(), options.iterations);
    const ClosedFormResult r = CalibrateClosedForm(method, m, *campaign.plan, campaign.site, options);
    RunReport rr;
    rr.name = run.name;
    rr.SetValues(r.parameters);
    rr.iterations = r.iterations;
    report.runs.push_back(rr);
  }
  if (report.runs.empty()) throw InputError("--run '" + FLAGS_run + "' is not a run of " + FLAGS_campaign);
  WriteReportJson(report, FLAGS_out);
  if (!FLAGS_quiet) {
    std::printf("campaign %s, method %s, g = %.8f m/s^2, latitude %.4f deg\n", FLAGS_campaign.c_str(),
                FLAGS_method.c_str(), campaign.site.gravity_mps2, campaign.site.latitude_rad / kDegToRad);
    std::printf("iter k: the residual model found by iteration k; estimate: their composition\n");
    for (const RunReport& rr : report.runs) {
      const Params* truth = nullptr;
      if (campaign.truth) {
        auto it = campaign.truth->runs.find(rr.name);
        if (it != campaign.truth->runs.end()) truth = &it->second.params;
      }
      std::printf("\nrun %s%s\n%s", rr.name.c_str(), truth ? " (truth.json present: truth and error shown)" : "",
                  FormatRunTable(rr, truth).c_str());
    }
  }
  std::printf("\nwrote %s\n", FLAGS_out.c_str());
  return 0;
}

}  // namespace simucal::tools
