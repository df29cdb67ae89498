// Monte Carlo studies of the joint estimator (issue 4): consistency of its
// sigmas, its errors against the closed-form methods', and how the
// closed-form iterations converge toward the joint solution. Trials run in
// parallel threads; every trial is seeded from (seed, trial) and results
// are kept in trial order, so they are bit-identical for any thread count.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "problems/joint_problem.h"
#include "src/sim/simulator.h"

namespace simucal {

struct JointStudyOptions {
  SimulatorOptions simulator;  // runs = 1; seed replaced per trial
  int trials = 500;
  int threads = 2;
  int closed_form_iterations = 4;  // for the convergence part
  JointOptions joint;
  // The trials' joint solves stop when a step changes the cost by less than
  // this fraction of it (Ceres' function_tolerance; `joint`'s own, 1e-16, is
  // calibrate's). Near the minimum a trial's cost (about 60) changes by its
  // rounding, 1e-12 to 1e-11 of itself: at 1e-16 the last 8-10 of 18-20
  // iterations were refused steps (issue 18). Stopping at 1e-10 leaves the
  // estimate within sqrt(2e-10 cost), about 1e-4 sigma, of the optimum.
  double trial_function_tolerance = 1e-10;
  uint64_t seed = 1;
};

struct JointTrial {
  Params truth;
  Params joint;
  std::array<double, kNumParams> sigma{};
  Eigen::Matrix<double, kNumParams, kNumParams> covariance;
  double nees = 0.0;        // e^T C^-1 e over the 21 parameters
  double chi_square = 0.0;  // twice the final cost
  int degrees_of_freedom = 0;
  // The extended model (JointStudyOptions::joint.model not paper): per term
  // the estimate minus the truth in the estimate's gauge (InOriginGauge) and
  // its sigma; NaN where not estimated or not observable.
  std::array<double, kNumExtParams> extended_error{};
  std::array<double, kNumExtParams> extended_sigma{};
  // Closed-form estimates after 1..N iterations (composed), per method.
  std::vector<Params> sequential, scalar;
};

// progress(done, total) is called from worker threads, serialised.
std::vector<JointTrial> RunJointStudy(const JointStudyOptions& options,
                                      const std::function<void(int, int)>& progress);

}  // namespace simucal
