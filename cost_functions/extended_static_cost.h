// Static residuals with the extended model (issue 16): the mean
// accelerometer and gyro outputs of a static against the extended model
// (src/model/extended_model.h) of gravity and Earth rate in the static's
// attitude L, whitened by the 1-sigma of each mean:
//   r_acc  = (MeasureAccExtended(A_a, k2, r; omega = L^T Omega_n, alpha = 0,
//             f = L^T f_n) - mean_acc) / sigma_acc                       (3)
//   r_gyro = (A_g L^T Omega_n + b_g + G L^T f_n - mean_gyro) / sigma_gyro (3)
// At rest the size effect is Earth rate's centripetal part only (below
// 1e-10 m/s^2 for 10 cm) and the time offset nothing. Parameter blocks: the
// triad's bias and scale-and-misalignment blocks, the extended groups that
// act at rest (k2 and the lever arms; G), the attitude.
#pragma once

#include <ceres/autodiff_cost_function.h>

#include "cost_functions/rotation.h"
#include "src/model/extended_model.h"

namespace simucal {

struct StaticAccExtendedCost {
  StaticAccExtendedCost(const Vec3<double>& mean, const Vec3<double>& sigma, const Vec3<double>& f_n,
                        const Vec3<double>& earth_rate_n)
      : mean_(mean), inv_sigma_(sigma.cwiseInverse()), f_n_(f_n), earth_rate_n_(earth_rate_n) {}

  template <typename T>
  bool operator()(const T* bias, const T* scale_misalign, const T* acc_k2, const T* acc_lever, const T* attitude,
                  T* residual) const {
    const TriadParams<T> p = TriadFromBlocks<Sensor::kAcc>(bias, scale_misalign);
    ExtendedParams<T> ext;
    for (int i = 0; i < 3; ++i) ext.acc_k2[i] = acc_k2[i];
    for (int i = 0; i < 9; ++i) ext.acc_lever_m(i / 3, i % 3) = acc_lever[i];
    const Mat3<T> l = QuaternionToAttitude(attitude);
    Kinematics<T> x;
    x.omega_b = l.transpose() * earth_rate_n_.cast<T>();
    x.f_b = l.transpose() * f_n_.cast<T>();
    const Vec3<T> pred = MeasureAccExtended(p, ext, x);
    for (int i = 0; i < 3; ++i) residual[i] = (pred[i] - T(mean_[i])) * T(inv_sigma_[i]);
    return true;
  }

  static ceres::CostFunction* Create(const Vec3<double>& mean, const Vec3<double>& sigma, const Vec3<double>& f_n,
                                     const Vec3<double>& earth_rate_n) {
    return new ceres::AutoDiffCostFunction<StaticAccExtendedCost, 3, kBiasBlockSize, kAccScaleMisalignSize,
                                           ExtGroupSize(ExtGroup::kAccK2), ExtGroupSize(ExtGroup::kAccLever), 4>(
        new StaticAccExtendedCost(mean, sigma, f_n, earth_rate_n));
  }

 private:
  Vec3<double> mean_;
  Vec3<double> inv_sigma_;
  Vec3<double> f_n_;
  Vec3<double> earth_rate_n_;
};

struct StaticGyroExtendedCost {
  StaticGyroExtendedCost(const Vec3<double>& mean, const Vec3<double>& sigma, const Vec3<double>& earth_rate_n,
                         const Vec3<double>& f_n)
      : mean_(mean), inv_sigma_(sigma.cwiseInverse()), earth_rate_n_(earth_rate_n), f_n_(f_n) {}

  template <typename T>
  bool operator()(const T* bias, const T* scale_misalign, const T* gyro_gsens, const T* attitude,
                  T* residual) const {
    const TriadParams<T> p = TriadFromBlocks<Sensor::kGyro>(bias, scale_misalign);
    ExtendedParams<T> ext;
    for (int i = 0; i < 9; ++i) ext.gyro_gsens(i / 3, i % 3) = gyro_gsens[i];
    const Mat3<T> l = QuaternionToAttitude(attitude);
    const Vec3<T> pred =
        MeasureGyroExtended(p, ext, Vec3<T>(l.transpose() * earth_rate_n_.cast<T>()), Vec3<T>(l.transpose() * f_n_.cast<T>()));
    for (int i = 0; i < 3; ++i) residual[i] = (pred[i] - T(mean_[i])) * T(inv_sigma_[i]);
    return true;
  }

  static ceres::CostFunction* Create(const Vec3<double>& mean, const Vec3<double>& sigma,
                                     const Vec3<double>& earth_rate_n, const Vec3<double>& f_n) {
    return new ceres::AutoDiffCostFunction<StaticGyroExtendedCost, 3, kBiasBlockSize, kGyroScaleMisalignSize,
                                           ExtGroupSize(ExtGroup::kGyroGSens), 4>(
        new StaticGyroExtendedCost(mean, sigma, earth_rate_n, f_n));
  }

 private:
  Vec3<double> mean_;
  Vec3<double> inv_sigma_;
  Vec3<double> earth_rate_n_;
  Vec3<double> f_n_;
};

}  // namespace simucal
