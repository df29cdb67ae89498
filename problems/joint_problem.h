// The joint batch estimator (method.md 6): one Ceres problem per run with
// every static (accelerometer and gyro means), every turn (preintegrated
// strapdown link between the attitudes around it) and a prior on every
// set-up attitude; parameter blocks for the 9 accelerometer and 12 gyro
// parameters and one attitude per static on the quaternion manifold.
// Every residual is whitened, so twice the final cost is a chi-square with
// (residuals - free parameters) degrees of freedom, and the covariance of
// the 21 parameters is the inverse of the information.
//
// Gauge: the instrument frame is defined by the accelerometers (their xy,
// xz, yz angles are zero by construction and are not parameters). With
// Earth rate modelled (every turntable campaign), gravity and Earth rate
// fix every attitude and no gauge is left free; the attitude priors carry
// the table's stated accuracy only. A handheld session that leaves Earth
// rate out (JointInput::model_earth_rate) has one free rotation, about the
// vertical, of all attitudes together: a yaw gauge residual on the first
// static fixes it (CreateYawGauge, cost_functions/attitude_prior_cost.h).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include <ceres/types.h>
#include <Eigen/Core>

#include "src/data/campaign.h"
#include "src/data/measurements.h"
#include "src/model/extended_params.h"
#include "src/model/gauss_markov.h"
#include "src/model/params.h"
#include "src/plan/plan.h"
#include "src/report/report.h"

namespace simucal {

// White-noise levels used for whitening, SI.
struct NoiseLevels {
  // One level for all axes (given), or the RMS over the axes (measured): the
  // report's figure and the turns' whitening (a turn's error rotates through
  // the axes).
  double arw_rad_sqrt_s = 0.0;
  double vrw_mps_sqrt_s = 0.0;
  // Measured: per axis, whitening each axis of the static means.
  std::optional<Vec3<double>> arw_axes_rad_sqrt_s, vrw_axes_mps_sqrt_s;
  bool measured = false;  // from the statics' scatter, not campaign.yaml
  // Set when the given levels come from elsewhere than campaign.yaml
  // imu.noise (the NOISE.json of imu.noise_json), for the report.
  std::string source;

  Vec3<double> ArwAxes() const { return arw_axes_rad_sqrt_s.value_or(Vec3<double>::Constant(arw_rad_sqrt_s)); }
  Vec3<double> VrwAxes() const { return vrw_axes_mps_sqrt_s.value_or(Vec3<double>::Constant(vrw_mps_sqrt_s)); }
};

// campaign.yaml's noise when given. Otherwise per axis from the scatter of
// the statics' block means (StaticMeasurement::*_density_*): the median over
// the statics of each one's variance estimate, divided by the median of
// chi-square(k) / k for its k = blocks - 1 degrees of freedom (Wilson-Hilferty,
// (1 - 2 / (9 k))^3), so that the median of a few short statics is not biased
// low, and robust against a static with a knock in it. Without a static long
// enough for blocks, the median over statics of the single-sample scatter
// times sqrt(dt), which understates a filtered output.
NoiseLevels ResolveNoise(const std::optional<NoiseSpec>& given, const RunMeasurements& m);

// What REPORT.json fit.sigma_model says the sigmas cover.
constexpr const char* kSigmaModelWhite =
    "white noise only: a lower bound when the biases drift (give imu.bias_instability)";
constexpr const char* kSigmaModelInstability =
    "white noise and bias instability (imu.bias_instability, or the flicker floor of imu.noise_json)";

// Which model CalibrateJoint fits (problems/model_selection.h): the
// paper's 21 parameters, every extended term the plan observes, or those
// the data support.
enum class ModelChoice { kPaper, kExtended, kAuto };

struct JointOptions {
  // Huber loss on every residual, scale in whitened units (0: none).
  double robust_loss_scale = 0.0;
  int max_iterations = 200;
  // Ceres' relative stopping tolerances on the cost and the step.
  double function_tolerance = 1e-16;
  double parameter_tolerance = 1e-15;
  // The linear solver of a one-run problem: dense QR of the whole Jacobian
  // (false, calibrate's), or the attitudes eliminated (dense Schur, what a
  // pooled problem of several runs always uses). Both reach the same
  // optimum: on the bundled dataset the estimates agree to 3e-10 of their
  // sigmas, but not to the 17th digit REPORT.json prints, which issue 18
  // keeps; the Schur solve is about three times faster (7 ms against 23 on
  // a 100 Hz run), so the Monte Carlo trials take it (problems/joint_study.cc).
  bool schur_single_run = false;
  // Re-integrate the turns at the current parameters when the first-order
  // correction of some turn exceeds this angle (issue 4: re-integrate only
  // when far). The correction's error is then at most about 20 step^2 =
  // 2e-9 rad, typically 5e-11 rad (measured over every turn of seeded nav
  // and MEMS runs: PreintegrationTest in tests/problems/joint_test.cc).
  double relinearize_angle_rad = 1e-5;
  int max_relinearizations = 5;
  bool attitude_covariance = false;
  // false: the estimate only (covariance and sigma NaN, observable false,
  // no reason), for callers that need just the solution, e.g. the linear
  // response of plan evaluate; the covariance is half of a solve's time.
  bool covariance = true;
  // With the covariance and attitude priors, also the covariance of the
  // measurements alone (a second SVD of the Jacobian, without the priors'
  // rows): what tells a parameter the priors alone determine (sigma NaN,
  // not observable) or mostly give (weakly observed), and REPORT.json's
  // sigma_measurements. Off, those are the white sigmas as without priors:
  // for the Monte Carlo trials, which read only the full covariance of a
  // campaign that observes every parameter (problems/joint_study.cc).
  bool measurement_sigmas = true;
  // With the covariance, also JointResult::response (plan evaluate's
  // sandwich for the bias instability, problems/plan_evaluate.cc).
  bool response = false;
  // Floors of the whitening sigmas, so that noise-free data still solve:
  // static means (m/s^2, rad/s), turns and priors (rad).
  double floor_acc_mps2 = 1e-9;
  double floor_gyro_radps = 1e-13;
  double floor_turn_rad = 1e-10;
  double floor_prior_rad = 1e-6;
  // The extended model (JointInput::extended): re-integrate the motions
  // also when some motion's first-order velocity correction exceeds this
  // (the correction's error is about 0.13 step^2 per m/s, 1.3e-7 m/s at
  // the threshold: tests/cost_functions/velocity_link_test.cc), and the
  // floor of the velocity link's whitening sigma.
  double relinearize_velocity_mps = 1e-3;
  double floor_velocity_mps = 1e-8;
  // problems/model_selection.h: the model, its candidate groups
  // (ExtGroupBit) and auto's false-alarm probability per group.
  ModelChoice model = ModelChoice::kPaper;
  unsigned model_groups = kAllExtGroups;
  double model_false_alarm = 0.01;
};

// The extended model in the joint problem (issue 16). Active: every static
// uses the extended static model (cost_functions/extended_static_cost.h),
// every turn or motion becomes a motion link, its rotation and velocity
// links whitened together (cost_functions/motion_link_cost.h), and the
// groups in `groups` are estimated beside the 21, the others held at
// `initial`. Inactive (the default): the paper's problem, exactly.
// Gauge: a displacement common to the three lever arms moves the
// instrument origin, which no link sees (the velocity link holds at any
// point of the unit); the origin is put at accelerometer x', whose lever
// arm stays at its initial value (zero).
struct ExtendedModelInput {
  bool active = false;
  unsigned groups = 0;  // ExtGroupBit of each estimated group
  Extended initial;
};

struct JointInput {
  const RunMeasurements* measurements = nullptr;
  const Plan* plan = nullptr;  // null: a handheld session (no turns, no priors)
  Site site;
  NoiseLevels noise;
  double turntable_accuracy_deg = 2.0;
  // A prior on each programmed turn angle (campaign.yaml
  // imu.turn_angle_accuracy_deg): the table's angle encoder.
  std::optional<double> turn_angle_accuracy_deg;
  // The biases' Gauss-Markov instability (campaign.yaml imu.bias_instability):
  // the covariance then holds its effect (the sandwich, SolveJointPooled).
  std::optional<GaussMarkovBias> bias_instability;
  // Magnitudes of the parameters for the observability judgement: campaign.yaml
  // imu.expected, or the defaults of the unit's grade; expected_source says
  // which in the reasons (empty: imu.expected).
  std::optional<ExpectedMagnitudes> expected;
  std::string expected_source;
  Params initial;                           // e.g. the closed-form solution
  std::vector<Mat3<double>> initial_attitudes;  // one per static
  // Earth rate in the statics and the turn compensation. A turntable
  // campaign always models it; a handheld session whose static means cannot
  // resolve it leaves it out, and a yaw gauge on the first static then fixes
  // the one free rotation about the vertical.
  bool model_earth_rate = true;
  ExtendedModelInput extended;
};

// Several runs in one problem: the pooled refit of a campaign. Each run
// keeps its own biases and attitudes; with share_scale_and_angles the
// scale factors and axis angles are one set for all runs.
struct PooledInput {
  std::vector<JointInput> runs;  // plan, site, prior, expected as for one run
  bool share_scale_and_angles = true;
};

// What the Ceres solves of a joint problem reported. The solve and its
// re-linearisations: each pass preintegrates the turns at the current gyro
// parameters and solves; the facts below are of the last pass (the one whose
// solution is reported) unless they say otherwise.
struct JointSolverSummary {
  ceres::TerminationType termination = ceres::FAILURE;
  bool converged = false;          // termination == CONVERGENCE
  int iterations = 0;              // Ceres iterations (iteration 0 included), summed over the passes
  // Ceres cost at the start of the first pass (the given start); the cost
  // at the solution is JointResult::final_cost.
  double initial_cost = 0.0;
  double gradient_max_norm = 0.0;  // of the cost at the solution, max-norm (tangent space)
  std::string brief_report;        // ceres::Solver::Summary::BriefReport()
  std::string full_report;         // ceres::Solver::Summary::FullReport()
  int relinearizations = 0;        // passes after the first
  // Stopped at JointOptions::max_relinearizations with some turn's
  // correction still above relinearize_angle_rad.
  bool relinearization_cap_hit = false;
};

struct JointResult {
  Params params;
  // NaN where rank-deficient, with or without the attitude priors.
  std::array<double, kNumParams> sigma;
  std::array<bool, kNumParams> observable;
  // Observable, but the attitude priors give most of its information: the
  // sigma with them is below 1/sqrt(2) of the sigma from the measurements
  // alone (reason says so and what would observe it).
  std::array<bool, kNumParams> weakly_observed{};
  std::array<std::string, kNumParams> reason;
  // The white-noise sigma from the measurements alone, without the attitude
  // priors (NaN: they alone determine it, or no covariance).
  std::array<double, kNumParams> sigma_measurements{};
  // kSigmaModelWhite or kSigmaModelInstability: what `sigma` and
  // `covariance` hold.
  std::string sigma_model = kSigmaModelWhite;
  Eigen::Matrix<double, kNumParams, kNumParams> covariance;
  std::vector<Mat3<double>> attitudes;      // one per static
  std::vector<Vec3<double>> attitude_sigma_rad;  // when requested (tangent space, n)
  // With JointOptions::response: the first-order change of the 21
  // parameters per unit change of a measurement summary, C J^T dr/dm (C the
  // covariance of every free parameter, J the whitened Jacobian): columns
  // per static its accelerometer mean x y z and gyro mean x y z, then per
  // turn a constant rate x y z added to its gyro samples (its mean bias). A
  // summary enters its residual as the bias it adds to, dr/dm = -dr/db.
  Eigen::MatrixXd response;
  double final_cost = 0.0;                  // Ceres cost at the solution: half the chi-square
  int residuals = 0;
  int degrees_of_freedom = 0;
  // With imu.bias_instability: the chi-square's mean and variance under the
  // stated noise, white plus the Gauss-Markov errors of the summaries (the
  // fit whitens for white noise only, so its chi-square then exceeds the
  // degrees of freedom by tr(M B C B^T), M the residual projector); 0
  // without (white noise: mean dof, variance 2 dof).
  double chi_square_mean = 0.0, chi_square_variance = 0.0;
  JointSolverSummary solver;
  // Residual statistics by measurement type: chi-square (twice the cost)
  // and number of residuals: static accelerometer means, static gyro means,
  // turns (or handheld motions), attitude priors, turn angle priors.
  struct TypeFit {
    std::string type;
    double chi_square = 0.0;
    int residuals = 0;
  };
  std::vector<TypeFit> by_type;
  // Measurements and priors whose whitened residual is beyond 4 sigma (per
  // component, RMS): with a robust loss the measurements were
  // down-weighted; without one they pull the solution (a knock on the bench
  // during a static, say). A prior beyond 4 sigma is a table (or plan.yaml)
  // worse than its stated accuracy.
  std::vector<std::string> outliers;
  // Every static mean and turn with its whitened residual (residual over
  // its noise sigma, per component, before any robust loss), in the order
  // of the measurements: the report's residual figure.
  struct MeasurementResidual {
    std::string id;    // the plan step (or handheld static/motion)
    std::string type;  // "static accelerometers", "static gyros", "turn"
    double whitened[3] = {0.0, 0.0, 0.0};
  };
  std::vector<MeasurementResidual> residual_list;
  // The extended terms (JointInput::extended active): their values
  // (modelled = the estimated groups; the others as held), and per term
  // its sigma (NaN where rank-deficient or not estimated), observability
  // and the reason; what the model selection decided, group by group.
  bool extended_active = false;
  Extended extended;
  std::array<double, kNumExtParams> extended_sigma;
  std::array<bool, kNumExtParams> extended_observable;
  std::array<std::string, kNumExtParams> extended_reason;
  std::vector<ModelGroupTest> model_tests;
  // Where the time went (s, CPU of the solving thread): passes over the
  // turn samples, Ceres solves, covariance and rank analysis.
  double preintegration_s = 0.0;
  double solve_s = 0.0;
  double covariance_s = 0.0;
};

// The attitudes the closed-form calibration implies: TRIAD on the corrected
// means, north from the gyros' Earth-rate reading or (gyro_north false)
// from the plan.
std::vector<Mat3<double>> InitialAttitudes(const RunMeasurements& m, const Plan* plan, const Params& calib,
                                           bool gyro_north);

// Builds and solves the problem; throws NumericalError when Ceres ends with
// a solution it cannot use.
JointResult SolveJoint(const JointInput& input, const JointOptions& options);

// The pooled problem: one JointResult per run (its 21 parameters and their
// covariance, the shared ones identical across runs); the fit statistics
// (cost, residuals, degrees of freedom, by type, outliers) and the solver
// summary are those of the whole problem, repeated in every entry.
std::vector<JointResult> SolveJointPooled(const PooledInput& input, const JointOptions& options);

}  // namespace simucal
