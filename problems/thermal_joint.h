// The joint thermal problem (issue 17): one Ceres problem over every static
// and turn of every run of a campaign, the parameters of each static and
// turn the thermal polynomials (src/model/thermal.h) at its own mean
// temperature (cost_functions/thermal_cost.h), the coefficients shared by
// all runs and the attitudes each run's own. Unlike the route over the
// runs' estimates (problems/thermal_calibration.h), a temperature that
// drifts inside a run (a ramp, a soak still settling) is modelled, and the
// optional rate term of the gyro biases (gyro_bias_i_tdot) can be
// estimated from the statics' and turns' temperature rates. The residuals,
// their whitening, the table priors and the turns' preintegration (with its
// re-linearisation) are those of the joint problem (problems/joint_problem.h)
// for the paper's model; the covariance of the coefficients is the
// pseudo-inverse of the information from the same SVD
// (problems/jacobian_covariance.h), over the coefficients and attitudes.
#pragma once

#include <array>
#include <vector>

#include "problems/joint_problem.h"
#include "src/model/thermal.h"
#include "src/report/report.h"

namespace simucal {

// One run: its joint problem's input (measurements, plan, noise, priors,
// start attitudes) and each static's and turn's temperature of each triad
// and its rate of change (degC, degC/s).
struct ThermalJointRun {
  std::string name;
  JointInput input;
  std::vector<double> static_gyro_c, static_acc_c, static_rate_c_per_s;  // one a static
  std::vector<double> static_rate_sigma_c_per_s;  // the rate's 1-sigma from the thermometer noise
  std::vector<double> turn_gyro_c, turn_rate_c_per_s;                    // one a turn
};

// What is estimated: the degree of each ThermalGroup, the reference
// temperature T0, the gyro biases' rate term.
struct ThermalJointSpec {
  double reference_c = 0.0;
  std::array<int, kNumThermalGroups> group_degree{};
  bool gyro_bias_tdot = false;
};

// Solves from `start` (its polynomials about spec.reference_c; the
// attitudes from each run's input) and returns the coefficients with their
// sigmas and correlation in ThermalReport's layout at the highest group
// degree, route "joint", chi-square and degrees of freedom of the whole
// problem; the runs' temperatures (`runs` of the report) are the caller's.
// NumericalError when Ceres ends with a solution it cannot use.
ThermalReport SolveThermalJoint(const std::vector<ThermalJointRun>& runs, const ThermalJointSpec& spec,
                                const ThermalParams& start, const JointOptions& options);

}  // namespace simucal
