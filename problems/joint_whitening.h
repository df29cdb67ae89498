// The whitening sigmas of the joint problem's residuals (method.md 6), one
// copy for every problem built from the joint problem's residuals
// (problems/joint_problem.cc, problems/thermal_joint.cc): a static mean's
// sigma per axis is the white noise over the root of its duration, a
// turn's the angle random walk times the root of its duration, the table
// prior the stated accuracy, each floored (JointOptions) so that noise-free
// data still solve.
#pragma once

#include <algorithm>
#include <cmath>

#include <ceres/loss_function.h>

#include "problems/joint_problem.h"
#include "src/model/earth.h"

namespace simucal {

inline Vec3<double> StaticAccSigma(const NoiseLevels& noise, double duration_s, const JointOptions& opt) {
  return (noise.VrwAxes() / std::sqrt(duration_s)).cwiseMax(opt.floor_acc_mps2);
}
inline Vec3<double> StaticGyroSigma(const NoiseLevels& noise, double duration_s, const JointOptions& opt) {
  return (noise.ArwAxes() / std::sqrt(duration_s)).cwiseMax(opt.floor_gyro_radps);
}
// timing_sigma_rad: TurnMeasurement::timing_sigma_rad, independent of the
// white noise (0: none, and the white noise's expression as before).
inline double TurnSigmaRad(const NoiseLevels& noise, double duration_s, const JointOptions& opt,
                           double timing_sigma_rad = 0.0) {
  const double white = noise.arw_rad_sqrt_s * std::sqrt(duration_s);
  return std::max(timing_sigma_rad > 0.0 ? std::hypot(white, timing_sigma_rad) : white, opt.floor_turn_rad);
}
// The table prior of a set-up attitude, and of a programmed turn angle.
inline double PriorSigmaRad(double accuracy_deg, const JointOptions& opt) {
  return std::max(accuracy_deg * kDegToRad, opt.floor_prior_rad);
}
// The robust loss of every measurement (null: none).
inline ceres::LossFunction* MakeJointLoss(const JointOptions& opt) {
  return opt.robust_loss_scale > 0.0 ? new ceres::HuberLoss(opt.robust_loss_scale) : nullptr;
}

}  // namespace simucal
