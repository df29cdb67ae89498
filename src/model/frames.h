// Frames and rotations (method.md section 2).
//
// Geographic frame n: N-U-E (x north, y up, z east). Attitude L = C_b^n,
// v_n = L v_b; the rows of L are north, up and east written in b.
// Rotations are active and right-handed: R(axis, angle) v turns v about axis.
// A rotation vector phi written in n perturbs an attitude as L' = Exp(phi) L.
#pragma once

#include <cmath>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "src/model/params.h"

namespace simucal {

// Index of each geographic axis in N-U-E.
enum class GeoAxis { kNorth = 0, kUp = 1, kEast = 2 };

inline Vec3<double> GeoUnit(GeoAxis axis) {
  Vec3<double> v = Vec3<double>::Zero();
  v[static_cast<int>(axis)] = 1.0;
  return v;
}

// Skew matrix [v x]: [v x] w = v x w.
template <typename T>
Mat3<T> Skew(const Vec3<T>& v) {
  Mat3<T> m;
  m << T(0), -v[2], v[1], v[2], T(0), -v[0], -v[1], v[0], T(0);
  return m;
}

// Below these |phi|^2 ExpSO3 and RightJacobianSO3 take their series (so
// that autodiff never meets sqrt(0) or 0/0); one pair of thresholds for the
// Eigen definitions and the written-out double versions.
inline constexpr double kExpSO3SeriesTheta2 = 1e-16;
inline constexpr double kRightJacobianSeriesTheta2 = 1e-12;

// Rodrigues' formula; second-order Taylor branch near zero. The
// definition; ExpSO3 evaluates it.
template <typename T>
Mat3<T> RodriguesExpSO3(const Vec3<T>& phi) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T theta2 = phi.squaredNorm();
  const Mat3<T> k = Skew(phi);
  if (theta2 > T(kExpSO3SeriesTheta2)) {
    const T theta = sqrt(theta2);
    return Mat3<T>::Identity() + (sin(theta) / theta) * k +
           ((T(1) - cos(theta)) / theta2) * (k * k);
  }
  return Mat3<T>::Identity() + k + T(0.5) * (k * k);
}

template <typename T>
Mat3<T> ExpSO3(const Vec3<T>& phi) {
  return RodriguesExpSO3<T>(phi);
}

// I + s K + (t K) K for K = [phi x], as Eigen evaluates RodriguesExpSO3's
// and RightJacobianSO3's expressions for double, bit for bit: Eigen forms
// t (K K) as (t K) K, each entry of which is one product here (the others
// are products with K's zeros), and adds s K to the identity's 0 or 1
// first (0 + s K maps -0 to +0, kept).
inline Mat3<double> SkewPolynomialSO3(const Vec3<double>& phi, double s, double t) {
  const double x = phi[0], y = phi[1], z = phi[2];
  const double tx = t * x, ty = t * y, tz = t * z;
  Mat3<double> r;
  r << 1.0 + (-(tz * z) - ty * y), (0.0 - s * z) + ty * x, (0.0 + s * y) + tz * x,  //
      (0.0 + s * z) + tx * y, 1.0 + (-(tz * z) - tx * x), (0.0 - s * x) + tz * y,    //
      (0.0 - s * y) + tx * z, (0.0 + s * x) + ty * z, 1.0 + (-(ty * y) - tx * x);
  return r;
}

// For double, RodriguesExpSO3's very operations written out, the same bits
// (FramesTest.ExpSO3IsRodriguesBitForBit, signed zeros included): without
// the products over K's zeros a rotation costs 19 ns instead of 27 (issue
// 18: every turn sample of the closed forms and the preintegration).
template <>
inline Mat3<double> ExpSO3<double>(const Vec3<double>& phi) {
  const double theta2 = phi.squaredNorm();
  double a = 1.0, b = 0.5;
  if (theta2 > kExpSO3SeriesTheta2) {
    const double theta = std::sqrt(theta2);
    a = std::sin(theta) / theta;
    b = (1.0 - std::cos(theta)) / theta2;
  }
  return SkewPolynomialSO3(phi, a, b);
}

// ExpSO3 for hot loops over sample increments that may differ from it by
// rounding (the consistency trials' closed form, issue 18): the same
// Rodrigues formula written R = cos(t) I + a [phi x] + b phi phi^T, with
// a = sin(t) / t and b = (1 - cos(t)) / t^2 by their series when
// t = |phi| <= 0.02 rad (the first terms left out, t^8 / 9! and t^8 / 10!,
// below 1e-19): no sqrt, no trig. Larger angles by ExpSO3.
inline Mat3<double> ExpSO3Small(const Vec3<double>& phi) {
  const double t2 = phi.squaredNorm();
  if (t2 > 4e-4) return ExpSO3<double>(phi);
  const double a = 1.0 - t2 * (1.0 / 6.0 - t2 * (1.0 / 120.0 - t2 * (1.0 / 5040.0)));
  const double b = 0.5 - t2 * (1.0 / 24.0 - t2 * (1.0 / 720.0 - t2 * (1.0 / 40320.0)));
  const double c = 1.0 - b * t2;
  const double x = phi[0], y = phi[1], z = phi[2];
  Mat3<double> r;
  r << c + b * x * x, b * x * y - a * z, b * x * z + a * y,  //
      b * x * y + a * z, c + b * y * y, b * y * z - a * x,   //
      b * x * z - a * y, b * y * z + a * x, c + b * z * z;
  return r;
}

// Right Jacobian of SO(3): Exp(phi + d) ~= Exp(phi) Exp(J_r(phi) d); the
// left one is J_r(-phi) (the integral of Exp(s phi) over s in [0, 1]).
// Templated so that the velocity link's preintegration differentiates it.
template <typename T>
Mat3<T> RightJacobianSO3(const Vec3<T>& phi) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T theta2 = phi.squaredNorm();
  const Mat3<T> k = Skew(phi);
  if (theta2 < T(kRightJacobianSeriesTheta2)) return Mat3<T>::Identity() - T(0.5) * k + T(1.0 / 6.0) * k * k;
  const T theta = sqrt(theta2);
  return Mat3<T>::Identity() - ((T(1.0) - cos(theta)) / theta2) * k + ((theta - sin(theta)) / (theta2 * theta)) * k * k;
}

// ExpSO3<double>(phi) and RightJacobianSO3<double>(phi) at once, bit for
// bit those two (FramesTest.ExpAndRightJacobianAreTheTwoBitForBit): one
// sqrt and one sin and cos for both, each written out by SkewPolynomialSO3. For the loops that take both of each
// sample's rotation vector (the turns' and motions' preintegration).
inline void ExpAndRightJacobianSO3(const Vec3<double>& phi, Mat3<double>* exp, Mat3<double>* right_jacobian) {
  const double theta2 = phi.squaredNorm();
  double a = 1.0, b = 0.5;     // Exp:  I + a K + b K^2
  double c1 = 0.5, c2 = 1.0 / 6.0;  // J_r: I - c1 K + c2 K^2
  // Each one's branch, as its definition decides it (NaN too).
  const bool exp_closed = theta2 > kExpSO3SeriesTheta2, jacobian_closed = !(theta2 < kRightJacobianSeriesTheta2);
  if (exp_closed || jacobian_closed) {
    const double theta = std::sqrt(theta2);
    const double sin_theta = std::sin(theta), cos_theta = std::cos(theta);
    if (exp_closed) {
      a = sin_theta / theta;
      b = (1.0 - cos_theta) / theta2;
    }
    if (jacobian_closed) {
      c1 = (1.0 - cos_theta) / theta2;
      c2 = (theta - sin_theta) / (theta2 * theta);
    }
  }
  *exp = SkewPolynomialSO3(phi, a, b);
  *right_jacobian = SkewPolynomialSO3(phi, -c1, c2);  // I - c1 K: 0 - c1 K is 0 + (-c1) K
}

// Rotation vector of a rotation matrix (double only: used by the simulator
// and by diagnostics, not inside autodiff). Correct up to and at pi.
Vec3<double> LogSO3(const Mat3<double>& r);

// Rotation by angle_rad about a unit axis.
template <typename T>
Mat3<T> RotationAbout(const Vec3<T>& unit_axis, const T& angle_rad) {
  return ExpSO3<T>(unit_axis * angle_rad);
}

// Attitude from the directions of geographic up and north written in b:
// up is kept exactly (normalised), north made orthogonal to it by
// Gram-Schmidt, east = north x up; rows of L = (north, up, east).
template <typename T>
Mat3<T> AttitudeFromUpNorth(const Vec3<T>& up_b, const Vec3<T>& north_b) {
  const Vec3<T> u = up_b.normalized();
  const Vec3<T> n = (north_b - u * u.dot(north_b)).normalized();
  const Vec3<T> e = n.cross(u);
  Mat3<T> l;
  l.row(0) = n.transpose();
  l.row(1) = u.transpose();
  l.row(2) = e.transpose();
  return l;
}

// Up and north of an attitude, written in b (second and first rows of L).
inline Vec3<double> UpOf(const Mat3<double>& l) { return l.row(1).transpose(); }
inline Vec3<double> NorthOf(const Mat3<double>& l) { return l.row(0).transpose(); }

// Angle of the rotation between two attitudes, rad.
double AngleBetween(const Mat3<double>& l1, const Mat3<double>& l2);

// Re-orthonormalises a rotation matrix (nearest rotation, by SVD).
Mat3<double> Orthonormalize(const Mat3<double>& r);

}  // namespace simucal
