// The joint calibration of one run, end to end: closed-form start, joint
// solve, observability, and the report entry.
#pragma once

#include <string>

#include "problems/joint_problem.h"
#include "src/data/campaign.h"
#include "src/data/grade.h"
#include "src/data/measurements.h"
#include "src/report/report.h"

namespace simucal {

struct JointRun {
  JointResult result;
  // What the user should know (e.g. Earth rate left out, the starts tried);
  // the report's notes.
  std::vector<std::string> notes;
  Params start;             // the parameters the kept solve started from
  // Which start: "scalar", "sequential", "from the data, north from the
  // gyros", "from the data, north from the plan", "zero" (no plan), or the
  // handheld session's.
  std::string start_method;
  NoiseLevels noise;
  // The unit's grade, for the default magnitudes (and the verdict's limits):
  // GradeOf (imu.grade, else InferGrade of the whitening ARW).
  UnitGrade grade = UnitGrade::kNavigation;
  double start_s = 0.0;     // CPU time of the start (closed form, attitudes)
};

// The start is the scalar method (one iteration), else the sequential one;
// when the plan supports neither (e.g. no turns, or only full turns), starts
// from the data (nominal parameters, gyro biases from the statics, set-up
// attitudes by TRIAD, the others carried through the integrated turns): with
// north from the gyros and from the plan when the gyros resolve Earth rate,
// both solved and the lower final cost kept (the notes say so). plan null:
// zero (CalibrateHandheld is the handheld session's). Without imu.expected,
// observability is judged against the magnitudes typical of the grade.
// options.model chooses the paper's model or the extended one
// (problems/model_selection.h), which starts with every extended term at
// zero. scalar_start: the scalar method's first iteration with default
// options when the caller has it already (the cross-check's), so that it is
// not computed twice; it is the start then.
JointRun CalibrateJoint(const RunMeasurements& m, const Plan* plan, const CampaignConfig& config,
                        const Site& site, const JointOptions& options, const Params* scalar_start = nullptr);

// The joint problem's input of one run as CalibrateJoint prepares it
// (noise, priors, expected magnitudes), its start the first of
// CalibrateJoint's (the closed form, else from the data): for problems
// built over several runs, e.g. the joint thermal problem.
JointInput PrepareJointInput(const RunMeasurements& m, const Plan* plan, const CampaignConfig& config,
                             const Site& site);

// The pooled refit of several runs of one unit: scale factors and axis
// angles shared by all runs, biases and attitudes per run. Each entry of
// `runs` is one run's measurements; starts as for CalibrateJoint.
std::vector<JointResult> CalibratePooled(const std::vector<const RunMeasurements*>& runs, const Plan* plan,
                                         const CampaignConfig& config, const Site& site,
                                         const JointOptions& options);

// A handheld session (no plan, contract.md): statics found in the samples,
// free attitudes, the motions between statics as links; Earth rate left
// out of the gyro model when the sigma of a static's mean rate exceeds it.
// Starts from closed-form guesses of both triads and attitudes chained
// through the motions (StartHandheld, src/methods/handheld_start.h).
JointRun CalibrateHandheld(const RunMeasurements& m, const CampaignConfig& config, const Site& site,
                           const JointOptions& options);

// The report entry of a joint result (value, sigma, observability; the
// extended terms and the model selection's tests when it has them).
RunReport MakeJointRunReport(const std::string& name, const JointResult& r);

}  // namespace simucal
