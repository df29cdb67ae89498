// The Earth at the test site (method.md section 2): WGS-84 Earth rate and
// normal gravity; the reaction to gravity sensed at rest, f_n = (0, g, 0).
#pragma once

#include <cmath>
#include <string>

#include "src/model/params.h"

namespace simucal {

constexpr double kEarthRateRadps = 7.292115e-5;  // WGS-84
constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;
constexpr double kStandardGravityMps2 = 9.80665;

// WGS-84 normal gravity by Somigliana's closed formula with the first-order
// free-air term: g = g0(B) - 3.086e-6 h.
double NormalGravity(double latitude_rad, double height_m);

// A given g is checked against normal gravity at the site: the local g
// departs from it by the free-air anomaly, tens of mGal and at most a few
// hundred on the Earth's surface; 500 mGal (5e-3 m/s^2) is beyond every
// such site. A g further off is a mistake (9.81 or 9.80665 typed for the
// local g, a wrong latitude or height), and it is not seen in the data:
// all three accelerometer scale factors absorb it, 1 ppm per mGal, with
// sigmas near 1 ppm (method.md section 2).
inline constexpr double kMaxGravityAnomalyMps2 = 500e-5;
// A site at height 0 may be one whose height was left out (height_m is
// optional): its g is allowed down to normal gravity this high.
inline constexpr double kMaxUnstatedHeightM = 3000.0;

// Empty when gravity_mps2 is a g the site at latitude_rad, height_m can
// have (kMaxGravityAnomalyMps2 about normal gravity; heights up to
// kMaxUnstatedHeightM for height 0); else why not, with the numbers
// ("9.81 m/s^2 is 579 mGal below ..."). latitude_rad NaN: a site of unknown
// latitude (a handheld session without one), whose window spans every
// latitude, the equator kMaxUnstatedHeightM up to the poles at sea level.
std::string ImplausibleGravity(double gravity_mps2, double latitude_rad, double height_m);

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
