// Priors on one attitude (method.md 6): the rotation in n from a reference
// attitude to the estimate, whitened by a square-root information matrix W
// (kRows x 3, W^T W the information about that rotation):
//   r = W Log(L L_ref^T).
// Two uses, one functor:
// - the table prior of a set-up static (CreateTablePrior): the reference is
//   the programmed attitude and W = I / sigma, sigma the table's stated
//   per-axis accuracy (turntable_accuracy_deg);
// - the yaw gauge of a problem without Earth rate (CreateYawGauge, a
//   handheld MEMS session): gravity fixes every attitude's tilt, the turns
//   fix the attitudes relative to each other, but one rotation about the
//   vertical is left free. The prior with information only about the
//   vertical axis, W = e_U^T / sigma, on one static ties it; its sigma only
//   sets the scale of a direction nothing else sees.
#pragma once

#include <ceres/autodiff_cost_function.h>

#include "cost_functions/rotation.h"

namespace simucal {

template <int kRows>
struct AttitudePriorCost {
  using SqrtInformation = Eigen::Matrix<double, kRows, 3>;

  AttitudePriorCost(const Mat3<double>& reference, const SqrtInformation& sqrt_information)
      : reference_t_(reference.transpose()), sqrt_information_(sqrt_information) {}

  template <typename T>
  bool operator()(const T* attitude, T* residual) const {
    const Mat3<T> l = QuaternionToAttitude(attitude);
    const Vec3<T> err = RotationVector<T>(l * reference_t_.cast<T>());
    for (int i = 0; i < kRows; ++i) {
      residual[i] = err[0] * sqrt_information_(i, 0) + err[1] * sqrt_information_(i, 1) +
                    err[2] * sqrt_information_(i, 2);
    }
    return true;
  }

  static ceres::CostFunction* Create(const Mat3<double>& reference, const SqrtInformation& sqrt_information) {
    return new ceres::AutoDiffCostFunction<AttitudePriorCost, kRows, 4>(
        new AttitudePriorCost(reference, sqrt_information));
  }

 private:
  Mat3<double> reference_t_;
  SqrtInformation sqrt_information_;
};

// The table prior: per-axis sigma about the programmed attitude.
inline ceres::CostFunction* CreateTablePrior(const Mat3<double>& programmed, double sigma_rad) {
  return AttitudePriorCost<3>::Create(programmed, Mat3<double>::Identity() / sigma_rad);
}

// The yaw gauge: the vertical component (n = N-U-E, index 1 is up) only.
inline ceres::CostFunction* CreateYawGauge(const Mat3<double>& reference, double sigma_rad) {
  return AttitudePriorCost<1>::Create(reference, Vec3<double>::UnitY().transpose() / sigma_rad);
}

}  // namespace simucal
