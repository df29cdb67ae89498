#include "cost_functions/motion_preintegration.h"

#include <cmath>
#include <vector>

#include <ceres/jet.h>
#include <Eigen/Cholesky>
#include <glog/logging.h>

#include "src/model/extended_model.h"
#include "src/model/frames.h"
#include "src/model/strapdown.h"

namespace simucal {

namespace {

using MotionJet = ceres::Jet<double, kMotionParams>;

void Split(const Vec3<MotionJet>& x, Vec3<double>* value, MotionJacobian* jacobian) {
  for (int r = 0; r < 3; ++r) {
    (*value)[r] = x[r].a;
    jacobian->row(r) = x[r].v.transpose();
  }
}

}  // namespace

MotionVector MotionParams(const Params& p, const Extended& e) {
  MotionVector v;
  TriadToBlock<Sensor::kAcc>(p.acc, v.data() + kMotionAccOffset);
  TriadToBlock<Sensor::kGyro>(p.gyro, v.data() + kMotionGyroOffset);
  ExtendedToBlock(e, v.data() + kMotionExtOffset);
  return v;
}

PreintegratedMotion PreintegrateMotion(const TurnMeasurement& motion, const Params& at, const Extended& ext_at,
                                       const Vec3<double>& earth_rate_n) {
  PreintegratedMotion out;
  out.p0 = MotionParams(at, ext_at);
  out.modelled = ext_at.modelled;
  MotionJet p[kMotionParams];
  for (int j = 0; j < kMotionParams; ++j) p[j] = MotionJet(out.p0[j], j);
  ImuParams<MotionJet> params;
  params.acc = TriadFromBlock<Sensor::kAcc>(p + kMotionAccOffset);
  params.gyro = TriadFromBlock<Sensor::kGyro>(p + kMotionGyroOffset);
  const ExtendedParams<MotionJet> ext = ExtendedFromBlock(p + kMotionExtOffset, ext_at.modelled);
  const int n = static_cast<int>(motion.dtheta.size());
  std::vector<Vec3<MotionJet>> c(n), d(n);
  CorrectStretch(params, ext, n, motion.dt_s.data(), motion.dtheta.data(), motion.dv.data(), c.data(), d.data());

  const double rate = earth_rate_n.norm();
  const Mat3<double> k = rate > 0.0 ? Skew<double>(earth_rate_n / rate) : Mat3<double>::Zero();
  out.earth = {Mat3<double>::Identity(), -k, k * k};

  Mat3<double> body = Mat3<double>::Identity();
  MotionJacobian s = MotionJacobian::Zero();  // S_k
  double elapsed = 0.0;
  for (int i = 0; i < n; ++i) {
    // phi_k (coning-corrected) and the velocity increment in the frame of
    // E_{k-1}, both as Jets: their first-order derivatives exact.
    const Vec3<MotionJet> phi_j = i == 0 ? c[i] : ConingRotationVector(c[i - 1], c[i]);
    Vec3<MotionJet> dvb_j = RightJacobianSO3<MotionJet>(Vec3<MotionJet>(-phi_j)) * d[i];
    if (i > 0) dvb_j += (c[i - 1].cross(d[i]) + d[i - 1].cross(c[i])) / MotionJet(12.0);
    Vec3<double> phi, dvb;
    MotionJacobian g_phi, ddvb;
    Split(phi_j, &phi, &g_phi);
    Split(dvb_j, &dvb, &ddvb);
    const Vec3<double> u = body * dvb;
    const MotionJacobian du = -Skew(u) * s + body * ddvb;
    const double t_mid = elapsed + 0.5 * motion.dt_s[i];
    const double w[3] = {1.0, std::sin(rate * t_mid), 1.0 - std::cos(rate * t_mid)};
    for (int j = 0; j < 3; ++j) {
      out.velocity[j] += w[j] * u;
      out.velocity_jacobian[j] += w[j] * du;
    }
    Mat3<double> exp_phi, right_jacobian;
    ExpAndRightJacobianSO3(phi, &exp_phi, &right_jacobian);
    body = body * exp_phi;
    s += body * right_jacobian * g_phi;
    elapsed += motion.dt_s[i];
  }
  out.duration_s = elapsed;
  out.body = Orthonormalize(body);
  out.body_jacobian = out.body.transpose() * s;
  return out;
}

Vec3<double> VelocityLinkSigma(double vrw_mps_sqrt_s, double arw_rad_sqrt_s, double duration_s,
                               double gravity_mps2) {
  const double white = vrw_mps_sqrt_s * vrw_mps_sqrt_s * duration_s;
  const double tilt = gravity_mps2 * gravity_mps2 * arw_rad_sqrt_s * arw_rad_sqrt_s * duration_s * duration_s *
                      duration_s / 3.0;
  // n is N-U-E: the tilt moves the rest reaction along north and east only.
  return Vec3<double>(std::sqrt(white + tilt), std::sqrt(white), std::sqrt(white + tilt));
}

Mat6 MotionLinkSqrtInformation(double vrw_mps_sqrt_s, double arw_rad_sqrt_s, double duration_s,
                               const Vec3<double>& f_n, double floor_rad, double floor_mps) {
  const double t = duration_s, arw2 = arw_rad_sqrt_s * arw_rad_sqrt_s, vrw2 = vrw_mps_sqrt_s * vrw_mps_sqrt_s;
  const Mat3<double> f = -Skew(f_n);
  const Mat3<double> i3 = Mat3<double>::Identity();
  Mat6 c;
  c.topLeftCorner<3, 3>() = (arw2 * t + floor_rad * floor_rad) * i3;
  c.bottomLeftCorner<3, 3>() = arw2 * t * t / 2.0 * f;
  c.topRightCorner<3, 3>() = c.bottomLeftCorner<3, 3>().transpose();
  c.bottomRightCorner<3, 3>() = arw2 * t * t * t / 3.0 * f * f.transpose() + (vrw2 * t + floor_mps * floor_mps) * i3;
  const Eigen::LLT<Mat6> llt(c);
  CHECK(llt.info() == Eigen::Success) << "motion link covariance not positive definite";
  return llt.matrixL().solve(Mat6::Identity());
}

}  // namespace simucal
