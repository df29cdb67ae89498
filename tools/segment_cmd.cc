// simucal segment: finds the statics and turns of each run in its samples
// (src/data/segmentation.h) and writes them as a segments.csv.
#include <cstdio>
#include <string>
#include <vector>

#include <gflags/gflags.h>

#include "src/base/error.h"
#include "src/data/io/campaign_io.h"
#include "src/data/io/file_util.h"
#include "src/data/measurements.h"
#include "src/data/segmentation.h"
#include "src/data/sensor_units.h"
#include "tools/commands.h"

DEFINE_double(seg_window_s, simucal::SegmentationOptions{}.window_s,
              "segmentation: length of a statistics window, s");
DEFINE_double(seg_quiet_percentile, simucal::SegmentationOptions{}.quiet_percentile,
              "segmentation: fraction of windows that defines the quietest stretch (its noise levels)");
DEFINE_double(seg_scatter_factor, simucal::SegmentationOptions{}.scatter_factor,
              "segmentation: rest when a window's sample scatter is below this times the quiet level");
DEFINE_double(seg_mean_factor, simucal::SegmentationOptions{}.mean_factor,
              "segmentation: rest when a window's mean changes by less than this times the quiet level");
DEFINE_double(seg_rest_rate_allowance, simucal::SegmentationOptions{}.rest_rate_allowance,
              "segmentation: floor of the gyro thresholds, rad/s (covers Earth-rate changes between attitudes)");
DEFINE_double(seg_acc_floor_rel, simucal::SegmentationOptions{}.acc_floor_rel,
              "segmentation: floor of the accelerometer thresholds, relative to |f| at rest");
DEFINE_double(seg_min_static_s, simucal::SegmentationOptions{}.min_static_s,
              "segmentation: shortest static kept after trimming, s");
DEFINE_double(seg_settle_trim_s, simucal::SegmentationOptions{}.settle_trim_s,
              "segmentation: settling cut from each edge of a rest stretch, s");
DEFINE_double(seg_up_tolerance_deg, simucal::SegmentationOptions{}.up_tolerance_deg,
              "segmentation: measured up against the programmed up, deg");
DEFINE_double(seg_turn_tolerance_deg, simucal::SegmentationOptions{}.turn_tolerance_deg,
              "segmentation: integrated turn against the programmed turn, deg");

DEFINE_string(knock, "split",
              "a knock inside a static (motion of at most --seg_max_knock_s, then rest at the same level): split "
              "(the static is cut there; with a plan its longest part is the step's) | downweight (the static "
              "kept whole, the knock and --seg_settle_trim_s around it left out of its mean)");
DEFINE_double(seg_max_knock_s, simucal::SegmentationOptions{}.max_knock_s,
              "segmentation: the longest interruption of a rest that is a knock, s (a spike interrupts about "
              "three windows of --seg_window_s)");
DEFINE_int32(max_static_gap_samples, simucal::MeasurementOptions{}.max_static_gap_samples,
             "missing samples a gap inside a static may lose; the mean uses the samples there (more: an error)");
DEFINE_int32(max_turn_gap_samples, simucal::MeasurementOptions{}.max_turn_gap_samples,
             "missing samples a gap inside a turn of rate samples may lose; bridged by interpolating the rate, "
             "with an error bound on the angle (increment logs: any gap inside a turn is an error)");

DECLARE_string(campaign);
DECLARE_string(out);
DECLARE_string(run);

namespace simucal::tools {

SegmentationOptions SegmentationOptionsFromFlags() {
  SegmentationOptions o;
  o.window_s = FLAGS_seg_window_s;
  o.quiet_percentile = FLAGS_seg_quiet_percentile;
  o.scatter_factor = FLAGS_seg_scatter_factor;
  o.mean_factor = FLAGS_seg_mean_factor;
  o.rest_rate_allowance = FLAGS_seg_rest_rate_allowance;
  o.acc_floor_rel = FLAGS_seg_acc_floor_rel;
  o.min_static_s = FLAGS_seg_min_static_s;
  o.settle_trim_s = FLAGS_seg_settle_trim_s;
  o.up_tolerance_deg = FLAGS_seg_up_tolerance_deg;
  o.turn_tolerance_deg = FLAGS_seg_turn_tolerance_deg;
  o.max_gap_samples = FLAGS_max_static_gap_samples;
  o.max_knock_s = FLAGS_seg_max_knock_s;
  if (FLAGS_knock == "downweight") {
    o.knock = SegmentationOptions::Knock::kDownweight;
  } else if (FLAGS_knock != "split") {
    throw InputError("--knock must be split or downweight, not '" + FLAGS_knock + "'");
  }
  return o;
}

MeasurementOptions MeasurementOptionsFromFlags() {
  if (FLAGS_max_static_gap_samples < 0 || FLAGS_max_turn_gap_samples < 0) {
    throw InputError("--max_static_gap_samples and --max_turn_gap_samples must not be negative");
  }
  MeasurementOptions m;
  m.max_static_gap_samples = FLAGS_max_static_gap_samples;
  m.max_turn_gap_samples = FLAGS_max_turn_gap_samples;
  return m;
}

namespace {

struct RunResult {
  const RunData* run = nullptr;
  std::string out_path;
  FoundSegments found;
  SegmentationSummary summary;
  std::string given_check;  // what checking the run's own segments.csv found ("" when none)
};

}  // namespace

int RunSegment() {
  if (FLAGS_campaign.empty()) throw InputError("--campaign is required (the campaign folder)");
  const Campaign campaign = LoadCampaignFromFlags();
  const SegmentationOptions options = SegmentationOptionsFromFlags();
  const Plan* plan = campaign.plan ? &*campaign.plan : nullptr;

  const std::vector<const RunData*> runs = SelectRuns(campaign, FLAGS_run);
  if (!FLAGS_out.empty() && runs.size() != 1) {
    throw InputError("--out is only valid with one run (choose it with --run)");
  }

  // Everything is found before anything is written: no partial output.
  std::vector<RunResult> results;
  for (const RunData* run : runs) {
    RunResult r;
    r.run = run;
    const std::string run_dir = JoinPath(FLAGS_campaign, run->name);
    r.out_path = FLAGS_out.empty() ? JoinPath(run_dir, "segments.found.csv") : FLAGS_out;
    const std::string name = r.out_path.substr(r.out_path.find_last_of('/') + 1);
    if (name == "segments.csv" && PathExists(r.out_path)) {
      throw InputError(r.out_path, 0, "exists: simucal segment does not overwrite a segments.csv (choose another --out)");
    }
    CheckPlausibleLogUnits(run->log, plan, campaign.site, run->imu_path, campaign.config.Units());  // the thresholds are in SI
    r.found = FindSegmentsOrDisagreement(run->log, plan, options, run->imu_path, &r.summary);
    if (r.found.disagreement.empty() && options.knock == SegmentationOptions::Knock::kDownweight) {
      // Each knock left out of a mean, said on its static's row.
      for (const KnockFound& k : FindKnocks(run->log, r.found.segments, plan, options, run->imu_path)) {
        for (Segment& row : r.found.segments.rows) {
          if (row.step == k.step) row.comment += (row.comment.empty() ? "" : "\n") + k.note;
        }
        r.summary.notes.push_back(k.note);
      }
    }
    if (run->segments && plan != nullptr) {
      const std::string given_path = JoinPath(run_dir, "segments.csv");
      try {
        CheckGivenSegments(run->log, *run->segments, plan, options, given_path);
        r.given_check = "given segments.csv: no motion inside its statics";
      } catch (const InputError& e) {
        r.given_check = std::string("given ") + e.what();
      }
    }
    results.push_back(std::move(r));
  }

  std::string disagreements;
  for (const RunResult& r : results) {
    WriteSegmentsCsv(r.found.segments, r.out_path);
    const SegmentationSummary& s = r.summary;
    std::printf("%s: %d statics found (%.1f s kept, %.1f s of settling trimmed), %d turns matched%s\n",
                r.run->name.c_str(), s.statics, s.static_s, s.trimmed_s, s.turns,
                plan == nullptr ? " (no plan: handheld statics H01..)" : "");
    std::printf("  quietest %.0f %% of %d windows of %.3g s: sample scatter gyro %.3g rad/s, acc %.3g m/s^2; "
                "window-mean change gyro %.3g rad/s, acc %.3g m/s^2\n",
                100.0 * options.quiet_percentile, s.windows, s.window_s, s.quiet.gyro_scatter,
                s.quiet.acc_scatter, s.quiet.gyro_change, s.quiet.acc_change);
    if (!r.given_check.empty()) std::printf("  %s\n", r.given_check.c_str());
    for (const std::string& note : s.notes) std::printf("  note: %s\n", note.c_str());
    std::printf("  wrote %s\n", r.out_path.c_str());
    if (!r.found.disagreement.empty()) {
      std::printf("  the log and plan.yaml disagree: %zu steps matched; the statics found after them are rows "
                  "foundNN, marked in the file, for editing\n",
                  r.found.matched_rows);
      disagreements += (disagreements.empty() ? "" : "; ") + r.found.disagreement + " (wrote what was found to " +
                       r.out_path + ", marked where it disagrees, to edit into segments.csv)";
    }
  }
  if (!disagreements.empty()) throw InputError(disagreements);
  return 0;
}

}  // namespace simucal::tools
