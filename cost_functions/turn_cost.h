// Turn residual (method.md 6): the strapdown integration of the calibrated
// gyros through a turn, Earth rate compensated, links the attitude before
// the turn to the attitude after it:
//   L_pred = Exp(-Omega_n T) L_before E0 Exp(J (p - p0)),
//   r = Log(L_pred L_after^T) / sigma,   (3, written in n)
// with E0, J, p0 from the turn's preintegration (problems/) and sigma the
// angle random walk times sqrt(T). Parameter blocks: gyro bias, gyro scale
// factors and angles, attitude before, attitude after.
#pragma once

#include <ceres/autodiff_cost_function.h>

#include "cost_functions/rotation.h"
#include "cost_functions/turn_preintegration.h"
#include "src/model/frames.h"

namespace simucal {

struct TurnCost {
  TurnCost(const PreintegratedTurn& turn, const Vec3<double>& earth_rate_n, double sigma_rad)
      : turn_(turn),
        earth_(ExpSO3<double>(-earth_rate_n * turn.duration_s)),
        inv_sigma_(1.0 / sigma_rad) {}

  template <typename T>
  bool operator()(const T* gyro_bias, const T* gyro_scale_misalign, const T* before, const T* after,
                  T* residual) const {
    Eigen::Matrix<T, kGyroBlockSize, 1> dp;
    for (int j = 0; j < kBiasBlockSize; ++j) dp[j] = gyro_bias[j] - T(turn_.p0[j]);
    for (int j = 0; j < kGyroScaleMisalignSize; ++j) {
      dp[kBiasBlockSize + j] = gyro_scale_misalign[j] - T(turn_.p0[kBiasBlockSize + j]);
    }
    const Vec3<T> correction = turn_.jacobian.cast<T>() * dp;
    const Mat3<T> pred = earth_.cast<T>() * QuaternionToAttitude(before) * turn_.body.cast<T>() *
                         ExpSO3<T>(correction);
    const Vec3<T> err = RotationVector<T>(Mat3<T>(pred * QuaternionToAttitude(after).transpose()));
    for (int i = 0; i < 3; ++i) residual[i] = err[i] * T(inv_sigma_);
    return true;
  }

  static ceres::CostFunction* Create(const PreintegratedTurn& turn, const Vec3<double>& earth_rate_n,
                                     double sigma_rad) {
    return new ceres::AutoDiffCostFunction<TurnCost, 3, kBiasBlockSize, kGyroScaleMisalignSize, 4, 4>(
        new TurnCost(turn, earth_rate_n, sigma_rad));
  }

 private:
  PreintegratedTurn turn_;
  Mat3<double> earth_;
  double inv_sigma_;
};

}  // namespace simucal
