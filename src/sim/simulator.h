// The bench simulator: whole runs of raw samples as a real turntable
// produces them (issue 2, method.md sections 2-4).
//
// Truth, table errors and noise come from independent seeded streams.
// Each set-up static is the programmed attitude turned by a random small
// rotation in n (per-axis 1-sigma roughness); a turn is about the
// programmed geographic axis turned by a smaller random rotation, by the
// programmed angle times (1 + relative error), so the static after it is the
// rotated static before it. Motions (turns and the moves between set-ups)
// follow the profile of src/model/turn_profile.h, rate zero at both ends. The unit senses omega_b = L^T (axis theta' + Omega_n) and
// f_b = L^T (0, g, 0); an increment is the exact integral over its sample
// interval (closed form for the table rate, Gauss-Legendre inside the
// interval for the rest), a rate is the increment over dt.
//
// The extended terms (src/model/extended_model.h), when any is simulated:
// every sample is the integral of the extended model's readings over its
// interval (the gyros' shifted by the time offset), by the same
// Gauss-Legendre rule, with the instrument origin on every turn axis (the
// table's centre), so the origin stays at rest and senses L^T (0, g, 0);
// the accelerometers at their lever arms sense the turn's centripetal and
// tangential accelerations. Without them the paper's closed-form path runs,
// byte for byte as before.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "src/data/campaign.h"
#include "src/data/grade.h"
#include "src/plan/plan.h"
#include "src/plan/plan_make.h"
#include "src/sim/random.h"

namespace simucal {

// 1-sigma magnitudes of the extended terms, SI; 0: the term is not
// simulated. Each entry of a group is drawn once per campaign (the unit's,
// the same in every run) from its own seeded stream.
struct MotionProfiles;  // simulator.cc; built by MakeMotionProfiles

struct ExtendedTermMagnitudes {
  double gsens_radps_per_mps2 = 0.0;  // each G_ij
  double acc_k2_per_mps2 = 0.0;       // each k2_i
  double acc_lever_m = 0.0;           // each component of each lever arm
  double time_offset_s = 0.0;         // tau

  bool Any() const;
};

struct SimulatorOptions {
  std::string preset = "nav";
  int runs = 1;
  uint64_t seed = 1;
  double rate_hz = 100.0;
  OutputKind output = OutputKind::kIncrement;
  // The units the log is written in (campaign.yaml imu.gyro_unit, acc_unit,
  // nominal): SI, deg/s, deg/h, g, or counts through the nominal
  // conversion (raw = si scale + offset; counts are not rounded). The truth
  // stays SI, the deviations from the nominal conversion.
  std::string gyro_unit = "rad/s";
  std::string acc_unit = "m/s^2";
  std::optional<NominalConversion> nominal;  // required for counts
  double static_s = 60.0;
  double turn_s = 20.0;
  double move_s = 10.0;
  double pad_s = 0.5;  // rest between a static and the motion next to it
  // Table: per-axis 1-sigma of each set-up attitude; turn axes (default a
  // third of it) and relative turn angle error.
  double roughness_deg = 1.5;
  std::optional<double> turn_axis_roughness_deg;
  double turn_angle_rel = 0.002;
  // Noise and magnitudes default to the preset's.
  std::optional<NoiseSpec> noise;
  std::optional<ExpectedMagnitudes> magnitudes;
  // Run-to-run spread as a fraction of each group's magnitude.
  double spread_bias = 0.3;
  double spread_other = 0.05;
  // First-order Gauss-Markov bias instability (0: off), stationary 1-sigma.
  double bias_instability_acc_mps2 = 0.0;
  double bias_instability_gyro_radps = 0.0;
  double bias_tau_s = 300.0;
  // Site; gravity defaults to WGS-84 normal gravity.
  double latitude_deg = 56.84;
  double height_m = 270.0;
  std::optional<double> gravity_mps2;
  Plan plan = DefaultPlan();
  // Thermal (issue 17): each run's soak temperature, degC, one a run
  // (empty: no thermal model and no thermometer column). The unit's
  // systematic parameters are then its values at T0 = ThermalReferenceC of
  // these, and each parameter moves with temperature by a true polynomial
  // of thermal_degree whose coefficient c_k is drawn normal with 1-sigma
  // thermal_magnitude * (its group's magnitude) / kThermalSpanC^k: each
  // term moves it by about thermal_magnitude times its magnitude at
  // kThermalSpanC from T0. The thermometer (imu.csv temp_c) reads the soak
  // temperature with white noise of thermometer_noise_c.
  std::vector<double> temperatures_c;
  double thermal_magnitude = 1.0;
  int thermal_degree = 3;
  double thermometer_noise_c = 0.05;
  // Temperature inside a run (the chamber's profile; all off: a soak at
  // the run's temperature, exactly as before). The sensor's temperature
  // T(t), t from the run's first sample, is the run's temperature plus
  //   ramp: ramp_c_per_min[run] * t / 60 (one rate for every run, or one a run);
  //   settling from settle_from_c: (settle_from_c - T_run) e^(-t/tau) for a
  //   first-order chamber (overshoot 0), or with overshoot in (0, 1) the
  //   second-order response (settle_from_c - T_run) e^(-t/tau) (cos wt +
  //   sin wt / (w tau)), w tau = pi / ln(1/overshoot), whose first swing past
  //   the target is overshoot times the step;
  // the parameters follow T(t) sample by sample (SensorTemperature). The
  // thermometer reads T through a first-order lag of thermometer_lag_s
  // (0: none), starting settled, plus its noise.
  std::vector<double> ramp_c_per_min;
  std::optional<double> settle_from_c;
  double settle_tau_s = 600.0;
  double overshoot = 0.0;
  double thermometer_lag_s = 0.0;
  // 1-sigma of each axis's true gyro_bias_i_tdot (rad/s per degC/s): the
  // gyro biases move by it times dT/dt (src/model/thermal.h). 0: none.
  double gyro_bias_tdot = 0.0;
  // The unit's systematic parameters; drawn from the magnitudes when absent.
  std::optional<Params> systematic;
  // Extended terms: drawn from these magnitudes, or exactly `extended`
  // (its groups marked modelled) when given.
  ExtendedTermMagnitudes extended_magnitudes;
  std::optional<Extended> extended;
  // The truth, the realised table and the segments only: no samples, the
  // log stays empty (the same draws as with samples, which come from
  // streams of their own). For what needs no samples: the analytic
  // relations, a campaign's timeline. Not with bias instability, whose
  // in-run mean is part of the truth.
  bool truth_only = false;
  // How the samples' white noise is drawn (src/sim/random.h): Box-Muller,
  // the stream of every written campaign, or the ziggurat, the same
  // distribution for Monte Carlo trials that are never written
  // (consistency). The truth, the table and the bias walk draw as before.
  NormalMethod white_noise = NormalMethod::kBoxMuller;
  // For trials never written (consistency, issue 18): the motion profile's
  // values at each sample of the timeline, shared by every trial of the same
  // plan, rate and durations (MakeMotionProfiles), and each motion sample's
  // Gauss-Legendre nodes read as one sincos at the sample's middle turned by
  // the nodes' small offsets (a series exact to rounding): the same
  // increments to 1e-16 of them, a sixth of the sines. Null: every written
  // campaign's per-sample evaluation, byte for byte.
  std::shared_ptr<const MotionProfiles> motion_profiles;
};

struct SimulatedRun {
  std::string name;
  RunTruth truth;  // parameters (in-run means) and realised static attitudes
  ImuLog log;      // in the options' units (gyro_unit, acc_unit, nominal)
  Segments segments;
  double t_first_s = 0.0, t_last_s = 0.0;  // the log's first and last time stamps (also with truth_only)
};

struct SimulatedCampaign {
  CampaignConfig config;
  Plan plan;
  std::vector<SimulatedRun> runs;
  Site site;
  std::optional<ThermalParams> thermal;  // with SimulatorOptions::temperatures_c

  Truth MakeTruth() const;
};

// The temperature span of SimulatorOptions::thermal_magnitude, degC.
constexpr double kThermalSpanC = 50.0;

// The sensor's temperature and its rate (degC, degC/s) at time t_s from
// the run's first sample, by SimulatorOptions' profile (a thermal campaign).
struct SensorTemperature {
  double temp_c = 0.0;
  double rate_c_per_s = 0.0;
};
SensorTemperature SensorTemperatureAt(const SimulatorOptions& o, int run, double t_s);
// Whether the profile moves the temperature inside a run.
bool TemperatureDrifts(const SimulatorOptions& o);

// Checks the options (positive rate and durations, etc.): InputError.
void ValidateSimulatorOptions(const SimulatorOptions& options);

SimulatedCampaign Simulate(const SimulatorOptions& options);

// The per-sample motion profile of the timeline of `options` (its plan,
// rate and durations; not its draws), for SimulatorOptions::motion_profiles
// of trials that differ only in their seeds. A motion of a trial that is not
// in it (or moves more than 0.02 rad in a sample) is evaluated as without.
std::shared_ptr<const MotionProfiles> MakeMotionProfiles(const SimulatorOptions& options);

// The turntable accuracy a written campaign states for a perfect table
// (roughness 0): campaign.yaml's imu.turntable_accuracy_deg must be
// positive.
constexpr double kPerfectTableAccuracyDeg = 0.01;

// Writes campaign.yaml, plan.yaml, RUN/imu.csv (or imu.csv.gz), RUN/segments.csv
// and truth.json into dir, which must not hold a campaign already. The
// campaign is built in a sibling temporary folder and renamed into place,
// so a failure leaves nothing behind.
void WriteSimulatedCampaign(const SimulatedCampaign& campaign, const std::string& dir, bool gzip);

}  // namespace simucal
