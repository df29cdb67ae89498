// Static residuals (method.md 6): the mean accelerometer and gyro outputs of
// a static against the model of gravity and Earth rate in the static's
// attitude L, whitened by the 1-sigma of each mean (parameter blocks: the
// triad's bias, its scale factors and angles, the attitude):
//   r_acc  = (A_a L^T f_n + b_a - mean_acc)  / sigma_acc    (3)
//   r_gyro = (A_g L^T Omega_n + b_g - mean_gyro) / sigma_gyro (3)
#pragma once

#include <ceres/autodiff_cost_function.h>

#include "cost_functions/rotation.h"
#include "src/model/sensor_model.h"

namespace simucal {

// One functor for both triads: the model is the same, only the reference
// vector (f_n or Omega_n) and the parameter block layout differ.
template <Sensor kSensor>
struct StaticMeanCost {
  StaticMeanCost(const Vec3<double>& mean, const Vec3<double>& sigma, const Vec3<double>& reference_n)
      : mean_(mean), inv_sigma_(sigma.cwiseInverse()), reference_n_(reference_n) {}

  template <typename T>
  bool operator()(const T* bias, const T* scale_misalign, const T* attitude, T* residual) const {
    const TriadParams<T> p = TriadFromBlocks<kSensor>(bias, scale_misalign);
    const Mat3<T> l = QuaternionToAttitude(attitude);
    const Vec3<T> x_b = l.transpose() * reference_n_.cast<T>();
    const Vec3<T> pred = Measure(p, x_b);
    for (int i = 0; i < 3; ++i) residual[i] = (pred[i] - T(mean_[i])) * T(inv_sigma_[i]);
    return true;
  }

  static ceres::CostFunction* Create(const Vec3<double>& mean, const Vec3<double>& sigma,
                                     const Vec3<double>& reference_n) {
    return new ceres::AutoDiffCostFunction<StaticMeanCost, 3, kBiasBlockSize, kScaleMisalignSize<kSensor>, 4>(
        new StaticMeanCost(mean, sigma, reference_n));
  }

 private:
  Vec3<double> mean_;
  Vec3<double> inv_sigma_;
  Vec3<double> reference_n_;
};

using StaticAccCost = StaticMeanCost<Sensor::kAcc>;
using StaticGyroCost = StaticMeanCost<Sensor::kGyro>;

}  // namespace simucal
