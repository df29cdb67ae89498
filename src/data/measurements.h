// From a run's samples and segments to the measurements the methods use:
// per static the mean rate and specific force (and their sample scatter),
// per turn the raw increments through it. Sample semantics of the
// contract: sample i stands for (t[i-1], t[i]] and belongs to a step when
// t_start < t[i] <= t_end; sample 0 is never used; a gap (dt over 1.5 times
// the run's median dt) inside a step is an error, and the first sample
// after a gap between steps is not used.
#pragma once

#include <string>
#include <vector>

#include "src/data/campaign.h"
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
};

struct RunMeasurements {
  std::vector<StaticMeasurement> statics;  // in plan order
  std::vector<TurnMeasurement> turns;      // in plan order
  double median_dt_s = 0.0;
  // The log's span (t[0], t[last]]: the truth of a run is the in-run mean
  // over it, the reference of the bias instability's summaries.
  double t_begin_s = 0.0, t_end_s = 0.0;

  // Index into statics of a plan step, or -1.
  int StaticOfStep(int step) const;
};

double MedianDt(const ImuLog& log);

// All steps of the plan, using segments; imu_path names the file in errors.
RunMeasurements ExtractMeasurements(const ImuLog& log, const Segments& segments, const Plan& plan,
                                    const std::string& imu_path);

// A handheld session (no plan): the statics of `segments` in time order,
// and between each pair of consecutive statics the motion that links them
// as a "turn" (skipped, with its statics kept, when a gap interrupts it).
RunMeasurements ExtractHandheld(const ImuLog& log, const Segments& segments, const std::string& imu_path);

// One static over (t_start, t_end].
StaticMeasurement MeasureStatic(const ImuLog& log, double t_start, double t_end, double median_dt_s,
                                const std::string& id, const std::string& imu_path);

}  // namespace simucal
