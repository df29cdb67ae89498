// Preintegration of a motion (a turn of the table, or a handheld move
// between two rests) for the velocity link (issue 16) and for the rotation
// link with every parameter, the extended terms included.
//
// The velocity link. Between two rests the unit's velocity returns to zero,
// so the specific force at the instrument origin O, rotated into n and
// integrated over the motion, equals the rest reaction times the duration:
//   integral of L(t) f(t) dt - f_n T = 0,   f_n = (0, g, 0).
// It holds for any motion of O that starts and ends at rest (the
// acceleration of O integrates to its change of velocity, zero); only
// Coriolis is left out, 2 Omega x (displacement of O), 1.5e-4 m/s per metre
// and zero on a turntable, whose centre is fixed. The simulator puts O on
// every turn axis. The same reason makes a displacement common to the three
// lever arms invisible to the link (it moves O to another point of the unit
// that also starts and ends at rest): the links see the lever arms only
// relative to each other, and a problem that estimates them needs a gauge
// (e.g. accelerometer x at O).
//
// With L(t) = Exp(-Omega_n t) L_before E_b(t) (src/model/strapdown.h) and
// Exp(-Omega_n t) = I - sin(w t) K + (1 - cos(w t)) K^2 (w = |Omega_n|, K
// the skew matrix of Omega_n / w), the integral is sum_j K_j L_before V_j
// with K_0 = I, K_1 = -K, K_2 = K^2 and V_j the body-frame integrals
// weighted by 1, sin(w t), 1 - cos(w t): exact in the Earth rate, and
// L_before stays a free parameter. Per sample k (c_k, d_k the corrected gyro
// and velocity increments of CorrectStretch, phi_k the coning-corrected
// rotation vector), the velocity increment in the frame of E_{k-1} is
//   J_l(phi_k) d_k + (c_{k-1} x d_k + d_{k-1} x c_k) / 12
// (rotation compensation to second order, J_l(phi) = I + [phi]/2 +
// [phi]^2/6 + ..., and two-sample sculling), at the Earth weight of the
// sample's middle.
//
// First order in every parameter p (43: the accelerometer block, the gyro
// block, the 22 extended terms) from one pass at p0: autodiff of the
// shared inverse (CorrectStretch), of the coning-corrected phi_k and of the
// velocity increment above gives G_k = dphi_k/dp and D_k, its derivative,
// per sample; E_k(p) ~= Exp(S_k dp) E_k with S_k = sum_{m<=k} E_m J_r(phi_m)
// G_m (the turn preintegration's J = E_N^T S_N, cost_functions/
// turn_preintegration.h, here with every parameter: the g-sensitivity and
// the time offset move the gyro increments too, and with the coning term's
// derivative, which the turn preintegration leaves out). So the link's
// residual touches these summaries, never the samples, and its first-order
// correction is exact to first order (tests/cost_functions/
// velocity_link_test.cc: the error of the correction is second order).
#pragma once

#include <array>

#include "src/data/measurements.h"
#include "src/model/extended_params.h"
#include "src/model/params.h"

namespace simucal {

// Columns of a motion's Jacobians: the accelerometer block (9, params.h),
// the gyro block (12), the extended terms' flat layout (22, extended_params.h).
constexpr int kMotionAccOffset = 0;
constexpr int kMotionGyroOffset = kAccBlockSize;
constexpr int kMotionExtOffset = kAccBlockSize + kGyroBlockSize;
constexpr int kMotionParams = kMotionExtOffset + kNumExtParams;
using MotionVector = Eigen::Matrix<double, kMotionParams, 1>;
using MotionJacobian = Eigen::Matrix<double, 3, kMotionParams>;
using Mat6 = Eigen::Matrix<double, 6, 6>;

struct PreintegratedMotion {
  MotionVector p0 = MotionVector::Zero();  // linearisation point
  unsigned modelled = 0;                   // the extended groups modelled at p0
  double duration_s = 0.0;
  // Rotation: E_b(p) ~= body Exp(body_jacobian (p - p0)).
  Mat3<double> body = Mat3<double>::Identity();
  MotionJacobian body_jacobian = MotionJacobian::Zero();
  // Velocity: V_j and dV_j/dp, j = 0, 1, 2 the Earth weights 1, sin(w t),
  // 1 - cos(w t); earth[j] the matching K_j.
  std::array<Vec3<double>, 3> velocity{{Vec3<double>::Zero(), Vec3<double>::Zero(), Vec3<double>::Zero()}};
  std::array<MotionJacobian, 3> velocity_jacobian{
      {MotionJacobian::Zero(), MotionJacobian::Zero(), MotionJacobian::Zero()}};
  std::array<Mat3<double>, 3> earth{{Mat3<double>::Identity(), Mat3<double>::Zero(), Mat3<double>::Zero()}};
};

// The 43 parameters of a motion in its column order.
MotionVector MotionParams(const Params& p, const Extended& e);

// One pass over the motion's samples at (at, ext_at); earth_rate_n zero
// for a problem without Earth rate.
PreintegratedMotion PreintegrateMotion(const TurnMeasurement& motion, const Params& at, const Extended& ext_at,
                                       const Vec3<double>& earth_rate_n);

// The velocity change the link predicts at p0 + dp for the attitude before
// the motion, minus the rest reaction's: zero for the true parameters
// (f_n = (0, g, 0)).
template <typename T>
Vec3<T> VelocityChange(const PreintegratedMotion& m, const Mat3<T>& l_before,
                       const Eigen::Matrix<T, kMotionParams, 1>& dp, const Vec3<double>& f_n) {
  Vec3<T> sum = -f_n.cast<T>() * T(m.duration_s);
  for (int j = 0; j < 3; ++j) {
    const Vec3<T> v = m.velocity[j].cast<T>() + m.velocity_jacobian[j].cast<T>() * dp;
    sum += m.earth[j].cast<T>() * (l_before * v);
  }
  return sum;
}

// 1-sigma of the link's velocity change per n axis (N, U, E) under white
// noise: the accelerometers' velocity random walk, vrw sqrt(T) on every
// axis, and the gyros' angle random walk tilting the rest reaction, g arw
// T^(3/2) / sqrt(3) on the two horizontal axes (with arw = 0, the VRW
// alone). The second part is correlated with the rotation link of the same
// motion (covariance g arw^2 T^2 / 2 between the horizontal velocity and
// the tilt at the end), which this diagonal leaves out.
Vec3<double> VelocityLinkSigma(double vrw_mps_sqrt_s, double arw_rad_sqrt_s, double duration_s,
                               double gravity_mps2);

// The square-root information W (lower triangular, W^T W = C^-1) of a
// motion's rotation link (3, in n) and velocity link (3, in n) together,
// under white noise over duration T. The angle random walk phi(t) (in n,
// isotropic) is the rotation link's error at T, and tilts the rest
// reaction, so that the velocity link's error is F integral phi dt plus
// the velocity random walk, F = -[f_n x]:
//   C_rr = arw^2 T I,   C_rv = arw^2 T^2 / 2 F^T,
//   C_vv = arw^2 T^3 / 3 F F^T + vrw^2 T I,
// plus floor_rad^2 and floor_mps^2 on the diagonal (noise-free data). The
// diagonal of C_vv is VelocityLinkSigma's square.
Mat6 MotionLinkSqrtInformation(double vrw_mps_sqrt_s, double arw_rad_sqrt_s, double duration_s,
                               const Vec3<double>& f_n, double floor_rad, double floor_mps);

}  // namespace simucal
