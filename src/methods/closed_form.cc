#include "src/methods/closed_form.h"

#include <functional>

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

#include "src/base/error.h"
#include "src/model/frames.h"
#include "src/model/sensor_model.h"
#include "src/model/strapdown.h"

namespace simucal {

namespace {

constexpr double kGeometryToleranceRad = 1.0 * kDegToRad;
const char* const kAxisName[3] = {"x'", "y'", "z'"};

// A static next to a turn belongs to a rotation series.
bool InSeries(const Plan& plan, int step) {
  const int n = static_cast<int>(plan.steps.size());
  return (step > 0 && !plan.steps[step - 1].is_static()) ||
         (step + 1 < n && !plan.steps[step + 1].is_static());
}

bool Near(const Vec3<double>& a, const Vec3<double>& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) < kGeometryToleranceRad;
}

// TRIAD: the vertical from the accelerometers, north from the horizontal
// part of the gyros' Earth-rate reading or from the programmed attitude.
Mat3<double> Align(const Vec3<double>& acc_mps2, const Vec3<double>& gyro_radps, bool gyro_north,
                   const Step& programmed) {
  const Vec3<double> up = acc_mps2.normalized();
  const Vec3<double> north = gyro_north ? gyro_radps : programmed.Attitude().row(0).transpose();
  return AttitudeFromUpNorth(up, north);
}

void RequireNonEmpty(const std::vector<int>& v, const std::string& what) {
  if (v.empty()) throw InputError("plan: " + what);
}

}  // namespace

const char* ClosedFormMethodName(ClosedFormMethod method) {
  return method == ClosedFormMethod::kSequential ? "sequential" : "scalar";
}

StaticSelection SelectStatics(const RunMeasurements& data, const Plan& plan,
                              const ClosedFormOptions& options) {
  StaticSelection sel;
  for (size_t i = 0; i < data.statics.size(); ++i) {
    const int step = data.statics[i].step;
    if (step < 0) continue;
    const bool series = InSeries(plan, step);
    const bool setup = plan.IsSetUp(step) && !series;
    const bool direct = setup || (options.series_in_direct && series);
    const Vec3<double> up = plan.steps[step].up_b.normalized();
    const int idx = static_cast<int>(i);
    bool used = false;
    for (int p = 0; p < 3; ++p) {
      const Vec3<double> e = Vec3<double>::Unit(p);
      if (direct && Near(up, e)) sel.up[p].push_back(idx), used = true;
      if (direct && Near(up, -e)) sel.down[p].push_back(idx), used = true;
    }
    for (int k = 0; k < 3; ++k) {
      const Vec3<double> ep = Vec3<double>::Unit(kPairAxes[k][0]);
      const Vec3<double> eq = Vec3<double>::Unit(kPairAxes[k][1]);
      if (setup && (Near(up, ep - eq) || Near(up, eq - ep))) sel.pair[k].push_back(idx), used = true;
    }
    if (options.scalar_all_statics || (used && direct)) sel.scalar.push_back(idx);
  }
  return sel;
}

void Stage1AccBiasScale(const RunMeasurements& data, const StaticSelection& sel, const Site& site,
                        Triad* acc) {
  const double g = site.gravity_mps2;
  for (int p = 0; p < 3; ++p) {
    RequireNonEmpty(sel.up[p], std::string("stage 1 needs a static with ") + kAxisName[p] + " up");
    RequireNonEmpty(sel.down[p], std::string("stage 1 needs a static with ") + kAxisName[p] + " down");
    // w_i = (1 + k) g c_i + b, with c_i = e_p . u_i from the measured vertical.
    // Least squares over the selected statics; (P4) exactly for one up, one down.
    Eigen::MatrixXd a(0, 2);
    Eigen::VectorXd w(0);
    for (const auto* list : {&sel.up[p], &sel.down[p]}) {
      for (int i : *list) {
        const Vec3<double>& f = data.statics[i].acc_mps2;
        a.conservativeResize(a.rows() + 1, 2);
        w.conservativeResize(w.size() + 1);
        a(a.rows() - 1, 0) = g * f[p] / f.norm();
        a(a.rows() - 1, 1) = 1.0;
        w[w.size() - 1] = f[p];
      }
    }
    const Eigen::Vector2d x = a.colPivHouseholderQr().solve(w);
    acc->scale[p] = x[0] - 1.0;
    acc->bias[p] = x[1];
  }
}

void Stage2AccAngles(const RunMeasurements& data, const StaticSelection& sel, const Site& site,
                     Triad* acc) {
  const double g = site.gravity_mps2;
  // The three angles are solved together: name every missing pair.
  std::string missing;
  for (int k = 0; k < 3; ++k) {
    if (!sel.pair[k].empty()) continue;
    missing += std::string(missing.empty() ? "" : ", ") + kAxisName[kPairAxes[k][0]] + " and " +
               kAxisName[kPairAxes[k][1]];
  }
  if (!missing.empty()) throw InputError("plan: stage 2 needs the symmetric-pair statics of " + missing);
  Vec3<double> theta;
  for (int k = 0; k < 3; ++k) {
    const int p = kPairAxes[k][0], q = kPairAxes[k][1], r = 3 - p - q;
    double sum = 0.0;
    for (int i : sel.pair[k]) {
      // Stage-1-corrected readings of the three accelerometers.
      Vec3<double> w;
      for (int j = 0; j < 3; ++j) {
        w[j] = (data.statics[i].acc_mps2[j] - acc->bias[j]) / (1.0 + acc->scale[j]);
      }
      // alpha: the axis above the horizontal, beta: the one below (P10).
      const int alpha = w[p] >= w[q] ? p : q, beta = alpha == p ? q : p;
      const double in_plane = std::sqrt(std::max(g * g - w[r] * w[r], 1e-300));
      sum += std::acos(std::clamp(w[beta] / in_plane, -1.0, 1.0)) -
             std::acos(std::clamp(w[alpha] / in_plane, -1.0, 1.0));
    }
    theta[k] = sum / static_cast<double>(sel.pair[k].size());
  }
  acc->misalign = AccAnglesFromPairAngles(theta);
}

Eigen::Matrix<double, 6, 1> AccAnglesFromPairAngles(const Vec3<double>& theta_rad) {
  const double a_yx = kPi / 2 - theta_rad[0];
  const double a_zx = kPi / 2 - theta_rad[1];
  const double s = (std::cos(theta_rad[2]) - std::sin(a_yx) * std::sin(a_zx)) /
                   (std::cos(a_yx) * std::cos(a_zx));
  Eigen::Matrix<double, 6, 1> angles = Eigen::Matrix<double, 6, 1>::Zero();
  angles[kYX] = a_yx;
  angles[kZX] = a_zx;
  angles[kZY] = std::asin(std::clamp(s, -1.0, 1.0));
  return angles;
}

namespace {

// Column c of D(v) (GyroSensitivity) has one entry: v[kSensitivity[c][1]]
// in row kSensitivity[c][0]. Order of theta: kG_x, kG_y, kG_z, gam_xy,
// gam_xz, gam_yx, gam_yz, gam_zx, gam_zy.
constexpr int kSensitivity[9][2] = {{0, 0}, {1, 1}, {2, 2}, {0, 1}, {0, 2}, {1, 0}, {1, 2}, {2, 0}, {2, 1}};

}  // namespace

Eigen::Matrix<double, 3, 9> GyroSensitivity(const Vec3<double>& v) {
  Eigen::Matrix<double, 3, 9> d = Eigen::Matrix<double, 3, 9>::Zero();
  for (int c = 0; c < 9; ++c) d(kSensitivity[c][0], c) = v[kSensitivity[c][1]];
  return d;
}

void AddTimesGyroSensitivity(const Mat3<double>& m, const Vec3<double>& v, Eigen::Matrix<double, 3, 9>* sum) {
  // The product's other terms are products with zeros: left out, the sums
  // are the same.
  for (int c = 0; c < 9; ++c) sum->col(c) += m.col(kSensitivity[c][0]) * v[kSensitivity[c][1]];
}

Eigen::Matrix<double, 1, 9> ScalarRow(const Vec3<double>& u, double g) {
  Eigen::Matrix<double, 1, 9> h;
  h << u[0] * u[0], u[1] * u[1], u[2] * u[2], u[0] * u[1], u[0] * u[2], u[1] * u[2], u[0] / g, u[1] / g, u[2] / g;
  return h;
}

Eigen::Matrix<double, 9, 1> ScalarVector(const Triad& a) {
  Eigen::Matrix<double, 9, 1> x;
  x << a.scale[0], a.scale[1], a.scale[2], a.misalign[kYX], a.misalign[kZX], a.misalign[kZY], a.bias[0],
      a.bias[1], a.bias[2];
  return x;
}

Triad TriadFromScalar(const Eigen::Matrix<double, 9, 1>& x) {
  Triad t;
  for (int j = 0; j < 3; ++j) {
    t.scale[j] = x[j];
    t.bias[j] = x[6 + j];
  }
  t.misalign[kYX] = x[3];
  t.misalign[kZX] = x[4];
  t.misalign[kZY] = x[5];
  return t;
}

void ScalarAcc(const RunMeasurements& data, const StaticSelection& sel, const Plan& plan,
               const Site& site, bool programmed, Triad* acc) {
  const double g = site.gravity_mps2;
  const int n = static_cast<int>(sel.scalar.size());
  if (n < 9) {
    throw InputError("plan: the scalar method needs at least nine statics (up/down of every axis "
                     "and the three symmetric pairs); it has " + std::to_string(n));
  }
  // dz_k = (|w_k|^2 - g^2) / (2 g^2) = h_k X, (P12);
  // X = (kA_x, kA_y, kA_z, a_yx, a_zx, a_zy, dw_x, dw_y, dw_z).
  Eigen::MatrixXd h(n, 9);
  Eigen::VectorXd dz(n);
  for (int row = 0; row < n; ++row) {
    const StaticMeasurement& s = data.statics[sel.scalar[row]];
    const Vec3<double> u = programmed ? plan.steps[s.step].up_b.normalized()
                                      : Vec3<double>(s.acc_mps2.normalized());
    h.row(row) = ScalarRow(u, g);
    dz[row] = (s.acc_mps2.squaredNorm() - g * g) / (2.0 * g * g);
  }
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(h);
  if (qr.rank() < 9) {
    throw InputError("plan: the scalar method's statics do not determine all nine accelerometer "
                     "parameters (rank " + std::to_string(qr.rank()) + " of 9)");
  }
  *acc = TriadFromScalar(qr.solve(dz));
}

void Stage3GyroBias(const RunMeasurements& data, const StaticSelection& sel, const Plan& plan,
                    const Site& site, const Triad& acc, bool gyro_north, Triad* gyro) {
  const Vec3<double> omega_n = site.EarthRate();
  for (int q = 0; q < 3; ++q) {
    RequireNonEmpty(sel.up[q], std::string("stage 3 needs a static with ") + kAxisName[q] + " up");
    RequireNonEmpty(sel.down[q], std::string("stage 3 needs a static with ") + kAxisName[q] + " down");
    // Mean of the up and the down estimates: the scale-factor error of the
    // vertical Earth-rate component cancels between them.
    double up_sum = 0.0, down_sum = 0.0;
    for (const auto* list : {&sel.up[q], &sel.down[q]}) {
      for (int i : *list) {
        const StaticMeasurement& s = data.statics[i];
        const Mat3<double> l = Align(Correct(acc, s.acc_mps2), s.gyro_radps, gyro_north, plan.steps[s.step]);
        const double b = s.gyro_radps[q] - (l.transpose() * omega_n)[q];
        (list == &sel.up[q] ? up_sum : down_sum) += b;
      }
    }
    gyro->bias[q] = 0.5 * (up_sum / sel.up[q].size() + down_sum / sel.down[q].size());
  }
}

namespace {

// Stage 4 on `turns` (their static_before/after index data.statics), each
// increment read through `applied` when given: the composed calibration of
// the iterations before, so that an iteration after the first reads
// A^-1 (dy - b dt) as ApplyCalibration stores it, the same numbers, without
// copying the turns' samples (issue 18).
void Stage4OnTurns(const RunMeasurements& data, const std::vector<TurnMeasurement>& turns,
                   const TriadCorrection<double>* applied, const Plan& plan, const Site& site,
                   const Triad& acc, bool gyro_north, bool series_rotations, Triad* gyro) {
  const Vec3<double> omega_n = site.EarthRate();
  const double g = site.gravity_mps2;
  const int n_turns = static_cast<int>(turns.size());
  if (n_turns == 0) throw InputError("plan: stage 4 (gyro scale factors and angles) needs turns");
  // Unknowns theta = (kG_x, kG_y, kG_z, gam_xy, gam_xz, gam_yx, gam_yz, gam_zx, gam_zy).
  Eigen::MatrixXd h(2 * n_turns, 9);
  Eigen::VectorXd z(2 * n_turns);
  const auto exp = [series_rotations](const Vec3<double>& phi) {
    return series_rotations ? ExpSO3Small(phi) : ExpSO3<double>(phi);
  };
  for (int t = 0; t < n_turns; ++t) {
    const TurnMeasurement& turn = turns[t];
    const StaticMeasurement& before = data.statics[turn.static_before];
    const StaticMeasurement& after = data.statics[turn.static_after];
    const Vec3<double> gyro_before = before.gyro_radps - gyro->bias;
    const Mat3<double> l0 = Align(Correct(acc, before.acc_mps2), gyro_before, gyro_north, plan.steps[before.step]);
    // Integrate, and accumulate the sensitivity of the attitude error phi(T)
    // (written in n) to the nine gyro parameters:
    //   phi(T) = -sum_k Exp(-Omega_n (T - t_k)) L_k D(dtheta_k) theta,
    // from d(phi)/dt = -L domega_b - Omega_n x phi (method.md 5.5). With
    // L_k = Exp(-Omega_n t_k) L0 B_k (src/model/strapdown.h) the Earth-rate factors
    // combine into Exp(-Omega_n T): phi(T) = -Exp(-Omega_n T) L0 sum_k B_k D_k,
    // B_k the body factor at the middle of sample k.
    StrapdownIntegrator<double> integ;
    Eigen::Matrix<double, 3, 9> body_sum = Eigen::Matrix<double, 3, 9>::Zero();
    for (size_t k = 0; k < turn.dtheta.size(); ++k) {
      const Vec3<double> dtheta = applied ? applied->Increment(turn.dtheta[k], turn.dt_s[k]) : turn.dtheta[k];
      const Vec3<double> v = dtheta - gyro->bias * turn.dt_s[k];
      const Mat3<double> mid = integ.body() * exp(0.5 * v);
      integ.AddWith(v, turn.dt_s[k], exp);
      AddTimesGyroSensitivity(mid, v, &body_sum);
    }
    const Eigen::Matrix<double, 3, 9> sens =
        -(ExpSO3<double>(-omega_n * integ.elapsed_s()) * l0) * body_sum;
    const Vec3<double> f_n = integ.Attitude(l0, omega_n) * Correct(acc, after.acc_mps2);
    // dF_N = g phi_E, dF_E = -g phi_N.
    h.row(2 * t) = g * sens.row(2);
    h.row(2 * t + 1) = -g * sens.row(0);
    z[2 * t] = f_n[0];
    z[2 * t + 1] = f_n[2];
  }
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(h);
  if (qr.rank() < 9) {
    throw InputError("plan: the turns do not determine the nine gyro scale factors and angles "
                     "(rank " + std::to_string(qr.rank()) + " of 9)");
  }
  const Eigen::VectorXd x = qr.solve(z);
  for (int j = 0; j < 3; ++j) gyro->scale[j] = x[j];
  for (int j = 0; j < 6; ++j) gyro->misalign[j] = x[3 + j];
}

// Static means x = A^-1 (y - b).
void CorrectStatics(const Params& c, std::vector<StaticMeasurement>* statics) {
  for (StaticMeasurement& s : *statics) {
    s.acc_mps2 = Correct(c.acc, s.acc_mps2);
    s.gyro_radps = Correct(c.gyro, s.gyro_radps);
  }
}

// What the stages read of corrected data besides the turns (Stage4OnTurns
// reads those from raw): the statics, corrected.
RunMeasurements CorrectedStatics(const RunMeasurements& raw, const Params& c) {
  RunMeasurements out;
  out.statics = raw.statics;
  CorrectStatics(c, &out.statics);
  return out;
}

}  // namespace

void Stage4GyroIndirect(const RunMeasurements& data, const Plan& plan, const Site& site,
                        const Triad& acc, bool gyro_north, Triad* gyro) {
  Stage4OnTurns(data, data.turns, nullptr, plan, site, acc, gyro_north, false, gyro);
}

RunMeasurements ApplyCalibration(const RunMeasurements& raw, const Params& c) {
  RunMeasurements out = raw;
  CorrectStatics(c, &out.statics);
  const TriadCorrection<double> gyro(c.gyro), acc(c.acc);
  for (TurnMeasurement& t : out.turns) {
    for (size_t k = 0; k < t.dtheta.size(); ++k) {
      t.dtheta[k] = gyro.Increment(t.dtheta[k], t.dt_s[k]);
      t.dv[k] = acc.Increment(t.dv[k], t.dt_s[k]);
    }
  }
  return out;
}

namespace {

// Why each stage of one iteration could not run (empty: it ran).
struct StageGaps {
  std::string acc_bias_scale;     // stage 1, or the scalar method (all nine accelerometer parameters)
  std::string acc_angles;         // stage 2
  std::string gyro_bias;          // stage 3
  std::string gyro_scale_angles;  // stage 4
};

// The stages of one iteration. A stage that throws InputError for missing
// input leaves its parameters at zero and its message in its field of
// `gaps` when `skip` is set; otherwise the error propagates.
// `turns` and `applied` as for Stage4OnTurns.
Params RunStages(ClosedFormMethod method, const RunMeasurements& data, const std::vector<TurnMeasurement>& turns,
                 const TriadCorrection<double>* applied, const Plan& plan, const Site& site,
                 const ClosedFormOptions& options, int iteration, bool skip, StageGaps* gaps) {
  const StaticSelection sel = SelectStatics(data, plan, options);
  Params r;
  auto stage = [&](std::string* gap, const std::function<void()>& run) {
    if (!skip) return run();
    try {
      run();
    } catch (const InputError& e) {
      *gap = e.what();
    }
  };
  if (method == ClosedFormMethod::kSequential) {
    stage(&gaps->acc_bias_scale, [&] { Stage1AccBiasScale(data, sel, site, &r.acc); });
    stage(&gaps->acc_angles, [&] {
      Triad acc = r.acc;
      Stage2AccAngles(data, sel, site, &acc);
      r.acc = acc;
    });
  } else {
    stage(&gaps->acc_bias_scale, [&] { ScalarAcc(data, sel, plan, site, options.scalar_programmed, &r.acc); });
  }
  const bool gyro_north = !options.programmed_azimuth;
  // Stage 3 gyrocompasses only once the data's gyro biases are corrected.
  stage(&gaps->gyro_bias,
        [&] { Stage3GyroBias(data, sel, plan, site, r.acc, gyro_north && iteration > 1, &r.gyro); });
  stage(&gaps->gyro_scale_angles, [&] {
    Triad gyro = r.gyro;
    Stage4OnTurns(data, turns, applied, plan, site, r.acc, gyro_north, options.series_rotations, &gyro);
    r.gyro = gyro;
  });
  return r;
}

}  // namespace

Params ClosedFormIteration(ClosedFormMethod method, const RunMeasurements& data, const Plan& plan,
                           const Site& site, const ClosedFormOptions& options, int iteration) {
  StageGaps gaps;
  return RunStages(method, data, data.turns, nullptr, plan, site, options, iteration,
                   options.skip_stages_without_input, &gaps);
}

std::array<std::string, kNumParams> ClosedFormGaps(ClosedFormMethod method, const RunMeasurements& data,
                                                   const Plan& plan, const Site& site,
                                                   const ClosedFormOptions& options) {
  StageGaps gaps;
  RunStages(method, data, data.turns, nullptr, plan, site, options, 1, true, &gaps);
  std::array<std::string, kNumParams> out;
  for (int i = 0; i < kNumParams; ++i) {
    const ParamInfo& p = ParamTable()[i];
    if (p.sensor == Sensor::kAcc) {
      const bool angles = method == ClosedFormMethod::kSequential && p.field == Field::kMisalign;
      out[i] = angles ? gaps.acc_angles : gaps.acc_bias_scale;
    } else {
      out[i] = p.field == Field::kBias ? gaps.gyro_bias : gaps.gyro_scale_angles;
    }
  }
  return out;
}

// A new field of ClosedFormOptions (now an int and six bools) belongs in
// SameIterationOptions too.
static_assert(sizeof(ClosedFormOptions) == 12,
              "ClosedFormOptions changed: update SameIterationOptions (closed_form.h)");

ClosedFormResult CalibrateClosedForm(ClosedFormMethod method, const RunMeasurements& raw,
                                     const Plan& plan, const Site& site,
                                     const ClosedFormOptions& options) {
  if (options.iterations < 1) throw InputError("--iterations must be at least 1");
  ClosedFormResult result;
  Params composed;  // zero: the identity calibration
  for (int k = 1; k <= options.iterations; ++k) {
    // Iterations after the first: ApplyCalibration(raw, composed)'s
    // numbers, the statics corrected here, the turns' increments as stage 4
    // reads them.
    Params residual;
    if (k == 1) {
      residual = ClosedFormIteration(method, raw, plan, site, options, k);
    } else {
      const RunMeasurements statics = CorrectedStatics(raw, composed);
      const TriadCorrection<double> applied(composed.gyro);
      StageGaps gaps;
      residual = RunStages(method, statics, raw.turns, &applied, plan, site, options, k,
                           options.skip_stages_without_input, &gaps);
    }
    result.iterations.push_back(residual);
    composed = k == 1 ? residual : Compose(composed, residual);
  }
  result.parameters = composed;
  return result;
}

}  // namespace simucal
