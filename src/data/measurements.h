// From a run's samples and segments to the measurements the methods use:
// per static the mean rate and specific force (and their sample scatter),
// per turn the raw increments through it. Sample semantics of the
// contract: sample i stands for (t[i-1], t[i]] and belongs to a step when
// t_start < t[i] <= t_end; sample 0 is never used; the first sample after
// a gap (dt over 1.5 times the run's median dt) is not used.
//
// Imperfect logs (MeasurementOptions): a gap inside a static of up to
// max_static_gap_samples missing samples is tolerated (the mean uses the
// samples there); inside a turn of rate samples a gap of up to
// max_turn_gap_samples is bridged by interpolating the rate linearly from
// the sample before the gap to the one after it, with an error bound on
// the turn angle of half the rate change across the gap times its length
// (exact when the rate moves monotonically in between); a gap inside a
// turn of increment samples is an error (the angle it held is lost), as is
// any longer gap. What was tolerated or bridged is said in
// RunMeasurements::notes.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "src/data/campaign.h"
#include "src/data/log_temperature.h"
#include "src/data/io/campaign_io.h"
#include "src/plan/plan.h"

namespace simucal {

struct StaticMeasurement {
  std::string id;
  int step = -1;                 // index in the plan (-1: handheld)
  double t_start = 0.0, t_end = 0.0;
  double duration_s = 0.0;       // sum of the used samples' dt
  int samples = 0;
  Vec3<double> gyro_radps = Vec3<double>::Zero();  // mean rate, raw sensor output
  Vec3<double> acc_mps2 = Vec3<double>::Zero();    // mean specific force, raw
  // Scatter (1-sigma) of the single-sample rates about the mean: the white
  // noise at this sample rate.
  Vec3<double> gyro_sample_sigma_radps = Vec3<double>::Zero();
  Vec3<double> acc_sample_sigma_mps2 = Vec3<double>::Zero();
  double mean_dt_s = 0.0;
  // White-noise densities per axis from the scatter of block means
  // (kNoiseBlockS, at least kMinNoiseBlocks a static), rad/sqrt(s) and
  // m/s/sqrt(s): sd(block means) sqrt(block duration), with noise_blocks - 1
  // degrees of freedom. noise_blocks 0: fewer samples than blocks. Single
  // samples would understate a filtered or oversampled output by the square
  // root of its oversampling factor (its samples are correlated); means over
  // 1 s are not, unless the output is filtered over a second or more.
  Vec3<double> gyro_density_rad_sqrt_s = Vec3<double>::Zero();
  Vec3<double> acc_density_mps_sqrt_s = Vec3<double>::Zero();
  int noise_blocks = 0;
  // Mean temperature of each triad over the used samples (weighted by dt),
  // degC; absent when the log has no thermometer column.
  std::optional<double> temp_gyro_c, temp_acc_c;
};

// The blocks of the noise measurement: about this long (s), ...
constexpr double kNoiseBlockS = 1.0;
// ... and at least this many a static (a shorter static is cut into this
// many shorter blocks).
constexpr int kMinNoiseBlocks = 10;

struct TurnMeasurement {
  std::string id;
  int step = -1;
  int static_before = -1, static_after = -1;  // indices into RunMeasurements::statics
  std::vector<Vec3<double>> dtheta;  // raw gyro increments, rad
  std::vector<Vec3<double>> dv;      // raw accelerometer increments, m/s
  std::vector<double> dt_s;
  double duration_s = 0.0;
  double t_start = 0.0, t_end = 0.0;  // the samples' span (t[first - 1], t[last]]
  // Mean temperature of each triad over the turn's samples (weighted by
  // dt), degC; absent when the log has no thermometer column.
  std::optional<double> temp_gyro_c, temp_acc_c;
  // Rate samples: the 1-sigma of the turn angle's error (rad, about any
  // axis) from the scatter of the sample times (TimingSigmaRad); 0 for
  // increment samples, whose sum holds the angle whatever their stamps.
  double timing_sigma_rad = 0.0;
};

// A rate sample's increment is its rate times its interval, so a stamp e_i
// off the regular sampling moves the turn angle by sum_i w_i (e_i - e_i-1)
// = -sum_i e_i (w_i+1 - w_i) (w_0 = w_n+1 = 0): for stamps scattered
// independently by s_e (receive-time stamps, quantised clocks), an error
// of s_e * sqrt(sum_i |w_i+1 - w_i|^2), which the white noise does not
// hold (+-2.2 ms at 50 Hz moved gyro scale factors 8 sigma, verdict ok).
// s_e from the turn's own intervals: dt_i - median = e_i - e_i-1, whose
// variance is 2 s_e^2. Samples taken at irregular instants but stamped
// right make it an overestimate (conservative). 0 with regular stamps
// (below 1 ns RMS).
double TimingSigmaRad(const TurnMeasurement& turn, double median_dt_s);

struct RunMeasurements {
  std::vector<StaticMeasurement> statics;  // in plan order
  std::vector<TurnMeasurement> turns;      // in plan order
  double median_dt_s = 0.0;
  // The log's span (t[0], t[last]]: the truth of a run is the in-run mean
  // over it, the reference of the bias instability's summaries.
  double t_begin_s = 0.0, t_end_s = 0.0;
  size_t log_samples = 0;  // the log's samples (with sample 0)
  // What the extraction tolerated (gaps, bridges, samples left out), for
  // the report: one line each.
  std::vector<std::string> notes;
  // A streamed log's thermometers in brief (ExtractMeasurementsStreamed, a
  // log with a temperature column; the thermal fit's inputs, with each
  // static's and turn's slope); absent otherwise (a log in memory has them:
  // LogTemperatureOf).
  std::optional<LogTemperature> temperature;

  // Index into statics of a plan step, or -1.
  int StaticOfStep(int step) const;
};

double MedianDt(const ImuLog& log);

// How imperfect logs are measured (see the top of this file).
struct MeasurementOptions {
  int max_static_gap_samples = 100;  // per gap inside a static
  int max_turn_gap_samples = 5;      // per gap inside a turn of rate samples
  // Intervals (t0, t1] whose samples are left out of the statics' means
  // (knocks found by FindKnocks, for --knock downweight).
  std::vector<std::pair<double, double>> excluded;
};

// The samples a gap of dt lost, against the median interval.
int MissingSamples(double dt_s, double median_dt_s);

// All steps of the plan, using segments; imu_path names the file in errors.
RunMeasurements ExtractMeasurements(const ImuLog& log, const Segments& segments, const Plan& plan,
                                    const std::string& imu_path, const MeasurementOptions& options = {});

// ExtractMeasurements of a log too long to hold (issue 17, long logs;
// stream: e.g. RunData::stream): the
// same measurements, notes and errors, the samples streamed several times
// (the span, median interval and channel extremes; the statics' sums and
// the turns' samples; the statics' sample scatter and noise blocks; the
// blocks' scatter; with more than 256 distinct intervals four more for the
// median), keeping only the turns' samples and a few numbers a step: memory
// independent of the length of the log and of its statics.
RunMeasurements ExtractMeasurementsStreamed(const SampleStream& stream, OutputKind kind, const Segments& segments,
                                            const Plan& plan, const std::string& imu_path,
                                            const MeasurementOptions& options = {});

// A handheld session (no plan): the statics of `segments` in time order,
// and between each pair of consecutive statics the motion that links them
// as a "turn" (skipped, with its statics kept, when a gap interrupts it).
RunMeasurements ExtractHandheld(const ImuLog& log, const Segments& segments, const std::string& imu_path,
                                const MeasurementOptions& options = {});

// One static over (t_start, t_end]; what it tolerated (gaps, samples left
// out) is appended to notes when given.
StaticMeasurement MeasureStatic(const ImuLog& log, double t_start, double t_end, double median_dt_s,
                                const std::string& id, const std::string& imu_path,
                                const MeasurementOptions& options = {}, std::vector<std::string>* notes = nullptr);

}  // namespace simucal
