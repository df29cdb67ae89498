// The angle profile of a table motion (a turn of the rotation series or a
// move between set-ups), and the quadrature rule that integrates along it.
//
// A motion by angle A over duration T about a fixed axis follows
//   theta(tau) = A (tau - sin(2 pi tau) / (2 pi)),   tau = t / T in [0, 1],
//   theta'(t)  = A / T (1 - cos(2 pi tau)),
//   theta''(t) = 2 pi A / T^2 sin(2 pi tau),
// rate and acceleration zero at both ends. The simulator moves the table
// this way (src/sim/simulator.cc), and the analytic error relation of stage
// 4 (src/methods/analytic_errors.cc) integrates along the same profile: a
// change here changes both, as it must.
#pragma once

#include <cmath>

#include "src/model/earth.h"

namespace simucal {

// theta(tau) of a motion by angle_rad.
inline double TurnProfileAngle(double angle_rad, double tau) {
  return angle_rad * (tau - std::sin(2.0 * kPi * tau) / (2.0 * kPi));
}

// theta'(t) at tau of a motion by angle_rad over duration_s.
inline double TurnProfileRate(double angle_rad, double duration_s, double tau) {
  return angle_rad / duration_s * (1.0 - std::cos(2.0 * kPi * tau));
}

// theta''(t) at tau of a motion by angle_rad over duration_s (the size
// effect's tangential part, src/model/extended_model.h).
inline double TurnProfileAcceleration(double angle_rad, double duration_s, double tau) {
  return 2.0 * kPi * angle_rad / (duration_s * duration_s) * std::sin(2.0 * kPi * tau);
}

// The 5-point Gauss-Legendre rule on [-1, 1]: integral f ~= sum_q w_q f(x_q),
// exact for polynomials of degree 9. Both users apply it composite (on
// panels short against the profile's curvature).
struct GaussLegendre5 {
  static constexpr int kPoints = 5;
  static constexpr double kNodes[kPoints] = {-0.9061798459386640, -0.5384693101056831, 0.0,
                                             0.5384693101056831, 0.9061798459386640};
  static constexpr double kWeights[kPoints] = {0.2369268850561891, 0.4786286704993665,
                                               0.5688888888888889, 0.4786286704993665,
                                               0.2369268850561891};
};

}  // namespace simucal
