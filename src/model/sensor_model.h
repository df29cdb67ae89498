// The sensor error model, written once (method.md section 3).
//
//   y = A x + b,   A = S M,   S = diag(1 + k),   rows of M the unit axes (P1):
//     e_x = ( cos a_xy cos a_xz,  sin a_xy,           cos a_xy sin a_xz )
//     e_y = ( sin a_yx,           cos a_yx cos a_yz,  cos a_yx sin a_yz )
//     e_z = ( sin a_zx,           cos a_zx sin a_zy,  cos a_zx cos a_zy )
// For increments over dt: dy = A * integral(x dt) + b dt.
// Composition of two calibrations (method.md 5.6): A = A1 A2, b = b1 + A1 b2,
// where the second is the residual model of data corrected by the first.
//
// Everything is templated on the scalar so that the closed-form methods,
// the simulator and the Ceres autodiff functors share one copy.
#pragma once

#include <cmath>
#include <vector>

#include <Eigen/Core>
#include <Eigen/LU>

#include "src/model/params.h"

namespace simucal {

// Unit sensitive axes, one a row, from the six axis angles (P1).
template <typename T>
Mat3<T> AxisRows(const Eigen::Matrix<T, 6, 1>& a) {
  using std::cos;
  using std::sin;
  Mat3<T> m;
  m(0, 0) = cos(a[kXY]) * cos(a[kXZ]);
  m(0, 1) = sin(a[kXY]);
  m(0, 2) = cos(a[kXY]) * sin(a[kXZ]);
  m(1, 0) = sin(a[kYX]);
  m(1, 1) = cos(a[kYX]) * cos(a[kYZ]);
  m(1, 2) = cos(a[kYX]) * sin(a[kYZ]);
  m(2, 0) = sin(a[kZX]);
  m(2, 1) = cos(a[kZX]) * sin(a[kZY]);
  m(2, 2) = cos(a[kZX]) * cos(a[kZY]);
  return m;
}

// A = diag(1 + k) M.
template <typename T>
Mat3<T> SensorMatrix(const TriadParams<T>& p) {
  Mat3<T> m = AxisRows(p.misalign);
  for (int r = 0; r < 3; ++r) m.row(r) *= (T(1) + p.scale[r]);
  return m;
}

// Reading of a triad sensing the true vector x (f_b or omega_b): y = A x + b.
template <typename T>
Vec3<T> Measure(const TriadParams<T>& p, const Vec3<T>& x) {
  return SensorMatrix(p) * x + p.bias;
}

// Increment reading over dt of the true integral x_int = integral(x dt).
template <typename T>
Vec3<T> MeasureIncrement(const TriadParams<T>& p, const Vec3<T>& x_int, const T& dt) {
  return SensorMatrix(p) * x_int + p.bias * dt;
}

// The inverse of the model for many readings of one triad: A^-1 formed once
// (A costs twelve sines and cosines), the same numbers as Correct and
// CorrectIncrement, which use it.
template <typename T>
class TriadCorrection {
 public:
  explicit TriadCorrection(const TriadParams<T>& p) : a_inv_(SensorMatrix(p).inverse()), bias_(p.bias) {}
  // x = A^-1 (y - b).
  Vec3<T> Reading(const Vec3<T>& y) const { return a_inv_ * (y - bias_); }
  // integral(x dt) = A^-1 (dy - b dt).
  Vec3<T> Increment(const Vec3<T>& dy, const T& dt) const { return a_inv_ * (dy - bias_ * dt); }

 private:
  Mat3<T> a_inv_;
  Vec3<T> bias_;
};

// Inverse of Measure: x = A^-1 (y - b).
template <typename T>
Vec3<T> Correct(const TriadParams<T>& p, const Vec3<T>& y) {
  return TriadCorrection<T>(p).Reading(y);
}

// Inverse of MeasureIncrement: integral(x dt) = A^-1 (dy - b dt).
template <typename T>
Vec3<T> CorrectIncrement(const TriadParams<T>& p, const Vec3<T>& dy, const T& dt) {
  return TriadCorrection<T>(p).Increment(dy, dt);
}

// Reads (k, angles) back from a model matrix A and bias b (method.md 3):
// k_p = |row p| - 1, angles by inverting (P1) on the normalised row.
template <typename T>
TriadParams<T> FromMatrix(const Mat3<T>& a, const Vec3<T>& b) {
  using std::asin;
  using std::atan2;
  TriadParams<T> p;
  p.bias = b;
  Mat3<T> e;
  for (int r = 0; r < 3; ++r) {
    const T norm = a.row(r).norm();
    p.scale[r] = norm - T(1);
    e.row(r) = a.row(r) / norm;
  }
  p.misalign[kXY] = asin(e(0, 1));
  p.misalign[kXZ] = atan2(e(0, 2), e(0, 0));
  p.misalign[kYX] = asin(e(1, 0));
  p.misalign[kYZ] = atan2(e(1, 2), e(1, 1));
  p.misalign[kZX] = asin(e(2, 0));
  p.misalign[kZY] = atan2(e(2, 1), e(2, 2));
  return p;
}

// The exact composition of a first calibration with the residual model of
// the data it corrected: A = A1 A2, b = b1 + A1 b2 (method.md 5.6).
template <typename T>
TriadParams<T> Compose(const TriadParams<T>& first, const TriadParams<T>& second) {
  const Mat3<T> a1 = SensorMatrix(first);
  return FromMatrix<T>(a1 * SensorMatrix(second), first.bias + a1 * second.bias);
}

template <typename T>
ImuParams<T> Compose(const ImuParams<T>& first, const ImuParams<T>& second) {
  ImuParams<T> out;
  out.acc = Compose(first.acc, second.acc);
  out.gyro = Compose(first.gyro, second.gyro);
  return out;
}

// An iterative method's list of residual models (contract.md
// "iterations") composed into the estimates after 1, 2, ... iterations.
inline std::vector<Params> ComposeIterations(const std::vector<Params>& iterations) {
  std::vector<Params> out;
  for (size_t k = 0; k < iterations.size(); ++k) {
    out.push_back(k == 0 ? iterations[0] : Compose(out.back(), iterations[k]));
  }
  return out;
}

}  // namespace simucal
