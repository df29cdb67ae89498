// simucal calibrate: one calibration per run of a campaign, REPORT.json and
// a readable table on stdout. The pipeline is CalibrateCampaign
// (problems/campaign_calibration.h); here its options come from the flags.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>

#include <gflags/gflags.h>

#include "problems/campaign_calibration.h"
#include "src/base/cpu_time.h"
#include "src/base/error.h"
#include "src/data/io/file_util.h"
#include "src/noise/noise_json.h"
#include "src/report/report.h"
#include "tools/commands.h"

DEFINE_string(method, "joint", "joint (the Ceres batch estimator, with sigmas) | sequential | scalar (the paper's closed-form methods)");
DEFINE_int32(iterations, 2, "closed-form iterations (the paper uses 2); for joint, those of the cross-check");
DEFINE_bool(scalar_all_statics, false, "scalar method: use every static, not only the nine set-up attitudes");
DEFINE_bool(scalar_programmed, false,
            "scalar method: coefficients from the programmed attitudes instead of the measured direction");
DEFINE_bool(programmed_azimuth, false,
            "gyro stages: north from the plan instead of the gyros' Earth-rate reading (MEMS units)");
DEFINE_bool(series_in_direct, false, "the statics of the rotation series join stages 1 and 3");
DEFINE_bool(quiet, false, "no table on stdout");
DEFINE_string(convergence_csv, "",
              "joint: also write how the closed-form iterations approach the joint solution, as CSV");
DEFINE_bool(pooled, false,
            "joint, two runs or more: also the pooled refit, scale factors and angles shared by all runs, "
            "biases per run");
DEFINE_bool(profile, false,
            "print to stderr where the CPU time went, by stage (start-up, parsing, segmentation, measurements, "
            "closed forms, preintegration, solve, covariance, report)");
DEFINE_bool(strict, false,
            "exit 5 when a run's verdict, or the pooled refit's, is misfit (residuals beyond the white noise); "
            "without it only a failed verdict exits non-zero (4)");
DEFINE_double(robust_loss, 0.0,
              "joint: Huber loss scale in sigmas on every residual, for outliers (0: plain least squares)");

DEFINE_string(model, "paper",
              "joint: paper (the 21 parameters) | extended (beside them every extended term the plan observes: "
              "gyro g-sensitivity, accelerometer second-order scale and size effect, gyro-accelerometer time "
              "offset, with a velocity link per turn) | auto (those the data support: a likelihood-ratio test "
              "per group) | a comma list of gsens,k2,lever,time_offset (extended with those groups only)");
DEFINE_double(model_false_alarm, 0.01,
              "--model auto: the probability per group of keeping a term the unit does not have");

DEFINE_string(thermal_degree, "0",
              "joint: every parameter a polynomial in temperature of this degree, 1 | 2 | 3, shared by the runs "
              "(their temperatures from imu.csv temp_c or campaign.yaml temperature_c); auto: the degree the "
              "likelihood-ratio tests support; 0: no thermal model; or a degree per group, e.g. "
              "acc_bias=3,gyro_bias=auto,other=1 (groups acc_bias, acc_scale, acc_misalign, gyro_bias, gyro_scale, "
              "gyro_misalign; other: those not named, else 0)");
// 1000 MB of text (about 8 M samples at 1 kHz, 2.3 h): below it the log is
// read into memory, about half its text in RSS (an 800 MB log: 418 MB, 0.9 s
// wall), one parse on two threads at 1.7 GB/s; streamed, the same log took
// 5.5 s (four sequential passes) in 56 MB. At the first default, 256 MB,
// the issue 18 large log (800 MB) was streamed by default, six times slower.
DEFINE_int32(stream_min_mb, 1000,
             "a run with segments.csv whose imu.csv holds at least this many MB (10^6 bytes) is streamed, not "
             "read: memory independent of the log's length (56 MB), several passes over the text (about six "
             "times slower); below it the log is held in memory, about half its text size; 0: every such run; "
             "negative: none");
DEFINE_string(thermal_route, "auto",
              "with --thermal_degree: runs (the polynomials fitted to each run's estimate at its temperature) | "
              "joint (one problem over every static and turn of every run, each at its own temperature: "
              "temperature drifting inside a run) | auto (joint when some run's statics span more than 1 degC or "
              "--thermal_tdot is given, else runs)");
DEFINE_bool(thermal_tdot, false,
            "with --thermal_degree, joint route: also estimate gyro_bias_i_tdot, the gyro biases per rate of "
            "temperature change (rad/s per degC/s; needs statics at different temperature rates)");
DECLARE_string(campaign);
DECLARE_string(out);
DECLARE_int32(threads);
DECLARE_string(run);

namespace simucal::tools {

// --model into the joint options (calibrate, report, consistency).
void ModelFromFlags(CalibrationMethod method, JointOptions* o) {
  static const struct {
    const char* name;
    ExtGroup group;
  } kGroupNames[] = {{"gsens", ExtGroup::kGyroGSens},
                     {"k2", ExtGroup::kAccK2},
                     {"lever", ExtGroup::kAccLever},
                     {"time_offset", ExtGroup::kTimeOffset}};
  const std::string& m = FLAGS_model;
  if (m == "paper") {
    o->model = ModelChoice::kPaper;
  } else if (m == "extended") {
    o->model = ModelChoice::kExtended;
  } else if (m == "auto") {
    o->model = ModelChoice::kAuto;
  } else {
    o->model = ModelChoice::kExtended;
    o->model_groups = 0;
    size_t start = 0;
    while (start <= m.size()) {
      const size_t comma = std::min(m.find(',', start), m.size());
      const std::string name = m.substr(start, comma - start);
      bool found = false;
      for (const auto& g : kGroupNames) {
        if (name == g.name) {
          o->model_groups |= ExtGroupBit(g.group);
          found = true;
        }
      }
      if (!found) {
        throw InputError("--model must be paper, extended, auto or a comma list of gsens, k2, lever, time_offset; "
                         "not '" + m + "'");
      }
      start = comma + 1;
    }
  }
  if (o->model != ModelChoice::kPaper && method != CalibrationMethod::kJoint) {
    throw InputError("--model " + m + " needs --method joint (the closed-form methods have the paper's model)");
  }
  if (!(FLAGS_model_false_alarm > 0.0 && FLAGS_model_false_alarm < 0.5)) {
    throw InputError("--model_false_alarm must be in (0, 0.5)");
  }
  o->model_false_alarm = FLAGS_model_false_alarm;
}

CampaignCalibrationOptions CampaignCalibrationOptionsFromFlags(CalibrationMethod method) {
  CampaignCalibrationOptions o;
  o.method = method;
  o.closed_form.iterations = FLAGS_iterations;
  o.closed_form.scalar_all_statics = FLAGS_scalar_all_statics;
  o.closed_form.scalar_programmed = FLAGS_scalar_programmed;
  o.closed_form.programmed_azimuth = FLAGS_programmed_azimuth;
  o.closed_form.series_in_direct = FLAGS_series_in_direct;
  if (o.closed_form.iterations < 1 || o.closed_form.iterations > 20) {
    throw InputError("--iterations must be between 1 and 20");
  }
  if (!(FLAGS_robust_loss >= 0.0) || !std::isfinite(FLAGS_robust_loss)) {
    throw InputError("--robust_loss must be a finite number, not negative (0: no robust loss), not " +
                     FormatShortest(FLAGS_robust_loss));
  }
  if (FLAGS_robust_loss > 0.0 && method != CalibrationMethod::kJoint) {
    throw InputError("--robust_loss down-weights outliers of the joint method; the " +
                     std::string(CalibrationMethodName(method)) + " method has no residuals to weigh");
  }
  o.joint.robust_loss_scale = FLAGS_robust_loss;
  ModelFromFlags(method, &o.joint);
  o.segmentation = SegmentationOptionsFromFlags();
  o.measurement = MeasurementOptionsFromFlags();
  o.run = FLAGS_run;
  o.pooled = FLAGS_pooled;
  o.threads = FLAGS_threads;
  ParseThermalDegree(FLAGS_thermal_degree, "--thermal_degree", &o.thermal);
  o.thermal.route = ParseThermalRoute(FLAGS_thermal_route, "--thermal_route");
  o.thermal.gyro_bias_tdot = FLAGS_thermal_tdot;
  return o;
}

CampaignCalibration CalibrateCampaignFromFlags(CalibrationMethod method, StageProfile* profile) {
  if (FLAGS_campaign.empty()) throw InputError("--campaign is required (the campaign folder)");
  const CampaignCalibrationOptions options = CampaignCalibrationOptionsFromFlags(method);
  std::fprintf(stderr, "reading %s ...\n", FLAGS_campaign.c_str());
  Campaign campaign =
      LoadCampaignFromFlags(profile, FLAGS_stream_min_mb < 0 ? -1 : int64_t{FLAGS_stream_min_mb} * 1000000);
  // imu.noise_json: the noise and bias instability of a NOISE.json.
  const std::string noise_notes = ResolveNoiseJson(campaign.dir, &campaign.config);
  if (!noise_notes.empty()) std::fprintf(stderr, "%s", noise_notes.c_str());
  CampaignCalibration c = CalibrateCampaign(campaign, options, [](const std::string& line) {
    std::fprintf(stderr, "%s\n", line.c_str());
  });
  if (profile != nullptr) profile->Merge(c.profile);
  return c;
}

namespace {

// The profile of --profile on stderr: CPU ms by stage, then the process's
// CPU time (every thread, the loader's before main included) and wall time.
void PrintProfile(const StageProfile& profile, double process_cpu_s, double wall_s) {
  std::fprintf(stderr, "\nprofile (CPU ms, each stage on the thread that ran it):\n");
  for (const auto& [name, s] : profile.stages) std::fprintf(stderr, "  %-34s %8.2f\n", name.c_str(), 1e3 * s);
  std::fprintf(stderr, "  %-34s %8.2f\n", "sum of the stages", 1e3 * profile.Total());
  std::fprintf(stderr, "  %-34s %8.2f  (wall %.2f ms from main)\n", "process CPU (all threads)", 1e3 * process_cpu_s,
               1e3 * wall_s);
}

}  // namespace

int VerdictExitStatus(const Report& report, const char* command) {
  // The pooled refit's verdict counts as a run's does (failed: 4; misfit
  // with --strict: 5), though REPORT.json's top-level verdict stays the
  // runs' worst (contract.md).
  const std::optional<Verdict> pooled =
      report.pooled_verdict ? std::optional<Verdict>(report.pooled_verdict->verdict) : std::nullopt;
  if (!report.verdict && !pooled) return 0;
  const Verdict verdict = Worst(report.verdict.value_or(Verdict::kOk), pooled.value_or(Verdict::kOk));
  if (verdict == Verdict::kOk) return 0;
  if (verdict == Verdict::kMisfit && !FLAGS_strict) return 0;
  // The first reason of every run (and of the pooled refit) that made the
  // verdict, one line (a batch log's last line).
  std::string why;
  const auto add = [&](const std::string& name, const VerdictResult& v) {
    if (v.verdict != verdict) return;
    why += (why.empty() ? "" : "; ") + name + ": " + (v.reasons.empty() ? std::string("?") : v.reasons.front());
  };
  for (const RunReport& run : report.runs) {
    if (run.verdict) add(run.name, *run.verdict);
  }
  if (report.pooled_verdict) add("pooled refit", *report.pooled_verdict);
  const bool failed = verdict == Verdict::kFailed;
  std::fprintf(stderr, "simucal %s: verdict %s%s: %s\n", command, VerdictName(verdict),
               failed ? "" : " (--strict)", why.c_str());
  return failed ? 4 : 5;
}

int RunCalibrate() {
  if (FLAGS_campaign.empty()) throw InputError("--campaign is required (the campaign folder)");
  if (FLAGS_out.empty()) throw InputError("--out is required (the REPORT.json to write)");
  CalibrationMethod method = CalibrationMethod::kJoint;
  if (!ParseCalibrationMethod(FLAGS_method, &method)) {
    throw InputError("--method must be joint, sequential or scalar, not '" + FLAGS_method + "'");
  }
  StageProfile profile;
  const auto wall_start = std::chrono::steady_clock::now();
  // Before main: the dynamic loader, static initialisers, the flags.
  profile.Add("start-up (loader, flags)", ProcessCpuSeconds());
  const CampaignCalibration c = CalibrateCampaignFromFlags(method, FLAGS_profile ? &profile : nullptr);
  {
    const StageTimer timer(&profile, "write REPORT.json, print");
    WriteReportJson(c.report, FLAGS_out);
    if (method == CalibrationMethod::kJoint && !FLAGS_convergence_csv.empty()) {
      WriteFileAtomic(FLAGS_convergence_csv, c.convergence_csv);
    }
    if (!FLAGS_quiet) std::fputs(c.text.c_str(), stdout);
    std::printf("\nwrote %s (verdict %s%s)\n", FLAGS_out.c_str(),
                c.report.verdict ? VerdictName(*c.report.verdict) : "-",
                c.report.pooled_verdict
                    ? (std::string("; pooled refit ") + VerdictName(c.report.pooled_verdict->verdict)).c_str()
                    : "");
    std::fflush(stdout);
  }
  if (FLAGS_profile) {
    PrintProfile(profile, ProcessCpuSeconds(),
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count());
  }
  return VerdictExitStatus(c.report, "calibrate");
}

}  // namespace simucal::tools
