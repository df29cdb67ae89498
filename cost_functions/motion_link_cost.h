// Motion link residual (issue 16): over a turn or move between two rests,
// the strapdown integration of the calibrated gyros links the attitude
// before the motion to the attitude after it (the turn residual of
// cost_functions/turn_cost.h, here with every parameter), and the specific
// force at the instrument origin, rotated into n and integrated, equals the
// rest reaction times the duration (the velocity link,
// cost_functions/motion_preintegration.h):
//   r_rot = Log(Exp(-Omega_n T) L_before E Exp(J_E dp) L_after^T)     (3, in n)
//   r_vel = sum_j K_j L_before (V_j + D_j dp) - f_n T                  (3, in n)
//   r = W (r_rot, r_vel),   dp = p - p0,
// with W the square-root information of the two under white noise
// (MotionLinkSqrtInformation): the angle random walk moves both (the
// integrated tilt enters the velocity through the rest reaction), so the six
// are whitened together, not one by one. Parameter blocks: accelerometer
// bias (3), accelerometer scale factors and angles (6), gyro bias (3), gyro
// scale factors and angles (9), gyro g-sensitivity (9), second-order scale
// (3), lever arms (9), time offset (1), the attitudes before and after the
// motion (quaternions, 4 each). A problem that does not estimate an
// extended group holds its block constant.
//
// The autodiff instantiation (47 parameters, 10 blocks) is heavy: Create is
// defined in motion_link_cost.cc, its own translation unit.
#pragma once

#include <ceres/cost_function.h>

#include "cost_functions/motion_preintegration.h"
#include "cost_functions/rotation.h"
#include "src/model/frames.h"

namespace simucal {

struct MotionLinkCost {
  MotionLinkCost(const PreintegratedMotion& motion, const Vec3<double>& earth_rate_n, const Vec3<double>& f_n,
                 const Mat6& sqrt_information)
      : motion_(motion),
        earth_(ExpSO3<double>(-earth_rate_n * motion.duration_s)),
        f_n_(f_n),
        sqrt_information_(sqrt_information) {}

  template <typename T>
  bool operator()(const T* acc_bias, const T* acc_scale_misalign, const T* gyro_bias,
                  const T* gyro_scale_misalign, const T* gyro_gsens, const T* acc_k2, const T* acc_lever,
                  const T* time_offset, const T* before, const T* after, T* residual) const {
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
    const Mat3<T> l_before = QuaternionToAttitude(before);
    const Vec3<T> correction = motion_.body_jacobian.cast<T>() * dp;
    const Mat3<T> pred = earth_.cast<T>() * l_before * motion_.body.cast<T>() * ExpSO3<T>(correction);
    Eigen::Matrix<T, 6, 1> r;
    r.template head<3>() = RotationVector<T>(Mat3<T>(pred * QuaternionToAttitude(after).transpose()));
    r.template tail<3>() = VelocityChange<T>(motion_, l_before, dp, f_n_);
    const Eigen::Matrix<T, 6, 1> w = sqrt_information_.cast<T>() * r;
    for (int i = 0; i < 6; ++i) residual[i] = w[i];
    return true;
  }

  static ceres::CostFunction* Create(const PreintegratedMotion& motion, const Vec3<double>& earth_rate_n,
                                     const Vec3<double>& f_n, const Mat6& sqrt_information);

 private:
  PreintegratedMotion motion_;
  Mat3<double> earth_;
  Vec3<double> f_n_;
  Mat6 sqrt_information_;
};

}  // namespace simucal
