// Attitude prior (method.md 6): a set-up static's attitude against its
// programmed value, r = Log(L L_plan^T) / sigma, sigma the table's stated
// per-axis accuracy (turntable_accuracy_deg), written in n.
#pragma once

#include <ceres/autodiff_cost_function.h>

#include "cost_functions/rotation.h"

namespace simucal {

struct AttitudePriorCost {
  AttitudePriorCost(const Mat3<double>& programmed, double sigma_rad)
      : programmed_t_(programmed.transpose()), inv_sigma_(1.0 / sigma_rad) {}

  template <typename T>
  bool operator()(const T* attitude, T* residual) const {
    const Mat3<T> l = QuaternionToAttitude(attitude);
    const Vec3<T> err = RotationVector<T>(l * programmed_t_.cast<T>());
    for (int i = 0; i < 3; ++i) residual[i] = err[i] * T(inv_sigma_);
    return true;
  }

  static ceres::CostFunction* Create(const Mat3<double>& programmed, double sigma_rad) {
    return new ceres::AutoDiffCostFunction<AttitudePriorCost, 3, 4>(
        new AttitudePriorCost(programmed, sigma_rad));
  }

 private:
  Mat3<double> programmed_t_;
  double inv_sigma_;
};

}  // namespace simucal
