// Preintegration of a turn for the joint problem (method.md 6, issue 4): the gyro increments are
// integrated once at a linearisation point p0 of the 12 gyro parameters,
// with the first-order correction for other parameters carried along:
//   E_b(p) ~= E0 Exp(J (p - p0)),
// E_b the body factor of the strapdown solution (src/model/strapdown.h), so that
// the turn residual of the joint problem touches 12 + 9 + 1 numbers, not
// the samples. With c_k the corrected increment of sample k, phi_k =
// c_k + c_{k-1} x c_k / 12 its coning-corrected rotation vector and
// G_k = dc_k/dp,
//   J = E_N^T sum_k E_k J_r(phi_k) G_k.
// G_k leaves out the derivative of the coning term (its dependence on p
// through c_{k-1} and c_k): the two halves of that derivative cancel for
// equal consecutive increments, so J is exact only to a small first-order
// part (relative up to 3e-5 at 50 Hz, falling as 1/rate^2). The error of the
// correction is err = a |J dp| + C |J dp|^2: on every turn of seeded nav
// and MEMS runs C reached 20 and a 1.4e-5 (tests/problems/joint_test.cc,
// PreintegrationTest), about 2e-9 rad at the 1e-5 rad re-integration
// threshold of the joint problem.
#pragma once

#include <vector>

#include "src/data/measurements.h"
#include "src/model/params.h"

namespace simucal {

struct PreintegratedTurn {
  Eigen::Matrix<double, kGyroBlockSize, 1> p0;  // linearisation point (gyro block)
  Mat3<double> body = Mat3<double>::Identity();  // E0 = E_b(p0)
  Eigen::Matrix<double, 3, kGyroBlockSize> jacobian = Eigen::Matrix<double, 3, kGyroBlockSize>::Zero();
  double duration_s = 0.0;
};

PreintegratedTurn Preintegrate(const TurnMeasurement& turn, const Triad& gyro_at);

// Rotation (rad) that the first-order correction applies for parameters p:
// |J (p - p0)|, the size of the step away from the linearisation point.
double CorrectionAngle(const PreintegratedTurn& t, const double* gyro_block);

}  // namespace simucal
