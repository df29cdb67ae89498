// Velocity link residual (issue 16): over a motion between two rests the
// specific force at the instrument origin, rotated into n and integrated,
// equals the rest reaction times the duration
// (cost_functions/motion_preintegration.h):
//   r = W (sum_j K_j L_before (V_j + D_j (p - p0)) - f_n T),   (3, in n)
// W = diag(1 / sigma_n), sigma_n from VelocityLinkSigma (the velocity
// random walk over the motion, and the gyros' tilt of the rest reaction).
// Parameter blocks: accelerometer bias (3), accelerometer scale factors and
// angles (6), gyro bias (3), gyro scale factors and angles (9), gyro
// g-sensitivity (9), second-order scale (3), lever arms (9), time offset
// (1), the attitude before the motion (quaternion, 4). A problem that does
// not model an extended group holds its block constant at zero.
//
// The autodiff instantiation (47 parameters) is heavy: Create is defined in
// velocity_link_cost.cc, its own translation unit.
#pragma once

#include <ceres/cost_function.h>

#include "cost_functions/motion_preintegration.h"
#include "cost_functions/rotation.h"

namespace simucal {

struct VelocityLinkCost {
  VelocityLinkCost(const PreintegratedMotion& motion, const Vec3<double>& f_n, const Vec3<double>& sigma_n)
      : motion_(motion), f_n_(f_n), inv_sigma_(sigma_n.cwiseInverse()) {}

  template <typename T>
  bool operator()(const T* acc_bias, const T* acc_scale_misalign, const T* gyro_bias,
                  const T* gyro_scale_misalign, const T* gyro_gsens, const T* acc_k2, const T* acc_lever,
                  const T* time_offset, const T* before, T* residual) const {
    Eigen::Matrix<T, kMotionParams, 1> p;
    auto put = [&p](int offset, const T* block, int size) {
      for (int i = 0; i < size; ++i) p[offset + i] = block[i];
    };
    put(kMotionAccOffset, acc_bias, kBiasBlockSize);
    put(kMotionAccOffset + kBiasBlockSize, acc_scale_misalign, kAccScaleMisalignSize);
    put(kMotionGyroOffset, gyro_bias, kBiasBlockSize);
    put(kMotionGyroOffset + kBiasBlockSize, gyro_scale_misalign, kGyroScaleMisalignSize);
    const T* groups[kNumExtGroups] = {gyro_gsens, acc_k2, acc_lever, time_offset};
    for (ExtGroup g : kExtGroups) {
      put(kMotionExtOffset + ExtGroupOffset(g), groups[static_cast<int>(g)], ExtGroupSize(g));
    }
    const Eigen::Matrix<T, kMotionParams, 1> dp = p - motion_.p0.cast<T>();
    const Vec3<T> dv = VelocityChange<T>(motion_, QuaternionToAttitude(before), dp, f_n_);
    for (int i = 0; i < 3; ++i) residual[i] = dv[i] * T(inv_sigma_[i]);
    return true;
  }

  static ceres::CostFunction* Create(const PreintegratedMotion& motion, const Vec3<double>& f_n,
                                     const Vec3<double>& sigma_n);

 private:
  PreintegratedMotion motion_;
  Vec3<double> f_n_;
  Vec3<double> inv_sigma_;
};

}  // namespace simucal
