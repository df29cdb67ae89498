// Preintegration of a turn for the joint problem (method.md 6, issue 4): the gyro increments are
// integrated once at a linearisation point p0 of the 12 gyro parameters,
// with the first-order correction for other parameters carried along:
//   E_b(p) ~= E0 Exp(J (p - p0)),
// E_b the body factor of the strapdown solution (src/model/strapdown.h), so that
// the turn residual of the joint problem touches 12 + 9 + 1 numbers, not
// the samples. With phi_k the coning-corrected rotation vector of sample k
// and G_k = d(corrected increment k)/dp,
//   J = E_N^T sum_k E_k J_r(phi_k) G_k.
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
