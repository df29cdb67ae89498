#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include <gflags/gflags.h>

#include "tools/commands.h"

namespace simucal::tools {

namespace {

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

const std::vector<Command>& Commands() {
  static const std::vector<Command> commands = {
      {"simulate", "write a simulated calibration campaign (samples, segments, truth)",
       "simulate_cmd.cc", {"out"}, &RunSimulate},
      {"calibrate", "calibrate every run of a campaign; REPORT.json and a table",
       "calibrate_cmd.cc",
       {"campaign", "out", "threads", "run", "cache_dir", "seg_window_s", "seg_quiet_percentile", "seg_scatter_factor",
        "seg_mean_factor", "seg_rest_rate_allowance", "seg_acc_floor_rel", "seg_min_static_s", "seg_settle_trim_s",
        "seg_up_tolerance_deg", "seg_turn_tolerance_deg", "knock", "seg_max_knock_s", "max_static_gap_samples",
        "max_turn_gap_samples"},
       &RunCalibrate},
      {"segment",
       "find the statics and turns of each run in its samples; writes RUN/segments.found.csv (or --out)",
       "segment_cmd.cc", {"campaign", "out", "run", "cache_dir"}, &RunSegment},
      {"apply", "correct raw samples with a calibration: x = A^-1 (y - b), A = diag(1 + k) M; writes a new imu.csv",
       "apply_cmd.cc", {"calibration", "out", "run", "campaign"}, &RunApply},
      {"report",
       "calibrate a campaign (joint) and write a self-contained report.html with figures into --out (a folder)",
       "report_cmd.cc",
       {"campaign", "out", "run", "threads", "iterations", "robust_loss", "pooled", "cache_dir"},
       &RunReportCommand},
      {"export", "write one run of a calibration as a Kalibr-style imu.yaml or a plain matrix-and-vector file",
       "export_cmd.cc", {"calibration", "out", "run"}, &RunExport},
      {"summarize", "one CSV of every REPORT.json under a folder (a batch of campaigns), a row per run",
       "summarize_cmd.cc", {"out"}, &RunSummarize},
      {"import-imutk", "write a campaign (handheld session) from imu_tk's accelerometer and gyro files",
       "import_cmd.cc", {"out", "latitude_deg", "gravity_mps2"}, &RunImportImuTk},
      {"consistency",
       "Monte Carlo of simulated campaigns: joint sigmas against the spread of its errors (NEES), "
       "joint against closed-form RMS errors, convergence of the closed-form iterations",
       "consistency_cmd.cc",
       {"seed", "preset", "plan", "roughness_deg", "turn_axis_roughness_deg", "turn_angle_rel", "rate_hz",
        "output", "static_s", "turn_s", "move_s", "pad_s", "arw_deg_sqrt_h", "vrw_mps_sqrt_h", "noise_free",
        "latitude_deg", "height_m", "gravity_mps2", "threads", "trials", "csv"},
       &RunConsistency},
      {"study",
       "the paper's accuracy claims by simulation: relative errors of the closed-form methods after "
       "iterations 1 and 2 against the table's roughness, with the analytic prediction beside them",
       "study_cmd.cc", {"trials", "threads", "csv", "seed", "preset"}, &RunStudy},
      {"plan evaluate",
       "predicted 1-sigma of every parameter per method (joint CRB, sequential/scalar it1/it2) for a plan, "
       "a unit (--unit) and a table (--roughness_deg, --static_s, --turn_s); --monte_carlo N checks it",
       "plan_cmd.cc", {"plan", "roughness_deg", "static_s", "turn_s", "move_s", "out", "threads", "seed"},
       &RunPlanEvaluate},
      {"plan require",
       "the inverse problem: largest table roughness, shortest statics, longest turns that meet --target, "
       "per method, with the binding constraint",
       "plan_cmd.cc", {"plan", "turn_s", "move_s", "out", "threads", "seed"}, &RunPlanRequire},
      {"plan make", "write a standard plan.yaml (--variant)", "plan_cmd.cc", {"out"}, &RunPlanMake},
  };
  return commands;
}

void PrintTopHelp() {
  std::printf(
      "simucal: calibration of strapdown IMUs on a rough turntable\n\n"
      "usage: simucal COMMAND [--flag=value ...]\n\ncommands:\n");
  for (const Command& c : Commands()) std::printf("  %-13s %s\n", c.name, c.summary);
  std::printf("\n'simucal COMMAND --help' lists the flags of a command with their units.\n");
}

void PrintCommandHelp(const Command& command) {
  std::printf("usage: simucal %s [--flag=value ...]\n%s\n\nflags:\n", command.name, command.summary);
  std::vector<gflags::CommandLineFlagInfo> flags;
  gflags::GetAllFlags(&flags);
  for (const auto& f : flags) {
    const bool shared = std::find(command.shared_flags.begin(), command.shared_flags.end(), f.name) !=
                        command.shared_flags.end();
    if (!shared && !EndsWith(f.filename, command.source_file)) continue;
    std::printf("  --%s (%s, default %s)\n      %s\n", f.name.c_str(), f.type.c_str(),
                f.default_value.empty() ? "\"\"" : f.default_value.c_str(), f.description.c_str());
  }
}

}  // namespace simucal::tools
