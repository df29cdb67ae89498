// Automatic segmentation (issue 5 item 1): the statics and turns of a run
// found in its samples, so that segments.csv is optional.
//
// One pass cuts the samples into windows of about window_s. Each window
// has a sample scatter (the root of the summed per-axis variances of the
// single-sample rates) and a mean, for gyros and accelerometers. The
// quietest stretch of the log sets the noise levels: the quiet_percentile
// of each statistic over all windows (of the change of the mean between
// neighbouring windows, scaled to nominal windows). A window is at rest
// when its scatter is below scatter_factor times the quiet scatter, its
// mean differs from both neighbours' by less than mean_factor times the
// quiet change, and its gyro mean differs from the rest level of the
// current or last static by no more than that either (a turn at constant
// rate has steady means; the rest level itself changes with attitude by
// Earth rate, which rest_rate_allowance covers). A run of rest windows
// trimmed by settle_trim_s at each edge is a static when at least
// min_static_s remain.
//
// With a plan the statics are matched to it in order: each static step by
// its up direction (normalised mean accelerometer reading) against the
// programmed up; each rotation by the turn the gyros integrate between the
// two statics around it (rest level of the static before removed, Earth
// rate otherwise neglected), written in n with the programmed attitude of
// the static before levelled by its measured up, whose axis and angle must
// each be within turn_tolerance_deg of the programmed turn's. A rotation's
// interval is everything between its two statics' intervals, so it holds
// the whole motion. Moves between set-up statics are free motion.
//
// Units: the samples must be SI (gyros in rad/s or rad, accelerometers in
// m/s^2 or m/s, zero at zero), as LoadCampaign leaves them after
// converting raw units (src/data/sensor_units.h). The thresholds are
// relative to the quietest stretch, but their floor rest_rate_allowance is
// in rad/s, and the plan matching compares up directions (zero at zero)
// and turn angles (rad).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "src/data/campaign.h"
#include "src/plan/plan.h"

namespace simucal {

struct SegmentationOptions {
  double window_s = 0.5;          // length of a statistics window
  double quiet_percentile = 0.1;  // fraction of windows that defines the quietest stretch
  double scatter_factor = 4.0;    // rest: window sample scatter below this times the quiet level
  double mean_factor = 8.0;       // rest: window mean change below this times the quiet level
  // rad/s: the gyro thresholds' floor, above the change of Earth rate
  // between attitudes (2 x 7.3e-5).
  double rest_rate_allowance = 5e-4;
  // Floor of the accelerometer thresholds, relative to the measured |f| at rest.
  double acc_floor_rel = 1e-5;
  double min_static_s = 0.5;      // shortest static kept, after trimming
  double settle_trim_s = 1.0;     // cut from each edge of a rest stretch
  double up_tolerance_deg = 15.0;    // measured against programmed up
  double turn_tolerance_deg = 10.0;  // integrated against programmed turn
  // A gap of up to this many missing samples (against the median dt)
  // neither ends a rest stretch nor stops the integration of a turn (the
  // measurements tolerate or bridge it, MeasurementOptions); a longer one
  // does. The sample after a gap is never used.
  int max_gap_samples = 100;
  // A knock: motion inside a static of at most max_knock_s after which the
  // unit rests at the same level (gyro and accelerometer means within the
  // mean-change thresholds of those before it). kSplit: the static is cut
  // there, and with a plan its longer part is the step's (the other joins
  // the motion next to it, or is not used); kDownweight: the static is kept
  // whole and the knock (with settle_trim_s on each side) is left out of its
  // mean (FindKnocks, MeasurementOptions::excluded).
  enum class Knock { kSplit, kDownweight };
  Knock knock = Knock::kSplit;
  double max_knock_s = 2.0;  // a spike interrupts its window and both neighbours (3 x window_s)
};

// Noise levels of the quietest stretch (the quiet_percentile of each
// window statistic), SI rates (rad/s, m/s^2).
struct QuietLevels {
  double gyro_scatter = 0.0;  // sample scatter (root of the summed per-axis variances)
  double acc_scatter = 0.0;
  double gyro_change = 0.0;   // change of the window mean between neighbours, norm
  double acc_change = 0.0;
};

// What FindSegments saw, for summaries.
struct SegmentationSummary {
  int statics = 0;         // statics found in the samples
  int turns = 0;           // rotations matched (0 without a plan)
  double static_s = 0.0;   // total duration of the statics kept
  double trimmed_s = 0.0;  // total settling trimmed from their edges
  int windows = 0;
  double window_s = 0.0;   // as used (a whole number of samples)
  QuietLevels quiet;
  // What was decided about the log, for the report (knocks split or kept).
  std::vector<std::string> notes;
};

// The segments of a run found in its samples. With a plan: one row per
// plan step, in plan order; a disagreement between the log and the plan (a
// missing attitude, an extra move, a turn the wrong way, a static whose up
// is not the programmed one) throws InputError naming imu_path, the step,
// the time in the log and why. Without a plan (handheld session): every
// static found, ids H01, H02, ..., no rotations.
Segments FindSegments(const ImuLog& log, const Plan* plan, const SegmentationOptions& options,
                      const std::string& imu_path, SegmentationSummary* summary = nullptr);

// What FindSegments found even where the log and the plan disagree (for
// `simucal segment`, which writes it for the user to edit).
struct FoundSegments {
  // The rows matched to the plan up to the disagreement; after it, every
  // static found in the log that is not matched, named foundNN (NN its
  // 1-based index among all statics found), the first of them carrying the
  // disagreement as its comment.
  Segments segments;
  std::string disagreement;  // the error FindSegments throws; "" when the log matches the plan
  size_t matched_rows = 0;   // rows[0, matched_rows) are plan steps
};
// FindSegments without throwing for a disagreement with the plan (other
// errors, such as no static in the log at all, still throw).
FoundSegments FindSegmentsOrDisagreement(const ImuLog& log, const Plan* plan, const SegmentationOptions& options,
                                         const std::string& imu_path, SegmentationSummary* summary = nullptr);

// A knock inside a static of `segments` (Knock::kDownweight): the interval
// (t0, t1] to leave out of its mean, its motion widened by settle_trim_s on
// each side, and a sentence for the report.
struct KnockFound {
  std::string step;
  double t0 = 0.0, t1 = 0.0;
  std::string note;
};
// The knocks inside the statics of `segments` (the plan's static steps, or
// every row without a plan). Motion longer than max_knock_s is not a knock
// (CheckGivenSegments refuses it).
std::vector<KnockFound> FindKnocks(const ImuLog& log, const Segments& segments, const Plan* plan,
                                   const SegmentationOptions& options, const std::string& imu_path);

// Checks given segments against the samples: motion inside a static step's
// interval throws InputError naming segments_path, the row's line, the step
// and the time of the motion (with Knock::kDownweight, not a knock).
// Without a plan (a handheld session) every row is a static, and a motion
// inside one is a turn mistaken for a static.
void CheckGivenSegments(const ImuLog& log, const Segments& given, const Plan* plan,
                        const SegmentationOptions& options, const std::string& segments_path);

}  // namespace simucal
