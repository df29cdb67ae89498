#include "src/methods/handheld_start.h"

#include <Eigen/QR>

#include "src/methods/closed_form.h"
#include "src/model/frames.h"
#include "src/model/sensor_model.h"
#include "src/model/strapdown.h"

namespace simucal {

namespace {

constexpr int kAccIterations = 4;
constexpr int kGyroIterations = 2;  // least-squares updates (each after integrating the motions)

// Least squares h x = z; false (x untouched) when h is rank-deficient.
bool SolveFullRank(const Eigen::MatrixXd& h, const Eigen::VectorXd& z, Eigen::VectorXd* x) {
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(h);
  if (qr.rank() < h.cols()) return false;
  *x = qr.solve(z);
  return true;
}

// Step 1: the accelerometer triad from the scalar relation of the statics.
Triad StartAccelerometers(const RunMeasurements& m, double g) {
  Triad acc;
  const int n = static_cast<int>(m.statics.size());
  for (int iteration = 0; iteration < kAccIterations; ++iteration) {
    const TriadCorrection<double> correct(acc);
    Eigen::MatrixXd h(n, 9);
    Eigen::VectorXd dz(n);
    for (int s = 0; s < n; ++s) {
      const Vec3<double> w = correct.Reading(m.statics[s].acc_mps2);
      h.row(s) = ScalarRow(w.normalized(), g);
      dz[s] = (w.squaredNorm() - g * g) / (2.0 * g * g);
    }
    Eigen::VectorXd x;
    if (!SolveFullRank(h, dz, &x)) break;
    acc = Compose(acc, TriadFromScalar(x));
  }
  return acc;
}

// The body rotation of a motion through the corrected gyros and, when
// sensitivity is given, S = sum_k B_k D(v_k) (Stage4GyroIndirect's sum).
Mat3<double> Carry(const TurnMeasurement& t, const TriadCorrection<double>& gyro,
                   Eigen::Matrix<double, 3, 9>* sensitivity) {
  StrapdownIntegrator<double> integ;
  for (size_t k = 0; k < t.dtheta.size(); ++k) {
    const Vec3<double> v = gyro.Increment(t.dtheta[k], t.dt_s[k]);
    if (sensitivity != nullptr) AddTimesGyroSensitivity(integ.body() * ExpSO3<double>(0.5 * v), v, sensitivity);
    integ.Add(v, t.dt_s[k]);
  }
  return integ.body();
}

// Step 3: the gyro scale factors and angles from the motions; *rotations
// gets each motion's body rotation through the final gyro model.
Triad StartGyroScaleAngles(const RunMeasurements& m, const std::vector<Vec3<double>>& up, Triad gyro,
                           std::vector<Mat3<double>>* rotations) {
  const int n = static_cast<int>(m.turns.size());
  rotations->assign(n, Mat3<double>::Identity());
  for (int iteration = 0;; ++iteration) {
    const TriadCorrection<double> correct(gyro);
    const bool last = iteration == kGyroIterations;
    Eigen::MatrixXd h(3 * n, 9);
    Eigen::VectorXd r(3 * n);
    for (int i = 0; i < n; ++i) {
      const TurnMeasurement& t = m.turns[i];
      Eigen::Matrix<double, 3, 9> s = Eigen::Matrix<double, 3, 9>::Zero();
      const Mat3<double> b = Carry(t, correct, last ? nullptr : &s);
      (*rotations)[i] = b;
      const Vec3<double>& u_a = up[t.static_before];
      h.block<3, 9>(3 * i, 0) = -b.transpose() * Skew(u_a) * s;
      r.segment<3>(3 * i) = up[t.static_after] - b.transpose() * u_a;
    }
    Eigen::VectorXd theta;
    if (last || !SolveFullRank(h, r, &theta)) break;
    Triad residual;  // theta = (kG_x, kG_y, kG_z, gam_xy, gam_xz, gam_yx, gam_yz, gam_zx, gam_zy)
    for (int j = 0; j < 3; ++j) residual.scale[j] = theta[j];
    for (int j = 0; j < 6; ++j) residual.misalign[j] = theta[3 + j];
    gyro = Compose(gyro, residual);
  }
  return gyro;
}

}  // namespace

HandheldStart StartHandheld(const RunMeasurements& m, const Site& site, bool model_earth_rate) {
  HandheldStart out;
  Params& p = out.params;
  p.acc = StartAccelerometers(m, site.gravity_mps2);
  const TriadCorrection<double> acc(p.acc);
  std::vector<Vec3<double>> up;
  for (const StaticMeasurement& s : m.statics) up.push_back(acc.Reading(s.acc_mps2).normalized());
  // The motions are integrated with the statics' mean rate as the bias;
  // with Earth rate in the model that mean holds some of it, and the start
  // keeps zero biases.
  Triad motion_gyro;
  double duration = 0.0;
  for (const StaticMeasurement& s : m.statics) {
    motion_gyro.bias += s.gyro_radps * s.duration_s;
    duration += s.duration_s;
  }
  motion_gyro.bias /= duration;
  std::vector<Mat3<double>> rotations;
  motion_gyro = StartGyroScaleAngles(m, up, motion_gyro, &rotations);
  p.gyro = motion_gyro;
  if (model_earth_rate) p.gyro.bias.setZero();
  // The attitudes: the first levelled with an arbitrary azimuth, each next
  // one the previous carried through the motion by the gyros, then levelled.
  for (size_t s = 0; s < m.statics.size(); ++s) {
    Vec3<double> north = up[s].unitOrthogonal();
    if (s > 0) {
      Mat3<double> l = out.attitudes.back();
      for (size_t i = 0; i < m.turns.size(); ++i) {
        if (m.turns[i].static_after == static_cast<int>(s)) l = l * rotations[i];
      }
      north = l.row(0).transpose();
    }
    out.attitudes.push_back(AttitudeFromUpNorth(up[s], north));
  }
  return out;
}

}  // namespace simucal
