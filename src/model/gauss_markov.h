// First-order Gauss-Markov bias instability (campaign.yaml and unit.yaml
// bias_instability): the covariance of the bias errors of measurement
// summaries (a static's mean, a turn's mean gyro bias, a piece of a turn),
// each the process's mean over its interval minus its mean over the run,
// which is what a calibration's truth holds (method.md 1: the in-run mean).
// Shared by the joint covariance of `calibrate` (problems/joint_problem.cc)
// and the predictions of `plan evaluate` (problems/plan_evaluate.cc).
#pragma once

#include <vector>

#include <Eigen/Core>

namespace simucal {

// Covariance of the means over (a1, b1] and (a2, b2] (s) of a stationary
// first-order Gauss-Markov process of 1-sigma `sigma` and correlation time
// tau_s:
//   sigma^2 / (T1 T2) int_a1^b1 int_a2^b2 exp(-|t - s| / tau) ds dt
//   = sigma^2 / (T1 T2) (psi(b1 - a2) - psi(a1 - a2) - psi(b1 - b2) + psi(a1 - b2)),
//   psi(x) = tau |x| - tau^2 (1 - exp(-|x| / tau))   (psi'' = exp(-|x| / tau)).
// With both intervals (0, T]: 2 s^2 (tau / T) (1 - (tau / T)(1 - exp(-T / tau))).
double GaussMarkovMeanCovariance(double sigma, double tau_s, double a1, double b1, double a2, double b2);

// A measurement summary's bias content: `scale` times the mean of one
// sensor's (0 accelerometers, 1 gyros) bias on one axis over (t0, t1].
struct BiasSummary {
  int sensor = 0, axis = 0;
  double t0 = 0.0, t1 = 0.0;
  double scale = 1.0;
};

// The processes of both triads, stationary 1-sigma (SI; 0: none) and the
// correlation time shared by all axes.
struct GaussMarkovBias {
  double acc_sigma = 0.0;   // m/s^2
  double gyro_sigma = 0.0;  // rad/s
  double tau_s = 300.0;
};

// Covariance of the summaries' bias errors: each summary's bias minus its
// mean over the run (run0, run1]. Sensors and axes are independent.
Eigen::MatrixXd BiasSummaryCovariance(const std::vector<BiasSummary>& summaries, const GaussMarkovBias& bias,
                                      double run0, double run1);

}  // namespace simucal
