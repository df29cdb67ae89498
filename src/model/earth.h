// The Earth at the test site (method.md section 2): WGS-84 Earth rate and
// normal gravity; the reaction to gravity sensed at rest, f_n = (0, g, 0).
#pragma once

#include <cmath>

#include "src/model/params.h"

namespace simucal {

constexpr double kEarthRateRadps = 7.292115e-5;  // WGS-84
constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;
constexpr double kStandardGravityMps2 = 9.80665;

// WGS-84 normal gravity by Somigliana's closed formula with the first-order
// free-air term: g = g0(B) - 3.086e-6 h.
double NormalGravity(double latitude_rad, double height_m);

// Omega_n = Omega (cos B, sin B, 0) in N-U-E.
inline Vec3<double> EarthRateN(double latitude_rad) {
  return Vec3<double>(kEarthRateRadps * std::cos(latitude_rad),
                      kEarthRateRadps * std::sin(latitude_rad), 0.0);
}

// Specific force sensed at rest, written in n: the support reaction, up.
inline Vec3<double> SpecificForceAtRestN(double gravity_mps2) {
  return Vec3<double>(0.0, gravity_mps2, 0.0);
}

// The site as the model uses it.
struct Site {
  double latitude_rad = 0.0;
  double height_m = 0.0;
  double gravity_mps2 = 9.80665;  // the g in use (given, or normal gravity)

  Vec3<double> EarthRate() const { return EarthRateN(latitude_rad); }
  Vec3<double> SpecificForce() const { return SpecificForceAtRestN(gravity_mps2); }
};

}  // namespace simucal
