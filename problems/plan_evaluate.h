// Predicted accuracy of a calibration plan (issue: designing a campaign,
// item 1): for a plan, a unit specification (src/data/unit_spec.h) and a
// table, the 1-sigma of every parameter for each method, split into its
// sources, without a Monte Carlo:
//
// * joint: the covariance of the joint problem (SolveJoint) at the truth of
//   a noise-free simulated campaign, whitened with the unit's noise: the
//   Cramer-Rao bound. Its table prior is the roughness; the attitudes are
//   estimated, so the table enters only through that prior. The bias
//   instability, which the joint problem does not model, by the sandwich
//   H cov H^T: H the linear response of SolveJoint to the static means and
//   the turns' mean gyro bias, cov that of the Gauss-Markov bias errors of
//   those summaries over the campaign's timeline.
// * sequential and scalar, iterations 1 and 2: the table's roughness by the
//   closed-form study (src/methods/study.h) at that roughness, RMS over seeded
//   noise-free campaigns of the analytic relations (PredictClosedForm), or
//   of the simulated error where no first-order relation exists (none, or
//   only a bound on |error|, which is not an RMS); the noise by linear
//   propagation through the closed-form code itself: central differences
//   of CalibrateClosedForm with respect to every static mean and to the
//   gyro angle of each of `turn_pieces` pieces of every turn, times the
//   noise variance of those inputs.
// * every method: the knowledge of local g, the difference of the
//   estimates on a campaign simulated with g + sigma_g and calibrated
//   with g.
// The components are independent and combined in quadrature.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "problems/joint_problem.h"
#include "src/methods/closed_form.h"
#include "src/plan/plan.h"
#include "src/plan/plan_make.h"
#include "src/sim/simulator.h"
#include "src/data/unit_spec.h"
#include "src/report/report.h"

namespace simucal {

// The bench: plan, table roughness (per-axis 1-sigma of the set-ups),
// static and turn durations.
struct BenchSettings {
  Plan plan = DefaultPlan();
  double roughness_deg = 1.5;
  double static_s = 60.0;
  double turn_s = 20.0;
  // Each move between set-ups: with the statics and turns the timeline over
  // which the bias instability is correlated.
  double move_s = 10.0;
};

struct EvaluateOptions {
  // Table draws for the closed-form roughness part (1/sqrt(2N) sampling
  // error): every draw evaluates the analytic relations on the truth and
  // table alone (no samples); only the first cf_simulated_trials simulate
  // a campaign and run the methods, for the parts no first-order relation
  // gives (the scalar method's). 0: a tenth of cf_trials, at least 10.
  int cf_trials = 200;
  int cf_simulated_trials = 0;
  int threads = 2;
  uint64_t seed = 1;
  double model_rate_hz = 20.0;  // sample rate of the joint's noise-free campaign (results do not depend on it)
  // Of the closed-form noise model's campaign: its Jacobian at 5 Hz is
  // that at 20 Hz within 1.6e-4 relative (nav unit), at a quarter of the cost.
  double cf_model_rate_hz = 5.0;
  int turn_pieces = 6;      // pieces of a turn for the noise propagation
  bool joint = true;
  // Also the extended terms (issue 16, plan evaluate --model extended): the
  // joint CRB with every group modelled (src/model/extended_params.h) at
  // zero, white noise only; the 21's noise part then comes from that solve.
  bool extended = false;
  // The closed-form methods to predict (empty: none).
  std::vector<ClosedFormMethod> closed_form = {ClosedFormMethod::kSequential, ClosedFormMethod::kScalar};
};

struct ParamPrediction {
  double sigma = 0.0;  // total 1-sigma, SI; NaN where the method cannot estimate it
  // Components (1-sigma, SI): white noise, bias instability, table
  // roughness, knowledge of g.
  double noise = 0.0, instability = 0.0, roughness = 0.0, gravity = 0.0;
  std::string roughness_source;  // analytic or simulated (closed form), or empty
  bool observable = true;
  std::string reason;  // "needs ..." where not observable
};

struct MethodPrediction {
  std::string method;  // joint, sequential, scalar
  int iteration = 0;   // 0 for joint, else 1 or 2
  std::array<ParamPrediction, kNumParams> params;
  // The extended terms (EvaluateOptions::extended, the joint method only):
  // sigma = noise, white noise only; the lever arms of y' and z' relative
  // to accelerometer x' (the joint problem's gauge).
  bool has_extended = false;
  std::array<ParamPrediction, kNumExtParams> extended;
  std::string label() const;  // "joint", "sequential it1" ...
};

struct PlanEvaluation {
  BenchSettings bench;
  std::vector<MethodPrediction> methods;
  const MethodPrediction* Find(const std::string& method, int iteration) const;
};

// progress(what) for long steps (serialised, from the calling thread).
using Progress = std::function<void(const std::string&)>;

PlanEvaluation EvaluatePlan(const BenchSettings& bench, const UnitSpec& unit, const EvaluateOptions& options,
                            const Progress& progress = {});

// The simulated campaign the bench and the unit describe: plan, table,
// durations, the unit's noise, bias instability, magnitudes, rate and site.
// The prediction's noise-free campaigns and its Monte Carlo check both
// start from it, so they simulate the same bench.
SimulatorOptions SimulatorOptionsFor(const BenchSettings& bench, const UnitSpec& unit);

// The joint solution of measurements m of the noise-free campaign c from
// its truth, calibrated at `site`, whitened with the unit's noise, the
// table prior at the bench's roughness; at the unperturbed measurements
// its covariance is the CRB. extended: every extended group estimated
// beside the 21, from the truth's terms.
// Its input for run `run` of such a campaign (the truth as the start).
JointInput JointInputAtTruth(const SimulatedRun& run, const Plan& plan, const RunMeasurements& m, const Site& site,
                             const UnitSpec& unit, const BenchSettings& bench, bool extended = false);
JointResult JointAtTruth(const SimulatedCampaign& c, const RunMeasurements& m, const Site& site,
                         const UnitSpec& unit, const BenchSettings& bench, bool covariance = true,
                         bool response = false, bool extended = false);

// The parts, for the inverse problem (problems/plan_require.h).
// The joint CRB at one bench setting.
MethodPrediction PredictJoint(const BenchSettings& bench, const UnitSpec& unit, const EvaluateOptions& options);

// The closed-form noise model: Jacobians of the composed calibration after
// iterations 1 and 2 with respect to the static means and turn pieces, and
// the g sensitivity, at one plan and turn duration. The durations of the
// statics and turns enter only through the input variances (Sigmas).
struct ClosedFormModel {
  ClosedFormMethod method = ClosedFormMethod::kSequential;
  std::array<std::string, kNumParams> gaps;  // why a parameter cannot be estimated
  // [iteration 0, 1]: d(parameters) / d(inputs); columns: per static acc x y
  // z, gyro x y z, then per turn piece gyro angle x y z.
  std::array<Eigen::MatrixXd, 2> jacobian;
  int statics = 0, turn_inputs = 0, pieces = 1;
  std::vector<std::string> static_ids, turn_ids;  // the plan steps of the columns, in order
  std::array<Params, 2> gravity_shift;  // estimate change for g + sigma_g
};
ClosedFormModel BuildClosedFormModel(ClosedFormMethod method, const BenchSettings& bench, const UnitSpec& unit,
                                     const EvaluateOptions& options);

// The table draws of the closed-form roughness part that simulate samples.
int SimulatedTrials(const EvaluateOptions& options);

// Per method (sequential, scalar) per iteration (0, 1) per parameter: the
// RMS roughness error and its source, at each roughness of `roughness_deg`,
// for the methods of options.closed_form (the others stay zero): the RMS
// of the analytic relation over cf_trials draws where it is first order,
// else of the simulated error over SimulatedTrials draws.
struct RoughnessPart {
  double roughness_deg = 0.0;
  std::array<std::array<std::array<double, kNumParams>, 2>, 2> rms{};
  std::array<std::array<std::array<std::string, kNumParams>, 2>, 2> source;
};
std::vector<RoughnessPart> ClosedFormRoughness(const BenchSettings& bench, const UnitSpec& unit,
                                               const std::vector<double>& roughness_deg,
                                               const EvaluateOptions& options);

// Combines the parts into one method's prediction at the bench's durations.
MethodPrediction CombineClosedForm(const ClosedFormModel& model, const RoughnessPart& roughness, int iteration,
                                   const BenchSettings& bench, const UnitSpec& unit);

// What EvaluatePlan combines for the methods of options.closed_form at a
// bench (plan, roughness, turns): their noise models and the table part.
// Neither depends on the static duration, so plan require combines them
// at many and gets what plan evaluate prints at each.
struct ClosedFormParts {
  std::vector<ClosedFormModel> models;  // in options.closed_form order
  RoughnessPart roughness;
};
ClosedFormParts BuildClosedFormParts(const BenchSettings& bench, const UnitSpec& unit, const EvaluateOptions& options,
                                     const Progress& progress = {});

// The readable table in natural units, and JSON for scripts.
std::string FormatPlanEvaluation(const PlanEvaluation& evaluation, const UnitSpec& unit);

// The plan's joint CRB of one run as a report (white noise; the values 0):
// a soak's measurement of the 21 at its temperature (problems/plan_thermal.h).
RunReport SoakCrb(const BenchSettings& bench, const UnitSpec& unit, const EvaluateOptions& options);
std::string PlanEvaluationJson(const PlanEvaluation& evaluation);

}  // namespace simucal
