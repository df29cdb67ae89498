// Prior on a programmed turn angle (campaign.yaml imu.turn_angle_accuracy_deg:
// a table whose angle encoder is better than its set-up attitudes). The
// table turns in n (it is Earth-fixed), so the attitudes around a turn obey
// L_after = R_table L_before exactly, and the table's error against the
// programmed turn R_plan = R(a, angle) is the rotation
//   E = L_after L_before^T R_plan^T   (in n).
// Its component along the programmed axis a is the turn-angle error (the
// components across a are the axis error, which the encoder does not
// measure):
//   r = a^T Log(E) / sigma.   (1)
// Parameter blocks: attitude before, attitude after (quaternions).
#pragma once

#include <ceres/autodiff_cost_function.h>

#include "cost_functions/rotation.h"

namespace simucal {

struct TurnAnglePriorCost {
  TurnAnglePriorCost(const Vec3<double>& axis_n, const Mat3<double>& programmed_turn, double sigma_rad)
      : axis_n_(axis_n), turn_t_(programmed_turn.transpose()), inv_sigma_(1.0 / sigma_rad) {}

  template <typename T>
  bool operator()(const T* before, const T* after, T* residual) const {
    const Mat3<T> table = QuaternionToAttitude(after) * QuaternionToAttitude(before).transpose();
    const Vec3<T> err = RotationVector<T>(Mat3<T>(table * turn_t_.cast<T>()));
    residual[0] = (err[0] * axis_n_[0] + err[1] * axis_n_[1] + err[2] * axis_n_[2]) * inv_sigma_;
    return true;
  }

  static ceres::CostFunction* Create(const Vec3<double>& axis_n, const Mat3<double>& programmed_turn,
                                     double sigma_rad) {
    return new ceres::AutoDiffCostFunction<TurnAnglePriorCost, 1, 4, 4>(
        new TurnAnglePriorCost(axis_n, programmed_turn, sigma_rad));
  }

 private:
  Vec3<double> axis_n_;
  Mat3<double> turn_t_;
  double inv_sigma_;
};

}  // namespace simucal
