// The commands, each with the list of the flags it reads (gflags names are
// global, so the list, not the file a flag is defined in, says which flags
// belong to a command), and their --help.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <initializer_list>
#include <string>
#include <vector>

#include <gflags/gflags.h>
#include <glog/logging.h>

#include "src/data/io/file_util.h"
#include "tools/commands.h"

namespace simucal::tools {

namespace {

using Flags = std::vector<CommandFlag>;

Flags Concat(std::initializer_list<Flags> lists) {
  Flags out;
  for (const Flags& l : lists) out.insert(out.end(), l.begin(), l.end());
  return out;
}

// Finding the steps of a run in its samples (calibrate, report, segment).
const Flags& SegmentationFlags() {
  static const Flags flags = {
      {"seg_window_s"},        {"seg_quiet_percentile"},    {"seg_scatter_factor"}, {"seg_mean_factor"},
      {"seg_rest_rate_allowance"}, {"seg_acc_floor_rel"},   {"seg_min_static_s"},   {"seg_settle_trim_s"},
      {"seg_up_tolerance_deg"}, {"seg_turn_tolerance_deg"}, {"seg_max_knock_s"}, {"knock"},
      {"max_static_gap_samples"}, {"max_turn_gap_samples"},
  };
  return flags;
}

// The closed-form methods' options (calibrate; report's cross-check).
const Flags& ClosedFormFlags() {
  static const Flags flags = {
      {"scalar_all_statics"}, {"scalar_programmed"}, {"programmed_azimuth"}, {"series_in_direct"}};
  return flags;
}

// The simulated campaigns (simulate; consistency simulates its own).
const Flags& SimulatedCampaignFlags() {
  static const Flags flags = {
      {"preset"},          {"plan"},           {"roughness_deg"}, {"turn_axis_roughness_deg"},
      {"turn_angle_rel"},  {"rate_hz"},        {"output"},        {"static_s"},
      {"turn_s"},          {"move_s"},         {"pad_s"},         {"arw_deg_sqrt_h"},
      {"vrw_mps_sqrt_h"},  {"noise_free"},     {"spread_bias"},   {"spread_other"},
      {"bias_instability_acc_ug"}, {"bias_instability_gyro_deg_h"}, {"bias_tau_s"},
      {"latitude_deg"},    {"height_m"},       {"gravity_mps2"},
      {"gsens_radps_per_mps2"}, {"acc_k2_per_mps2"}, {"acc_lever_m"}, {"time_offset_s"},
  };
  return flags;
}

const char kCalibrateCampaign[] =
    "the campaign folder (required): campaign.yaml, plan.yaml (none: a handheld session), RUN/imu.csv[.gz], "
    "RUN/segments.csv (none: found in the samples)";
const char kCalibrateRun[] = "only this run of the campaign (default: every run of campaign.yaml)";
const char kCalibrateThreads[] = "runs calibrated in parallel, and threads parsing each imu.csv; the results do not depend on it";
const char kStudyThreads[] = "simulated campaigns calibrated in parallel; the results do not depend on it";
const char kReportRun[] =
    "the run of --calibration to use (required when it holds several runs; the only run otherwise)";
const char kNewCampaign[] = "the campaign folder to write (required; refused when it already holds a campaign)";
const char kDefaultPlan[] = "plan.yaml to evaluate (default: the paper's nine attitudes and three series)";

}  // namespace

const std::vector<Command>& Commands() {
  static const std::vector<Command> commands = {
      {"simulate", "write a simulated calibration campaign (samples, segments, truth)",
       Concat({{{"out", kNewCampaign}, {"runs"}, {"seed"}},
               SimulatedCampaignFlags(),
               {{"gzip"},
                {"temperatures_c"},
                {"thermal_true_degree"},
                {"thermal_magnitude"},
                {"thermometer_noise_c"},
                {"ramp_c_per_min"},
                {"settle_from_c"},
                {"settle_tau_s"},
                {"overshoot"},
                {"thermometer_lag_s"},
                {"gyro_bias_tdot"},
                {"gyro_unit",
                 "unit of the gyro columns: rad/s | deg/s | deg/h | counts (through the nominal conversion; "
                 "increments: the unit times seconds); campaign.yaml says it"},
                {"acc_unit"},
                {"nominal_gyro_offset"},
                {"nominal_gyro_scale"},
                {"nominal_acc_offset"},
                {"nominal_acc_scale"}}}),
       &RunSimulate},
      {"calibrate", "calibrate every run of a campaign; REPORT.json and a table",
       Concat({{{"campaign", kCalibrateCampaign},
                {"out", "the REPORT.json to write (required; written only when every run succeeded)"},
                {"method"},
                {"iterations"},
                {"run", kCalibrateRun},
                {"pooled"},
                {"thermal_degree"},
                {"thermal_route"},
                {"thermal_tdot"},
                {"robust_loss"},
                {"model"},
                {"model_false_alarm"},
                {"strict"},
                {"convergence_csv"},
                {"quiet"},
                {"profile"},
                {"threads", kCalibrateThreads},
                {"cache_dir"},
                {"stream_min_mb"}},
               ClosedFormFlags(),
               SegmentationFlags()}),
       &RunCalibrate},
      {"segment",
       "find the statics and turns of each run in its samples; writes RUN/segments.found.csv (or --out)",
       Concat({{{"campaign", "the campaign folder whose runs to segment (required)"},
                {"run", kCalibrateRun},
                {"out",
                 "the segments.csv to write, one run only (default: RUN/segments.found.csv beside each run's "
                 "log; an existing segments.csv is never overwritten)"},
                {"cache_dir"}},
               SegmentationFlags()}),
       &RunSegment},
      {"apply", "correct raw samples with a calibration: x = A^-1 (y - b), A = diag(1 + k) M; writes a new imu.csv",
       {{"calibration", "the REPORT.json whose run corrects the samples (required)"},
        {"run", kReportRun},
        {"in"},
        {"in_units"},
        {"campaign",
         "the campaign whose campaign.yaml gives the units of --in when --calibration records none (an older "
         "REPORT.json)"},
        {"out", "the corrected imu.csv to write (required; not --in)"},
        {"out_units"},
        {"thermal"},
        {"allow_failed"},
        {"allow_extrapolation"}},
       &RunApply},
      {"report",
       "calibrate a campaign (joint) and write a self-contained report.html with figures into --out (a folder)",
       Concat({{{"campaign", kCalibrateCampaign},
                {"out",
                 "the report folder to write (required): report.html, figures/, REPORT.json and the CSVs the "
                 "figures come from; an existing folder is replaced only when it holds a report"},
                {"run", kCalibrateRun},
                {"iterations", "closed-form iterations of the cross-check (the paper uses 2)"},
                {"pooled"},
                {"thermal_degree",
                 "as calibrate's: every parameter a polynomial in temperature (1 | 2 | 3 | auto; 0: none); the "
                 "report then draws each parameter against temperature"},
                {"thermal_route"},
                {"thermal_tdot"},
                {"robust_loss"},
                {"model"},
                {"model_false_alarm"},
                {"strict"},
                {"study_csv"},
                {"consistency_csv"},
                {"python"},
                {"report_script"},
                {"threads", kCalibrateThreads},
                {"cache_dir"},
                {"stream_min_mb"}},
               ClosedFormFlags(),
               SegmentationFlags()}),
       &RunReportCommand},
      {"export",
       "write one run of a calibration as a Kalibr-style imu.yaml or a plain matrix-and-vector file",
       {{"calibration", "the REPORT.json whose run to export (required)"},
        {"run", kReportRun},
        {"format"},
        {"out", "the file to write (required): the imu.yaml (kalibr), the text file (matrix) or the CSV (thermal_table)"},
        {"temperatures_c", "thermal_table: the temperatures of its rows, degC, comma-separated (default: the runs')"},
        {"rostopic"},
        {"update_rate_hz"},
        {"acc_random_walk"},
        {"gyro_random_walk"},
        {"allow_failed"},
        {"allow_extrapolation", "thermal_table: --temperatures_c beyond the calibrated range (thermal.range_c) too"},
        {"noise_json",
         "kalibr: a NOISE.json of simucal noise whose white noise N and random walk K (each triad's largest axis; "
         "an unresolved K its 2-sigma upper bound, said in a comment) fill Kalibr's four noise keys; "
         "--acc/gyro_random_walk still win"},
        {"report_noise_density"}},
       &RunExport},
      {"summarize", "one CSV of every REPORT.json under a folder (a batch of campaigns), a row per run",
       {{"reports_dir"}, {"out", "the summary CSV to write (required)"}}, &RunSummarize},
      {"import-imutk", "write a campaign (handheld session) from imu_tk's accelerometer and gyro files",
       {{"acc"},
        {"gyro"},
        {"out", kNewCampaign},
        {"gravity_mps2",
         "measured local g, m/s^2 (imu_tk's test data: 9.81744); 0: WGS-84 normal gravity at --latitude_deg; "
         "give it, --latitude_deg, or both"},
        {"latitude_deg", "site latitude, deg, used only when given (give it, --gravity_mps2, or both)"},
        {"acc_counts_per_mps2"},
        {"gyro_counts_per_radps"},
        {"offset_counts"}},
       &RunImportImuTk},
      {"import-bag",
       "write a campaign (one run) from the sensor_msgs/Imu messages of a ROS 1 .bag or ROS 2 .db3 bag",
       {{"bag"},
        {"topic"},
        {"out", kNewCampaign},
        {"plan", "the plan.yaml the bench ran, copied into the campaign (default: none, a handheld session)"},
        {"latitude_deg", "site latitude, deg, used only when given (required with --plan; else give it, --gravity_mps2, or both)"},
        {"gravity_mps2", "measured local g, m/s^2 (0: WGS-84 normal gravity at --latitude_deg)"},
        {"height_m", "site height, m, used only when given (else campaign.yaml's default, 0)"}},
       &RunImportBag},
      {"consistency",
       "Monte Carlo of simulated campaigns: joint sigmas against the spread of its errors (NEES), "
       "joint against closed-form RMS errors, convergence of the closed-form iterations",
       Concat({{{"trials", "number of simulated campaigns"},
                {"seed", "random seed: campaign k is seeded from (seed, k); the same seed gives the same tables"},
                {"cf_iterations"},
                {"model", "the joint method's model (as for calibrate): paper, extended, auto or a list of groups"},
                {"model_false_alarm"},
                {"csv",
                 "also write the tables as CSV, with every campaign's normalised errors (for simucal report "
                 "--consistency_csv)"},
                {"threads", kStudyThreads}},
               SimulatedCampaignFlags()}),
       &RunConsistency},
      {"model-study",
       "Monte Carlo of --model auto: how often it keeps extended terms a unit has (at --present_sigmas of "
       "their sigma) and keeps terms a unit does not have",
       Concat({{{"trials", "number of trials (each simulates a campaign with the terms and one without)"},
                {"seed", "random seed: trial k is seeded from (seed, k)"},
                {"present_sigmas"},
                {"model_false_alarm"},
                {"threads", kStudyThreads}},
               SimulatedCampaignFlags()}),
       &RunModelStudy},
      {"study",
       "the paper's accuracy claims by simulation: relative errors of the closed-form methods after "
       "iterations 1 and 2 against the table's roughness, with the analytic prediction beside them",
       {{"roughnesses_deg"},
        {"methods"},
        {"trials", "simulated campaigns per roughness"},
        {"preset"},
        {"noise"},
        {"by_parameter"},
        {"seed", "random seed: campaign k is seeded from (seed, k); the same seed gives the same tables"},
        {"csv", "also write the tables as CSV (for simucal report --study_csv)"},
        {"threads", kStudyThreads}},
       &RunStudy},
      {"plan evaluate",
       "predicted 1-sigma of every parameter per method (joint CRB, sequential/scalar it1/it2) for a plan, "
       "a unit (--unit) and a table (--roughness_deg, --static_s, --turn_s); --monte_carlo N checks it",
       {{"unit"},
        {"plan", kDefaultPlan},
        {"roughness_deg", "the table's roughness: per-axis 1-sigma of each set-up attitude, deg, in (0, 10]"},
        {"static_s"},
        {"turn_s"},
        {"move_s", "duration of each move between set-ups, s (the bias instability's timeline)"},
        {"cf_trials"},
        {"monte_carlo"},
        {"model", "paper, or extended: also the extended terms' sigmas (joint CRB, white noise) with the 21 "
                  "estimated beside them"},
        {"out", "also write the prediction as JSON to this file"},
        {"temperatures_c",
         "also predict the thermal coefficients' sigmas for the plan soaked once at each of these temperatures, "
         "degC, comma-separated (white noise; the runs' route of calibrate --thermal_degree), or with "
         "--ramp_c_per_min each run's start temperature; and the worst 1-sigma of p(T) over their range"},
        {"ramp_c_per_min",
         "with --temperatures_c: each run ramps from its temperature at this rate, degC/min (one rate for every "
         "run, or one a run, comma-separated; simulate's meaning): the joint thermal problem's sigmas, each "
         "static and turn at its own temperature (calibrate --thermal_route joint); a swing too small for the "
         "degree is refused as calibrate refuses it"},
        {"thermal_degree",
         "with --temperatures_c: the polynomials' degree, 1 | 2 | 3 (default: what the temperatures support, at "
         "most 3)"},
        {"seed", "random seed of the simulated campaigns (the closed-form roughness part, --monte_carlo)"},
        {"noise_json",
         "a NOISE.json of simucal noise in place of unit.yaml's noise and bias_instability: N as ARW/VRW, "
         "the flicker floor B as a Gauss-Markov bias of 1.076 B with tau the floor's averaging time / 1.89 "
         "(docs/formats.md); unit.yaml may then leave noise out"},
        {"threads", "worker threads; the results do not depend on it"}},
       &RunPlanEvaluate},
      {"plan require",
       "the inverse problem: largest table roughness, shortest statics, longest turns that meet --target, "
       "per method, with the binding constraint",
       {{"unit"},
        {"target"},
        {"plan", "plan.yaml whose bench to find (default: the paper's nine attitudes and three series)"},
        {"turn_s", "duration of each turn while the statics are searched (with --temperatures_c: of the bench), s"},
        {"move_s", "duration of each move between set-ups, s (the bias instability's timeline)"},
        {"temperatures_c",
         "LOW,HIGH degC: instead, the smallest number of soaks equally spaced over this range (ends included) "
         "whose predicted 1-sigma of every targeted p(T) is within its target at every temperature of the range "
         "(201 points), at the bench of --plan, --roughness_deg, --static_s, --turn_s; printed with the check at "
         "that number and at one fewer"},
        {"thermal_degree", "with --temperatures_c (required there): the polynomials' degree, 1 | 2 | 3"},
        {"roughness_deg", "with --temperatures_c: the table's roughness, per-axis 1-sigma of each set-up, deg"},
        {"static_s", "with --temperatures_c: duration of each static, s"},
        {"cf_trials"},
        {"out", "also write the requirements as JSON to this file (not with --temperatures_c)"},
        {"seed", "random seed of the simulated campaigns (the closed-form roughness part)"},
        {"noise_json",
         "a NOISE.json of simucal noise in place of unit.yaml's noise and bias_instability: N as ARW/VRW, "
         "the flicker floor B as a Gauss-Markov bias of 1.076 B with tau the floor's averaging time / 1.89 "
         "(docs/formats.md); unit.yaml may then leave noise out"},
        {"threads", "worker threads; the results do not depend on it"}},
       &RunPlanRequire},
      {"plan make", "write a standard plan.yaml (--variant)",
       {{"variant"},
        {"out", "the plan.yaml to write (required)"},
        {"static_s", "--variant extended: the bench's static duration, s, for its time cost"},
        {"turn_s", "--variant extended: the bench's turn duration, s, for its time cost"},
        {"move_s", "--variant extended: the duration of each move between set-ups, s, for its time cost"}},
       &RunPlanMake},
      {"noise",
       "Allan deviation of a static log (--campaign DIR --run NAME, or --imu FILE) with its confidence band and "
       "the fit of quantization, white noise, bias instability, random walk, ramp; NOISE.json (--out), a table, "
       "--plot PNG; one streaming pass",
       {{"campaign", "the campaign folder whose run to analyse (or --imu)"},
        {"run", "the run of --campaign (required with --campaign)"},
        {"imu"},
        {"gyro_unit", "--imu: the gyro unit, rad/s, deg/s or deg/h (times s for increments)"},
        {"acc_unit", "--imu: the accelerometer unit, m/s^2 or g (times s for increments)"},
        {"from_s"},
        {"to_s"},
        {"max_tau_s"},
        {"taus_per_decade"},
        {"check_static"},
        {"static_window_s"},
        {"confidence_sigma"},
        {"out", "the NOISE.json to write (required)"},
        {"plot"},
        {"noise_plot_script"},
        {"python"},
        {"cache_dir"},
        {"threads", "2 or more: the log is read ahead on a second thread; the results do not depend on it"}},
       &RunNoise},
      {"simulate-static",
       "write a long static log with given noise terms (a campaign of one run, streamed to disk) for simucal noise",
       {{"out", kNewCampaign},
        {"duration_s"},
        {"rate_hz", "sample rate, Hz"},
        {"output"},
        {"seed", "random seed: the same seed gives byte-identical files"},
        {"gzip"},
        {"arw_deg_sqrt_h", "gyro angle random walk (white rate noise), deg/sqrt(h)"},
        {"vrw_mps_sqrt_h", "accelerometer velocity random walk (white noise), m/s/sqrt(h)"},
        {"gyro_bias_instability_deg_h"},
        {"acc_bias_instability_ug"},
        {"gyro_random_walk_deg_h_sqrt_h"},
        {"acc_random_walk_ug_sqrt_s"},
        {"gyro_quantization_arcsec"},
        {"acc_quantization_mm_s"},
        {"gyro_ramp_deg_h_h"},
        {"acc_ramp_ug_h"},
        {"flicker_tc_min_s"},
        {"flicker_tc_max_s"},
        {"flicker_per_decade"}},
       &RunSimulateStatic},
  };
  return commands;
}

std::vector<const Command*> GroupCommands(const std::string& group) {
  std::vector<const Command*> out;
  for (const Command& c : Commands()) {
    if (std::string(c.name).rfind(group + " ", 0) == 0) out.push_back(&c);
  }
  return out;
}

void PrintTopHelp() {
  std::printf(
      "simucal: calibration of strapdown IMUs on a rough turntable\n\n"
      "usage: simucal COMMAND [--flag=value ...]\n\ncommands:\n");
  for (const Command& c : Commands()) std::printf("  %-13s %s\n", c.name, c.summary);
  std::printf("\n'simucal COMMAND --help' lists the flags of a command with their units.\n");
}

void PrintGroupHelp(const std::string& group) {
  std::printf("usage: simucal %s SUBCOMMAND [--flag=value ...]\n\nsubcommands:\n", group.c_str());
  for (const Command* c : GroupCommands(group)) {
    std::printf("  %-9s %s\n", c->name + group.size() + 1, c->summary);
  }
  std::printf("\n'simucal %s SUBCOMMAND --help' lists the flags of a subcommand with their units.\n", group.c_str());
}

void PrintCommandHelp(const Command& command) {
  std::printf("usage: simucal %s [--flag=value ...]\n%s\n\nflags:\n", command.name, command.summary);
  for (const CommandFlag& flag : command.flags) {
    gflags::CommandLineFlagInfo f;
    CHECK(gflags::GetCommandLineFlagInfo(flag.name, &f)) << "command " << command.name << " lists no flag "
                                                         << flag.name;
    std::string default_value = f.default_value.empty() ? "\"\"" : f.default_value;
    // gflags prints a double with 17 digits (0.29999999999999999).
    if (f.type == "double") default_value = FormatShortest(std::strtod(f.default_value.c_str(), nullptr));
    std::printf("  --%s (%s, default %s)\n      %s\n", f.name.c_str(), f.type.c_str(), default_value.c_str(),
                flag.description != nullptr ? flag.description : f.description.c_str());
  }
}

std::vector<std::string> ForeignFlagsGiven(const Command& command) {
  std::vector<std::string> out;
  std::vector<gflags::CommandLineFlagInfo> flags;
  gflags::GetAllFlags(&flags);
  for (const gflags::CommandLineFlagInfo& f : flags) {
    if (f.is_default || f.filename.find("tools/") == std::string::npos) continue;
    const bool own = std::any_of(command.flags.begin(), command.flags.end(),
                                 [&](const CommandFlag& c) { return f.name == c.name; });
    if (!own) out.push_back(f.name);
  }
  return out;
}

}  // namespace simucal::tools
