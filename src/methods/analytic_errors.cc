#include "src/methods/analytic_errors.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include <Eigen/Dense>
#include <glog/logging.h>

#include "src/base/enum_names.h"
#include "src/base/error.h"
#include "src/model/frames.h"
#include "src/model/sensor_model.h"
#include "src/model/turn_profile.h"

namespace simucal {

// Notation (method.md 2-3): L = C_b^n of a static with rows n, u, e (north,
// up, east in b); f_n = (0, g, 0), Omega_n = (Omega_N, Omega_U, 0); a triad
// reads y = A x + b, A = diag(1 + k) M, M the unit axes e_p of (P1). A small
// attitude error phi (in n) means L_computed = (I - [phi x]) L, so the
// computed up is u + L^T (phi x e_U) = u - phi_E n + phi_N e and the
// computed north n + phi_E u - phi_U e.

namespace {

constexpr double kTwoPi = 2.0 * kPi;

// The noise-free static means of a run whose sensors are `model`:
// f = A_a L^T f_n + b_a, omega = A_g L^T Omega_n + b_g. Statics in plan
// order, as ExtractMeasurements gives them, so that SelectStatics applies.
RunMeasurements ModelStatics(const Params& model, const AnalyticScene& s) {
  RunMeasurements m;
  for (size_t i = 0; i < s.plan.steps.size(); ++i) {
    if (!s.plan.steps[i].is_static()) continue;
    const Mat3<double>& l = s.attitude[i];
    StaticMeasurement st;
    st.id = s.plan.steps[i].id;
    st.step = static_cast<int>(i);
    st.acc_mps2 = Measure(model.acc, Vec3<double>(l.transpose() * s.site.SpecificForce()));
    st.gyro_radps = Measure(model.gyro, Vec3<double>(l.transpose() * s.site.EarthRate()));
    m.statics.push_back(st);
  }
  return m;
}

void Require(bool ok, const std::string& what) {
  if (!ok) throw InputError("plan: analytic relations: " + what);
}

void SetRelation(std::array<Relation, kNumParams>* r, Sensor sensor, Field field, Relation value) {
  for (int i = 0; i < kNumParams; ++i) {
    if (ParamTable()[i].sensor == sensor && ParamTable()[i].field == field) (*r)[i] = value;
  }
}

// ---------------------------------------------------------------------------
// Stage 1, (P5)-(P6). Axis p reads w_i = (1 + k) g c_i + dw in static i,
// c_i = e_p . u_i the true cos phi, exactly. The stage solves the same rows
// with c_hat_i = w_i[p] / |w_i| (the measured vertical against the nominal
// axis): a least-squares fit of w = A x, rows of A (g c_hat_i, 1),
// x = (1 + k, dw). With A = A0 + dA, A0 rows (g c_i, 1), dA rows (g dc_i, 0)
// and w = A0 x, to first order in dc
//   dx = -(A0^T A0)^-1 A0^T dA x,
// which for one up and one down static is
//   d(kA) = -(w_1 - w_2)/g (dc_1 - dc_2) / (c_1 - c_2)^2,              (P5)
//   d(dw) =  (w_1 - w_2) (c_2 dc_1 - c_1 dc_2) / (c_1 - c_2)^2.         (P6)
// Neglected: terms smaller by dc / (c_1 - c_2), ~1e-5 here.
// To first order in the sensor errors dc = k_p u_p + dw_p/g - u_p dz with
// dz = (|w|^2 - g^2) / (2 g^2) the row (P12): the leading terms cancel for
// an axis near the vertical, leaving the tilt times the other axes' biases
// and angles (Stage1ErrorScale, P7). dc is evaluated from the reading,
// not from that expansion: at small tilt the second-order part (the
// squares of the other axes' readings, ~1e-8) is no longer negligible.
void PredictStage1(const Triad& model, const RunMeasurements& m, const StaticSelection& sel,
                   const AnalyticScene& s, Triad* est) {
  const double g = s.site.gravity_mps2;
  const Mat3<double> axes = AxisRows(model.misalign);
  for (int p = 0; p < 3; ++p) {
    Require(!sel.up[p].empty() && !sel.down[p].empty(), "stage 1 needs an up and a down static per axis");
    std::vector<int> rows = sel.up[p];
    rows.insert(rows.end(), sel.down[p].begin(), sel.down[p].end());
    const int n = static_cast<int>(rows.size());
    Eigen::MatrixXd a0(n, 2), da = Eigen::MatrixXd::Zero(n, 2);
    for (int r = 0; r < n; ++r) {
      const StaticMeasurement& st = m.statics[rows[r]];
      const double c = axes.row(p).dot(UpOf(s.attitude[st.step]));
      const double c_hat = st.acc_mps2[p] / st.acc_mps2.norm();
      a0(r, 0) = g * c;
      a0(r, 1) = 1.0;
      da(r, 0) = g * (c_hat - c);
    }
    const Eigen::Vector2d x(1.0 + model.scale[p], model.bias[p]);
    const Eigen::Vector2d dx = -(a0.transpose() * a0).ldlt().solve(a0.transpose() * (da * x));
    est->scale[p] = model.scale[p] + dx[0];
    est->bias[p] = model.bias[p] + dx[1];
  }
}

// ---------------------------------------------------------------------------
// Stage 2, (P9)-(P11). After stage 1 the corrected readings of a pair static
// are w_j / g = (1 + kappa_j) c_j + beta_j / g, with the residual scale and
// bias kappa_j = (1 + k_j)/(1 + k_hat_j) - 1, beta_j = (dw_j - dw_hat_j)/(1 + k_hat_j)
// (exactly; minus the stage-1 errors to first order) and c_j = e_j . u.
// Let n_P be the normal of the plane of the pair's true axes e_a, e_b,
// o = u . n_P the out-of-plane tilt and rho = sqrt(1 - o^2) the length of
// the in-plane part of u. Then exactly c_j = rho cos(alpha'_j), alpha'_j the
// in-plane angle of axis j from the vertical, and theta = beta' - alpha'
// (both axes on the same side of the in-plane vertical). The stage
// computes x_j = w_j / (g rho_m) with rho_m = sqrt(1 - (w_r/g)^2) from the
// third accelerometer r and theta_hat = acos(x_beta) - acos(x_alpha), so to
// first order in dx_j = x_j - cos(alpha'_j):
//   d(theta) = dx_alpha / sin(alpha') - dx_beta / sin(beta'),
//   dx_j = (kappa_j c_j + beta_j/g) / rho_m        [in plane, (P9)]
//        + c_j (1/rho_m - 1/rho)                     [out of plane, (P11)].
// The third axis reads w_r/g = o + eps_r, eps_r = u_P . t + kappa_r (u . e_r)
// + beta_r/g with t the in-plane part of e_r (its angles toward the pair's
// plane), so 1/rho_m - 1/rho = o eps_r / rho^3 + O(eps_r^2): the tilt of the
// plane times the third accelerometer's bias and angles. For the symmetric
// pair (cot alpha' = 1, cot beta' = -1, sin = 1/sqrt(2))
//   d(theta) = kappa_a + kappa_b + sqrt(2) (beta_a - beta_b)/g + 2 o eps_r,
// the variance of whose in-plane part for equal uncorrelated residuals is
// (P9). 1/rho_m - 1/rho is kept exact: at small o the eps_r^2 part leads.
// The angles follow from theta by the stage's own AccAnglesFromPairAngles.
Stage2Terms PredictStage2(const Triad& model, const RunMeasurements& m, const StaticSelection& sel,
                          const AnalyticScene& s, Triad* est) {
  const double g = s.site.gravity_mps2;
  const Mat3<double> axes = AxisRows(model.misalign);
  Vec3<double> kappa, beta_g;
  for (int j = 0; j < 3; ++j) {
    kappa[j] = (1.0 + model.scale[j]) / (1.0 + est->scale[j]) - 1.0;
    beta_g[j] = (model.bias[j] - est->bias[j]) / (1.0 + est->scale[j]) / g;
  }
  Stage2Terms terms;
  Vec3<double> theta;
  for (int k = 0; k < 3; ++k) {
    const int p = kPairAxes[k][0], q = kPairAxes[k][1], r = 3 - p - q;
    Require(!sel.pair[k].empty(), "stage 2 needs the three symmetric-pair statics");
    const Vec3<double> normal = axes.row(p).cross(axes.row(q)).normalized().transpose();
    for (int i : sel.pair[k]) {
      const Vec3<double> u = UpOf(s.attitude[m.statics[i].step]);
      const Vec3<double> c = axes * u;
      const Vec3<double> wg = (Vec3<double>::Ones() + kappa).cwiseProduct(c) + beta_g;
      const int alpha = wg[p] >= wg[q] ? p : q, beta = alpha == p ? q : p;
      const double o = u.dot(normal);
      const double rho = std::sqrt(1.0 - o * o);
      const double rho_m = std::sqrt(1.0 - wg[r] * wg[r]);
      auto in_plane = [&](int j) { return (kappa[j] * c[j] + beta_g[j]) / rho_m; };
      auto out_of_plane = [&](int j) { return c[j] * (1.0 / rho_m - 1.0 / rho); };
      auto sine = [&](int j) { return std::sqrt(1.0 - c[j] * c[j] / (rho * rho)); };
      const double n = static_cast<double>(sel.pair[k].size());
      terms.in_plane_rad[k] += (in_plane(alpha) / sine(alpha) - in_plane(beta) / sine(beta)) / n;
      terms.out_of_plane_rad[k] += (out_of_plane(alpha) / sine(alpha) - out_of_plane(beta) / sine(beta)) / n;
    }
    theta[k] = std::acos(axes.row(p).dot(axes.row(q))) + terms.in_plane_rad[k] + terms.out_of_plane_rad[k];
  }
  est->misalign = AccAnglesFromPairAngles(theta);
  return terms;
}

// ---------------------------------------------------------------------------
// Scalar method, (P12)-(P14). dz_k = (|w_k|^2 - g^2)/(2 g^2) = h(u_k) X + q_k
// exactly, h the row (P12) at the true up u_k, q_k of second order in the
// sensor errors. The stage solves with the rows h(u'_k) of the matrix it
// uses, H, so X_hat = X + H^+ ((H_true - H) X + q):
//   dX = -(H^T H)^-1 H^T dH X,  dH = H - H_true,                        (P14)
// exact in the coefficients' error and neglecting H^+ q (second order: for
// navigation-grade parameters ~1e-4 of X against the table's ~1e-2).
Eigen::MatrixXd PseudoInverse(const Eigen::MatrixXd& h) {
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(h);
  Require(qr.rank() == h.cols(), "the scalar method's statics do not determine the nine parameters");
  return qr.solve(Eigen::MatrixXd::Identity(h.rows(), h.rows()));
}

void PredictScalarProgrammed(const Triad& model, const RunMeasurements& m, const StaticSelection& sel,
                             const AnalyticScene& s, Triad* est) {
  const double g = s.site.gravity_mps2;
  const int n = static_cast<int>(sel.scalar.size());
  Require(n >= 9, "the scalar method needs at least nine statics");
  Eigen::MatrixXd h(n, 9), dh(n, 9);
  for (int k = 0; k < n; ++k) {
    const int step = m.statics[sel.scalar[k]].step;
    h.row(k) = ScalarRow(s.plan.steps[step].up_b.normalized(), g);
    dh.row(k) = h.row(k) - ScalarRow(UpOf(s.attitude[step]), g);
  }
  const Eigen::Matrix<double, 9, 1> x = ScalarVector(model);
  *est = TriadFromScalar(x - PseudoInverse(h) * (dh * x));
}

// Scalar method with the measured direction u'_k = w_k/|w_k|: dH X is now
// of second order, so only a bound. With v = w/g = u + eps,
// eps = (E + F) u + beta (E = diag(k) plus the angles below the diagonal,
// the first-order part of A - I; F = A - I - E; beta = dw/g), dz = u.eps +
// |eps|^2/2 and h(u') X = u'^T E u' + u'.beta, so dX = H^+ r exactly with
//   r = -(d^T (E + E^T) u + d^T E d) - d.beta + u^T F u + |eps|^2 / 2,
// d = u' - u. |eps| <= e = ||E + F|| + |beta|, and v lies in the ball of
// radius e about the unit u, so the angle of u' from u is at most asin(e)
// and |d| <= asin(e) =: d_max. Hence
//   |r_k| <= d_max (||E + E^T|| + |beta|) + d_max^2 ||E|| + ||F|| + e^2/2 =: r_max,
//   |dX_j| <= r_max sum_k |H^+_jk|   (Frobenius norms bound the spectral).
// A worst case over the signs of the terms: the errors are typically one to
// two orders of magnitude below it.
void BoundScalarMeasured(const Triad& model, const RunMeasurements& m, const StaticSelection& sel,
                         const AnalyticScene& s, Triad* bound) {
  const double g = s.site.gravity_mps2;
  const int n = static_cast<int>(sel.scalar.size());
  Require(n >= 9, "the scalar method needs at least nine statics");
  Eigen::MatrixXd h(n, 9);
  for (int k = 0; k < n; ++k) h.row(k) = ScalarRow(m.statics[sel.scalar[k]].acc_mps2.normalized(), g);
  Mat3<double> e1 = Mat3<double>::Zero();
  e1.diagonal() = model.scale;
  e1(1, 0) = model.misalign[kYX];
  e1(2, 0) = model.misalign[kZX];
  e1(2, 1) = model.misalign[kZY];
  const Mat3<double> f = SensorMatrix(model) - Mat3<double>::Identity() - e1;
  const double beta = model.bias.norm() / g;
  const double e = (e1 + f).norm() + beta;
  // The truth (truth.json, or drawn from unit.yaml's magnitudes) can be
  // that far from the nominal: data, not a programming error.
  if (!(e < 1.0)) {
    char buf[32];
    std::snprintf(buf, sizeof(buf), "%.3g", e);
    throw InputError(std::string("plan: analytic relations: the accelerometer errors are too large for the "
                                 "scalar method's bound: ||A - I|| + |b|/g = ") +
                     buf + ", the bound needs it below 1");
  }
  const double d_max = std::asin(e);
  const double r_max = d_max * ((e1 + e1.transpose()).norm() + beta) + d_max * d_max * e1.norm() + f.norm() +
                       0.5 * e * e;
  const Eigen::VectorXd b = PseudoInverse(h).cwiseAbs().rowwise().sum() * r_max;
  for (int j = 0; j < 3; ++j) {
    bound->scale[j] = b[j];
    bound->bias[j] = b[6 + j];
  }
  bound->misalign[kYX] = b[3];
  bound->misalign[kZX] = b[4];
  bound->misalign[kZY] = b[5];
}

// ---------------------------------------------------------------------------
// Alignment errors (TRIAD: up from the corrected accelerometers, north from
// a reference vector), as used by stages 3 and 4.
//
// Leveling: the corrected reading is f_b + df, so the computed up is
// u + df_perp/g and, against an attitude with rows n', e',
//   phi_N = e' . df / g,   phi_E = -n' . df / g.
// Azimuth from the gyros (north = horizontal part of the gyro reading
// L^T Omega_n + domega): the east component of that part is
// e . domega - phi_N Omega_U (the tilted up takes Omega_U e . u_computed
// away), the north one Omega_N, and the computed north is n - phi_U e, so
//   phi_U = -(e . domega - phi_N Omega_U) / Omega_N.
// Azimuth from the programmed north n_p: the computed north is n_p made
// orthogonal to the true up, n cos(psi) - e sin(psi) with
//   psi = atan2(-e . n_p, n . n_p),
// a finite rotation about the vertical, L_az = Exp(-psi e_U) L, kept exact
// (psi is of the order of the table's error). The coupling of the leveling
// error with the programmed north's vertical component (phi_N times the
// table's error, then times Earth rate) is neglected.
struct Leveling {
  double north = 0.0, east = 0.0;
};

Leveling LevelingError(const Mat3<double>& l, const Vec3<double>& df, double g) {
  return {l.row(2).dot(df) / g, -l.row(0).dot(df) / g};
}

double GyroAzimuthError(const Mat3<double>& l, const Vec3<double>& domega, const Leveling& lev,
                        const Vec3<double>& omega_n) {
  return -(l.row(2).dot(domega) - lev.north * omega_n[1]) / omega_n[0];
}

// The accelerometer reading's error after correction, in b.
Vec3<double> CorrectedAccError(const Triad& estimate, const StaticMeasurement& st, const Mat3<double>& l,
                               const Site& site) {
  return Correct(estimate, st.acc_mps2) - l.transpose() * site.SpecificForce();
}

// ---------------------------------------------------------------------------
// Stage 3, (P16)-(P18). The stage takes domega_q = omega_hat_q - (L_c^T Omega_n)_q
// with omega_hat = A_g L^T Omega_n + domega and the computed attitude
// L_c = Exp(-phi) Exp(-psi e_U) L (leveling phi = (phi_N, 0, phi_E) against
// L_az = Exp(-psi e_U) L). So the error of one static is, to first order in phi,
//   ((A_g - I) L^T Omega_n)_q                         gyro scale and angles x Earth rate
//   - Omega_N ((cos psi - 1) n_q - sin psi e_q)        azimuth error (P16)
//   - (L_az^T (phi x Omega_n))_q                       leveling error (P16), (P18)
// and the stage averages the up and the down means (the scale-factor term
// of the vertical Earth rate cancels). With the axis vertical the leveling
// term is (phi x Omega)_U = phi_E Omega_N = Omega cos B df_N / g (P18); the
// azimuth enters through the axis's small horizontal components n_q, e_q.
void PredictStage3(const Params& model, const Triad& acc_est, const RunMeasurements& m, const StaticSelection& sel,
                   const AnalyticScene& s, bool gyro_north, Triad* est) {
  const double g = s.site.gravity_mps2;
  const Vec3<double> omega_n = s.site.EarthRate();
  const Mat3<double> gyro_error = SensorMatrix(model.gyro) - Mat3<double>::Identity();
  for (int q = 0; q < 3; ++q) {
    Require(!sel.up[q].empty() && !sel.down[q].empty(), "stage 3 needs an up and a down static per axis");
    double mean[2] = {0.0, 0.0};
    for (int side = 0; side < 2; ++side) {
      const std::vector<int>& list = side == 0 ? sel.up[q] : sel.down[q];
      for (int i : list) {
        const StaticMeasurement& st = m.statics[i];
        const Mat3<double>& l = s.attitude[st.step];
        const Vec3<double> df = CorrectedAccError(acc_est, st, l, s.site);
        double psi;
        if (gyro_north) {
          const Vec3<double> domega = st.gyro_radps - l.transpose() * omega_n;
          psi = GyroAzimuthError(l, domega, LevelingError(l, df, g), omega_n);
        } else {
          const Vec3<double> north_p = s.plan.steps[st.step].Attitude().row(0).transpose();
          psi = std::atan2(-l.row(2).dot(north_p), l.row(0).dot(north_p));
        }
        const Mat3<double> l_az = ExpSO3<double>(-psi * GeoUnit(GeoAxis::kUp)) * l;
        const Leveling lev = LevelingError(l_az, df, g);
        const Vec3<double> phi(lev.north, 0.0, lev.east);
        const double gyro_term = (gyro_error * l.transpose() * omega_n)[q];
        const double azimuth_term =
            omega_n[0] * ((std::cos(psi) - 1.0) * l(0, q) - std::sin(psi) * l(2, q));
        const double leveling_term = (l_az.transpose() * phi.cross(omega_n))[q];
        mean[side] += (gyro_term - azimuth_term - leveling_term) / static_cast<double>(list.size());
      }
    }
    est->bias[q] = model.gyro.bias[q] + 0.5 * (mean[0] + mean[1]);
  }
}

// ---------------------------------------------------------------------------
// Stage 4 (method.md 5.5), first-order propagation through the linear
// model. With the realised turn L(t) = R(a, theta(t)) L_0 (a, the angle and
// the profile from the realised attitudes before and after, design.md) and
// the gyro error rate D(omega_b) theta_g + (domega - domega_hat), theta_g
// the nine scale factors and angles, the attitude error at the end of the
// turn is
//   phi(T) = Exp(-Omega_n T) phi_0 + H_t theta_g + B_t (domega - domega_hat),
//   H_t = -int Exp(-Omega_n (T - t)) L(t) D(omega_b(t)) dt,
//   B_t = -int Exp(-Omega_n (T - t)) L(t) dt,
// phi_0 the alignment error at the static before (leveling from the
// accelerometers, azimuth from the bias-corrected gyros; Exp(-Omega_n T)
// phi_0 because the integrated attitude is Exp(-Omega_n T) L_c(0) E_b). The
// measurement, the after-static's corrected reading f_b + df rotated by the
// integrated attitude, has horizontal parts
//   F_N = g phi_E(T) + (L_1 df)_N,   F_E = -g phi_N(T) + (L_1 df)_E,
// so theta_hat = theta_g + H^+ z_err with H the rows (g H_t[E], -g H_t[N])
// and z_err everything but H_t theta_g. Neglected: the second order of the
// gyro model and the difference between the stage's H (built on its
// integrated trajectory) and the true one (the alignment error times the
// parameters), both ~1e-4 relative.
struct TurnKernel {
  Eigen::Matrix<double, 3, 9> h = Eigen::Matrix<double, 3, 9>::Zero();
  Mat3<double> b = Mat3<double>::Zero();
};

TurnKernel IntegrateTurn(const Step& step, const Mat3<double>& l0, const Mat3<double>& l1, const AnalyticScene& s) {
  // The realised rotation l1 l0^T about a fixed axis, turned the programmed
  // way and by the multiple of 2 pi nearest the programmed angle.
  const Vec3<double> rv = LogSO3(l1 * l0.transpose());
  const Vec3<double> programmed = GeoUnit(step.axis) * (step.angle_rad >= 0.0 ? 1.0 : -1.0);
  double angle = rv.norm();
  Vec3<double> axis = angle > 1e-12 ? Vec3<double>(rv / angle) : programmed;
  if (axis.dot(programmed) < 0.0) {
    axis = -axis;
    angle = kTwoPi - angle;
  }
  angle += kTwoPi * std::round((std::abs(step.angle_rad) - angle) / kTwoPi);
  const Vec3<double> omega_n = s.site.EarthRate();
  const double t_total = s.turn_s;
  // Composite 5-point Gauss-Legendre over tau = t / T, along the
  // simulator's profile (src/model/turn_profile.h).
  using GL = GaussLegendre5;
  constexpr int kPanels = 64;
  TurnKernel k;
  for (int panel = 0; panel < kPanels; ++panel) {
    for (int j = 0; j < GL::kPoints; ++j) {
      const double tau = (panel + 0.5 + 0.5 * GL::kNodes[j]) / kPanels;
      const double dt = 0.5 * GL::kWeights[j] / kPanels * t_total;
      const double theta = TurnProfileAngle(angle, tau);
      const double rate = TurnProfileRate(angle, t_total, tau);
      const Mat3<double> l = ExpSO3<double>(axis * theta) * l0;
      const Vec3<double> omega_b = l.transpose() * (axis * rate + omega_n);
      const Mat3<double> kernel = ExpSO3<double>(-omega_n * (t_total * (1.0 - tau))) * l;
      k.h -= dt * kernel * GyroSensitivity(omega_b);
      k.b -= dt * kernel;
    }
  }
  return k;
}

// kernels: the turns' kernels, which depend on the scene alone; filled on
// the first call and reused by the next iterations (two thirds of a
// sequential prediction's time was these integrals).
void PredictStage4(const Params& model, const Triad& acc_est, const Vec3<double>& gyro_bias_est,
                   const RunMeasurements& m, const AnalyticScene& s, std::vector<TurnKernel>* kernels,
                   Triad* est) {
  const double g = s.site.gravity_mps2;
  const Vec3<double> omega_n = s.site.EarthRate();
  const Vec3<double> bias_residual = model.gyro.bias - gyro_bias_est;
  const std::vector<int> rotations = s.plan.RotationIndices();
  Require(!rotations.empty(), "stage 4 needs turns");
  const int n = static_cast<int>(rotations.size());
  Eigen::MatrixXd h(2 * n, 9);
  Eigen::VectorXd z(2 * n);
  const bool cached = !kernels->empty();
  for (int t = 0; t < n; ++t) {
    const int step = rotations[t];
    const StaticMeasurement& before = m.statics[m.StaticOfStep(step - 1)];
    const StaticMeasurement& after = m.statics[m.StaticOfStep(step + 1)];
    const Mat3<double>& l0 = s.attitude[before.step];
    const Mat3<double>& l1 = s.attitude[after.step];
    if (!cached) kernels->push_back(IntegrateTurn(s.plan.steps[step], l0, l1, s));
    const TurnKernel& k = (*kernels)[t];
    const Leveling lev = LevelingError(l0, CorrectedAccError(acc_est, before, l0, s.site), g);
    const Vec3<double> domega = before.gyro_radps - gyro_bias_est - l0.transpose() * omega_n;
    const Vec3<double> phi0(lev.north, GyroAzimuthError(l0, domega, lev, omega_n), lev.east);
    const Vec3<double> phi_t = ExpSO3<double>(-omega_n * s.turn_s) * phi0 + k.b * bias_residual;
    const Vec3<double> df_n = l1 * CorrectedAccError(acc_est, after, l1, s.site);
    h.row(2 * t) = g * k.h.row(2);
    h.row(2 * t + 1) = -g * k.h.row(0);
    z[2 * t] = g * phi_t[2] + df_n[0];
    z[2 * t + 1] = -g * phi_t[0] + df_n[2];
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(h);
  Require(qr.rank() == 9, "the turns do not determine the nine gyro scale factors and angles");
  const Eigen::VectorXd d = qr.solve(z);
  for (int j = 0; j < 3; ++j) est->scale[j] = model.gyro.scale[j] + d[j];
  for (int j = 0; j < 6; ++j) est->misalign[j] = model.gyro.misalign[j] + d[3 + j];
}

// One iteration on data whose sensors are `model`.
PredictedIteration PredictIteration(ClosedFormMethod method, const Params& model, const AnalyticScene& s,
                                    const ClosedFormOptions& options, int iteration,
                                    std::vector<TurnKernel>* kernels) {
  const RunMeasurements m = ModelStatics(model, s);
  const StaticSelection sel = SelectStatics(m, s.plan, options);
  PredictedIteration it;
  it.model = model;
  it.estimate = model;
  it.relation.fill(Relation::kFirstOrder);
  if (method == ClosedFormMethod::kSequential) {
    PredictStage1(model.acc, m, sel, s, &it.estimate.acc);
    it.stage2 = PredictStage2(model.acc, m, sel, s, &it.estimate.acc);
  } else if (options.scalar_programmed) {
    PredictScalarProgrammed(model.acc, m, sel, s, &it.estimate.acc);
  } else {
    BoundScalarMeasured(model.acc, m, sel, s, &it.bound.acc);
    for (Field f : {Field::kBias, Field::kScale, Field::kMisalign}) {
      SetRelation(&it.relation, Sensor::kAcc, f, Relation::kBound);
    }
  }
  const bool gyro_north = !options.programmed_azimuth;
  PredictStage3(model, it.estimate.acc, m, sel, s, gyro_north && iteration > 1, &it.estimate.gyro);
  // Stage 4 needs the accelerometer errors at first order (they level the
  // alignments and the after-statics); with the measured direction they are
  // of second order and unknown, and there they dominate stage 4's error.
  const bool acc_known = method == ClosedFormMethod::kSequential || options.scalar_programmed;
  if (gyro_north && acc_known) {
    PredictStage4(model, it.estimate.acc, it.estimate.gyro.bias, m, s, kernels, &it.estimate.gyro);
  } else {
    SetRelation(&it.relation, Sensor::kGyro, Field::kScale, Relation::kNone);
    SetRelation(&it.relation, Sensor::kGyro, Field::kMisalign, Relation::kNone);
  }
  return it;
}

}  // namespace

const char* RelationName(Relation relation) {
  static constexpr const char* kNames[] = {"none", "first_order", "bound"};  // Relation order
  return EnumName(relation, kNames);
}

AnalyticScene MakeAnalyticScene(const Plan& plan, const Site& site, const RunTruth& truth, double turn_s) {
  AnalyticScene s;
  s.plan = plan;
  s.site = site;
  s.turn_s = turn_s;
  s.attitude.assign(plan.steps.size(), Mat3<double>::Identity());
  for (size_t i = 0; i < plan.steps.size(); ++i) {
    if (!plan.steps[i].is_static()) continue;
    const auto it = truth.attitudes.find(plan.steps[i].id);
    if (it == truth.attitudes.end()) {
      throw InputError("truth: no realised attitude of static '" + plan.steps[i].id + "'");
    }
    s.attitude[i] = it->second;
  }
  return s;
}

AnalyticPrediction PredictClosedForm(ClosedFormMethod method, const Params& truth, const AnalyticScene& scene,
                                     const ClosedFormOptions& options) {
  CHECK_EQ(scene.attitude.size(), scene.plan.steps.size());
  if (options.iterations < 1) throw InputError("--iterations must be at least 1");
  AnalyticPrediction out;
  Params composed;
  std::vector<TurnKernel> kernels;
  for (int k = 1; k <= options.iterations; ++k) {
    const Params model = k == 1 ? truth : ResidualModel(truth, composed);
    PredictedIteration it = PredictIteration(method, model, scene, options, k, &kernels);
    // The model of iteration k is known only when iteration k - 1 had a
    // first-order prediction of every parameter (every stage uses them all).
    if (k > 1 && !std::all_of(out.iterations.back().relation.begin(), out.iterations.back().relation.end(),
                              [](Relation r) { return r == Relation::kFirstOrder; })) {
      it.relation.fill(Relation::kNone);
    }
    composed = k == 1 ? it.estimate : Compose(composed, it.estimate);
    out.iterations.push_back(it);
    out.composed.push_back(composed);
  }
  return out;
}

Triad Stage1ErrorScale(const Triad& acc, double gravity_mps2, double tilt_sigma_rad) {
  // First order in the tilt (the derivation at PredictStage1): for the up
  // static u = E_p + sum_j t_j E_j, dc_up = -sum_j t_j (S_pj + dw_j/g); for
  // the down static dc_down = -sum_j t'_j (S_pj - dw_j/g); then (P5)-(P6)
  // give d(kA) = -(dc_up - dc_down)/2, d(dw) = -g (dc_up + dc_down)/2, and
  // with independent tilts of variance tilt^2 the RMS below.
  Mat3<double> a = Mat3<double>::Zero();
  a(0, 1) = acc.misalign[kXY];
  a(0, 2) = acc.misalign[kXZ];
  a(1, 0) = acc.misalign[kYX];
  a(1, 2) = acc.misalign[kYZ];
  a(2, 0) = acc.misalign[kZX];
  a(2, 1) = acc.misalign[kZY];
  Triad out;
  for (int p = 0; p < 3; ++p) {
    double sum = 0.0;
    for (int j = 0; j < 3; ++j) {
      if (j == p) continue;
      const double coupling = a(p, j) + a(j, p);
      const double bias_g = acc.bias[j] / gravity_mps2;
      sum += coupling * coupling + bias_g * bias_g;
    }
    out.scale[p] = tilt_sigma_rad * std::sqrt(sum / 2.0);
    out.bias[p] = gravity_mps2 * out.scale[p];
  }
  return out;
}

Triad ResidualModel(const Triad& truth, const Triad& calibration) {
  const Mat3<double> inv = SensorMatrix(calibration).inverse();
  return FromMatrix<double>(inv * SensorMatrix(truth), inv * (truth.bias - calibration.bias));
}

Params ResidualModel(const Params& truth, const Params& calibration) {
  Params r;
  r.acc = ResidualModel(truth.acc, calibration.acc);
  r.gyro = ResidualModel(truth.gyro, calibration.gyro);
  return r;
}

}  // namespace simucal
