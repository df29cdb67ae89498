// Gauge of a problem without Earth rate (a handheld MEMS session): gravity
// fixes every attitude's tilt, the turns fix the attitudes relative to each
// other, but one rotation about the vertical is left free. This residual
// ties it: the vertical component (n) of Log(L L_ref^T) of one static,
// with a sigma that only sets the scale of a direction nothing else sees.
#pragma once

#include <ceres/autodiff_cost_function.h>

#include "cost_functions/rotation.h"

namespace simucal {

struct YawGaugeCost {
  YawGaugeCost(const Mat3<double>& reference, double sigma_rad)
      : reference_t_(reference.transpose()), inv_sigma_(1.0 / sigma_rad) {}

  template <typename T>
  bool operator()(const T* attitude, T* residual) const {
    const Vec3<T> err = RotationVector<T>(Mat3<T>(QuaternionToAttitude(attitude) * reference_t_.cast<T>()));
    residual[0] = err[1] * T(inv_sigma_);  // n = N-U-E: index 1 is up
    return true;
  }

  static ceres::CostFunction* Create(const Mat3<double>& reference, double sigma_rad) {
    return new ceres::AutoDiffCostFunction<YawGaugeCost, 1, 4>(new YawGaugeCost(reference, sigma_rad));
  }

 private:
  Mat3<double> reference_t_;
  double inv_sigma_;
};

}  // namespace simucal
