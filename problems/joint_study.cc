#include "problems/joint_study.h"


#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>

#include "problems/joint_calibration.h"
#include "src/methods/closed_form.h"
#include "src/base/parallel.h"
#include "src/sim/random.h"
#include "src/model/sensor_model.h"

namespace simucal {

namespace {

ClosedFormResult ClosedFormOf(ClosedFormMethod method, const RunMeasurements& m, const Plan& plan, const Site& site,
                              int iterations) {
  ClosedFormOptions o;
  o.iterations = iterations;
  o.series_rotations = true;  // the trials' numbers are statistics (issue 18)
  return CalibrateClosedForm(method, m, plan, site, o);
}

// The trials' simulator options, the seed aside.
SimulatorOptions TrialSimulatorOptions(const JointStudyOptions& options) {
  SimulatorOptions so = options.simulator;
  so.runs = 1;
  // Never written: the white noise by the ziggurat (issue 18), the same
  // distribution as the written campaigns' Box-Muller, a quarter of its cost.
  so.white_noise = NormalMethod::kZiggurat;
  return so;
}

// The trials' joint options: calibrate's, with the shortcuts whose
// numbers are statistics (issue 18).
JointOptions TrialJointOptions(const JointStudyOptions& options) {
  JointOptions joint = options.joint;
  joint.function_tolerance = std::max(joint.function_tolerance, options.trial_function_tolerance);
  joint.schur_single_run = true;     // the same optimum, a third of the solve
  joint.measurement_sigmas = false;  // the NEES reads the full covariance only
  return joint;
}

JointTrial RunTrial(const JointStudyOptions& options, const SimulatorOptions& trial_simulator,
                    const JointOptions& trial_joint, int trial) {
  SimulatorOptions so = trial_simulator;
  so.seed = MixSeed(options.seed, static_cast<uint64_t>(trial), 7);
  const SimulatedCampaign c = Simulate(so);
  const SimulatedRun& run = c.runs[0];
  const RunMeasurements m = ExtractMeasurements(run.log, run.segments, c.plan, "simulated");
  JointTrial t;
  t.truth = run.truth.params;
  // The scalar method's first iteration is the joint solve's start: computed
  // once (default stages, as CalibrateJoint's start).
  const ClosedFormResult scalar =
      ClosedFormOf(ClosedFormMethod::kScalar, m, c.plan, c.site, options.closed_form_iterations);
  const JointRun jr = CalibrateJoint(m, &c.plan, c.config, c.site, trial_joint, &scalar.iterations[0]);
  t.joint = jr.result.params;
  t.sigma = jr.result.sigma;
  t.covariance = jr.result.covariance;
  t.chi_square = 2.0 * jr.result.final_cost;
  t.degrees_of_freedom = jr.result.degrees_of_freedom;
  Eigen::Matrix<double, kNumParams, 1> e;
  for (int i = 0; i < kNumParams; ++i) e[i] = ParamValue(t.joint, i) - ParamValue(t.truth, i);
  t.nees = e.dot(t.covariance.ldlt().solve(e));
  t.extended_error.fill(std::nan(""));
  t.extended_sigma.fill(std::nan(""));
  if (jr.result.extended_active) {
    const Extended truth = InOriginGauge(run.truth.extended);
    for (int i = 0; i < kNumExtParams; ++i) {
      if (!jr.result.extended_observable[i]) continue;
      t.extended_error[i] = jr.result.extended.At(i) - truth.At(i);
      t.extended_sigma[i] = jr.result.extended_sigma[i];
    }
  }
  t.sequential = ComposeIterations(
      ClosedFormOf(ClosedFormMethod::kSequential, m, c.plan, c.site, options.closed_form_iterations).iterations);
  t.scalar = ComposeIterations(scalar.iterations);
  return t;
}

}  // namespace

std::vector<JointTrial> RunJointStudy(const JointStudyOptions& options,
                                      const std::function<void(int, int)>& progress) {
  std::vector<JointTrial> out(options.trials);
  // What the trials share: the motion profile of their common timeline,
  // the options.
  SimulatorOptions so = TrialSimulatorOptions(options);
  so.motion_profiles = MakeMotionProfiles(so);
  const JointOptions joint = TrialJointOptions(options);
  ParallelFor(
      options.trials, options.threads, [&](int i) { out[i] = RunTrial(options, so, joint, i); },
      [&](int done) {
        if (progress) progress(done, options.trials);
      });
  return out;
}

}  // namespace simucal
