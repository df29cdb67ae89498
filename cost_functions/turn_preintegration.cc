#include "cost_functions/turn_preintegration.h"

#include <cmath>

#include <ceres/jet.h>

#include "src/model/frames.h"
#include "src/model/sensor_model.h"
#include "src/model/strapdown.h"

namespace simucal {

PreintegratedTurn Preintegrate(const TurnMeasurement& turn, const Triad& gyro_at) {
  PreintegratedTurn out;
  TriadToBlock<Sensor::kGyro>(gyro_at, out.p0.data());
  // A^-1 and its derivatives with respect to the 12 parameters (exact, by
  // forward-mode autodiff through the shared model).
  using J12 = ceres::Jet<double, kGyroBlockSize>;
  J12 block[kGyroBlockSize];
  for (int j = 0; j < kGyroBlockSize; ++j) block[j] = J12(out.p0[j], j);
  const Mat3<J12> a_inv_jet = SensorMatrix(TriadFromBlock<Sensor::kGyro>(block)).inverse();
  Mat3<double> a_inv;
  Mat3<double> d_a_inv[kGyroBlockSize];
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      a_inv(r, c) = a_inv_jet(r, c).a;
      for (int j = 0; j < kGyroBlockSize; ++j) d_a_inv[j](r, c) = a_inv_jet(r, c).v[j];
    }
  }
  const Vec3<double> bias = gyro_at.bias;
  Eigen::Matrix<double, 3, kGyroBlockSize> sum = Eigen::Matrix<double, 3, kGyroBlockSize>::Zero();
  Eigen::Matrix<double, 3, kGyroBlockSize> g;
  Mat3<double> body = Mat3<double>::Identity();
  Vec3<double> prev = Vec3<double>::Zero();
  for (size_t k = 0; k < turn.dtheta.size(); ++k) {
    const double dt = turn.dt_s[k];
    const Vec3<double> v = turn.dtheta[k] - bias * dt;
    const Vec3<double> c = a_inv * v;  // CorrectIncrement at p0
    for (int j = 0; j < 3; ++j) g.col(j) = -a_inv.col(j) * dt;
    for (int j = 3; j < kGyroBlockSize; ++j) g.col(j) = d_a_inv[j] * v;
    const Vec3<double> phi = k == 0 ? c : ConingRotationVector(prev, c);
    Mat3<double> exp_phi, right_jacobian;
    ExpAndRightJacobianSO3(phi, &exp_phi, &right_jacobian);
    body = body * exp_phi;
    sum += body * right_jacobian * g;
    prev = c;
    out.duration_s += dt;
  }
  out.body = Orthonormalize(body);
  out.jacobian = out.body.transpose() * sum;
  return out;
}

double CorrectionAngle(const PreintegratedTurn& t, const double* gyro_block) {
  const Eigen::Map<const Eigen::Matrix<double, kGyroBlockSize, 1>> p(gyro_block);
  return (t.jacobian * (p - t.p0)).norm();
}

}  // namespace simucal
