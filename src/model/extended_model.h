// The extended sensor model (issue 16): the paper's y = A x + b
// (sensor_model.h) with the terms of extended_params.h, written once and
// templated on the scalar, forward (the simulator) and inverse (apply, the
// preintegrated motions of cost_functions/).
//
// At one instant, in the instrument frame b, at the instrument origin O:
// omega the inertial angular rate of b, alpha = d omega / dt, f the specific
// force at O. Accelerometer i (sensitive axis e_i, row i of M_a) sits at r_i
// from O and senses the specific force at its own position (size effect):
//   u_i    = e_i . (f + alpha x r_i + omega x (omega x r_i))
//   y_acc_i = (1 + kA_i) u_i + k2_i u_i^2 + dw_i
// (so k2_i multiplies (M_a f)_i^2, the contract's term, with the size effect
// inside the square). The gyros sense
//   y_gyro = A_g omega + b_g + G f.
// Time offset tau, the gyro samples' time minus the accelerometers': the
// accelerometers are the time base; a log row stamped t holds the
// accelerometer sample over (t_prev, t] and the gyro sample over
// (t_prev + tau, t + tau] of that time base. With G, k2, r and tau zero all
// of this is y = A x + b.
//
// Increments integrate the rate model over the sample's interval. The
// inverse works on a stretch of consecutive samples (CorrectStretch): the
// time offset needs the neighbouring gyro samples and the size effect the
// angular acceleration, which only differences of rates give.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Core>
#include <Eigen/LU>

#include "src/model/extended_params.h"
#include "src/model/sensor_model.h"

namespace simucal {

// What the unit undergoes at one instant, in b, at the origin.
template <typename T>
struct Kinematics {
  Vec3<T> omega_b = Vec3<T>::Zero();  // inertial angular rate, rad/s
  Vec3<T> alpha_b = Vec3<T>::Zero();  // its derivative, rad/s^2
  Vec3<T> f_b = Vec3<T>::Zero();      // specific force at the origin, m/s^2
};

// The size effect along each accelerometer's axis,
//   s_i = e_i . (alpha x r_i + omega x (omega x r_i)),
// e_i row i of axes (M_a), r_i row i of lever_m.
template <typename T>
Vec3<T> SizeEffect(const Mat3<T>& axes, const Mat3<T>& lever_m, const Vec3<T>& omega_b, const Vec3<T>& alpha_b) {
  Vec3<T> s;
  for (int i = 0; i < 3; ++i) {
    const Vec3<T> r = lever_m.row(i).transpose();
    s[i] = axes.row(i).dot(Vec3<T>(alpha_b.cross(r) + omega_b.cross(Vec3<T>(omega_b.cross(r)))));
  }
  return s;
}

// The accelerometer reading (rate) of the extended model.
template <typename T>
Vec3<T> MeasureAccExtended(const TriadParams<T>& acc, const ExtendedParams<T>& ext, const Kinematics<T>& x) {
  const Mat3<T> axes = AxisRows(acc.misalign);
  const Vec3<T> u = axes * x.f_b + SizeEffect(axes, ext.acc_lever_m, x.omega_b, x.alpha_b);
  Vec3<T> y;
  for (int i = 0; i < 3; ++i) y[i] = (T(1) + acc.scale[i]) * u[i] + ext.acc_k2[i] * u[i] * u[i] + acc.bias[i];
  return y;
}

// The gyro reading (rate) of the extended model, at the gyros' own time
// (GyroTime): omega and f at that instant.
template <typename T>
Vec3<T> MeasureGyroExtended(const TriadParams<T>& gyro, const ExtendedParams<T>& ext, const Vec3<T>& omega_b,
                            const Vec3<T>& f_b) {
  return SensorMatrix(gyro) * omega_b + gyro.bias + ext.gyro_gsens * f_b;
}

// The instant the gyros sample when the accelerometers sample at t_acc.
template <typename T>
T GyroTime(const T& t_acc, const ExtendedParams<T>& ext) {
  return t_acc + ext.time_offset_s;
}

// Inverse of MeasureAccExtended for a reading y (a mean over a sample), with
// omega and alpha the sample's mean rate and angular acceleration: the
// specific force at the origin. Per axis the root of
// (1 + kA) u + k2 u^2 = y - dw that is u = (y - dw) / (1 + kA) at k2 = 0,
// 2 c / ((1 + kA) + sqrt((1 + kA)^2 + 4 k2 c)), real while 4 |k2 c| <
// (1 + kA)^2 (any real unit by orders of magnitude; NaN beyond).
template <typename T>
Vec3<T> CorrectAccExtended(const TriadParams<T>& acc, const Mat3<T>& axes, const Mat3<T>& axes_inv,
                           const ExtendedParams<T>& ext, const Vec3<T>& y, const Vec3<T>& omega_b,
                           const Vec3<T>& alpha_b) {
  using std::sqrt;
  Vec3<T> u;
  for (int i = 0; i < 3; ++i) {
    const T c = y[i] - acc.bias[i];
    const T s1 = T(1) + acc.scale[i];
    u[i] = T(2) * c / (s1 + sqrt(s1 * s1 + T(4) * ext.acc_k2[i] * c));
  }
  return axes_inv * (u - SizeEffect(axes, ext.acc_lever_m, omega_b, alpha_b));
}

inline double ScalarPartOf(double x) { return x; }
template <typename J>
double ScalarPartOf(const J& x) {
  return x.a;  // ceres::Jet
}

// The gyro increment of sample k of a stretch moved to the accelerometers'
// time base (the inverse of the time offset): integral of the gyro reading
// over (t_{k-1}, t_k] = Theta(t_k - tau) - Theta(t_{k-1} - tau), Theta the
// cumulative gyro reading through the row stamps (knot j at the end of row
// j, knot -1 at the start of row 0), interpolated by the cubic through the
// four knots around each point (exact at tau = 0: the row itself). Beyond
// the stretch the unit is taken at rest at the edge rows' rates. Cumulative
// sums are taken from knot k - 1, so precision does not depend on the
// stretch's length.
template <typename T>
Vec3<T> TimeShiftedGyroIncrement(int n, const double* dt, const Vec3<double>* rows, int k, const T& tau) {
  auto row_dt = [&](int j) { return dt[std::clamp(j, 0, n - 1)]; };
  auto row = [&](int j) -> const Vec3<double>& { return rows[std::clamp(j, 0, n - 1)]; };
  const int origin = k - 1;
  // The cubic's value at s (seconds after knot `origin`).
  auto cumulative_at = [&](const T& s) -> Vec3<T> {
    const double sv = ScalarPartOf(s);
    int m = origin + 1;                   // X(m-1) < s <= X(m)
    double x_m = row_dt(m), x_m1 = 0.0;  // X(m), X(m-1)
    while (sv > x_m) {
      ++m;
      x_m1 = x_m;
      x_m += row_dt(m);
    }
    while (sv <= x_m1) {
      --m;
      x_m = x_m1;
      x_m1 = x_m - row_dt(m);
    }
    Vec3<double> c_m1 = Vec3<double>::Zero();  // C(m-1), cumulative from the origin
    for (int i = origin + 1; i <= m - 1; ++i) c_m1 += row(i);
    for (int i = m; i <= origin; ++i) c_m1 -= row(i);
    const double x[4] = {x_m1 - row_dt(m - 1), x_m1, x_m, x_m + row_dt(m + 1)};
    const Vec3<double> c[4] = {c_m1 - row(m - 1), c_m1, c_m1 + row(m), c_m1 + row(m) + row(m + 1)};
    Vec3<T> out = Vec3<T>::Zero();
    for (int i = 0; i < 4; ++i) {
      T w(1.0);
      for (int j = 0; j < 4; ++j) {
        if (j != i) w = w * (s - T(x[j])) / T(x[i] - x[j]);
      }
      out += c[i].cast<T>() * w;
    }
    return out;
  };
  return cumulative_at(T(row_dt(k)) - tau) - cumulative_at(-tau);
}

// The inverse of the extended model for a stretch of n consecutive samples
// (increments dtheta, dv over dt): the true integrals c_k of omega and d_k
// of f at the origin over each sample's interval of the accelerometers'
// time base. In order:
//   1. the gyro rows moved to the accelerometer time (TimeShiftedGyroIncrement);
//   2. the rates omega_k = A_g^-1 (g_k - b_g dt - G f0_k dt) / dt, with f0 the
//      paper's A_a^-1 (dv/dt - dw) inside the g-sensitivity;
//   3. the mean angular acceleration of sample k, (omega_{k+1} - omega_{k-1})
//      / (2 dt_k) (at the edges the edge sample repeated);
//   4. d_k = CorrectAccExtended(dv_k / dt_k, omega_k, alpha_k) dt_k;
//   5. c_k = A_g^-1 (g_k - b_g dt - G d_k).
// The approximations (a sample's mean square for the mean of the square in
// k2, the size effect from the rates of step 2, the cubic of step 1) are
// far below any noise at the sample rates of a calibration (tests/model/
// extended_model_test.cc). With no extended term this is the paper's
// inverse, CorrectIncrement, to rounding.
template <typename T>
void CorrectStretch(const ImuParams<T>& p, const ExtendedParams<T>& ext, int n, const double* dt,
                    const Vec3<double>* dtheta, const Vec3<double>* dv, Vec3<T>* c, Vec3<T>* d) {
  if (n <= 0) return;
  const Mat3<T> gyro_inv = SensorMatrix(p.gyro).inverse();
  const Mat3<T> acc_inv = SensorMatrix(p.acc).inverse();
  const Mat3<T> axes = AxisRows(p.acc.misalign);
  const Mat3<T> axes_inv = axes.inverse();
  std::vector<Vec3<T>> gyro(n), omega(n);
  for (int k = 0; k < n; ++k) {
    const T h(dt[k]);
    gyro[k] = TimeShiftedGyroIncrement(n, dt, dtheta, k, ext.time_offset_s);
    const Vec3<T> f0_dt = acc_inv * (dv[k].cast<T>() - p.acc.bias * h);
    omega[k] = gyro_inv * (gyro[k] - p.gyro.bias * h - ext.gyro_gsens * f0_dt) / h;
  }
  for (int k = 0; k < n; ++k) {
    const T h(dt[k]);
    const Vec3<T> alpha = (omega[std::min(k + 1, n - 1)] - omega[std::max(k - 1, 0)]) / (T(2) * h);
    const Vec3<T> y = dv[k].cast<T>() / h;
    d[k] = CorrectAccExtended(p.acc, axes, axes_inv, ext, y, omega[k], alpha) * h;
    c[k] = gyro_inv * (gyro[k] - p.gyro.bias * h - ext.gyro_gsens * d[k]);
  }
}

}  // namespace simucal
