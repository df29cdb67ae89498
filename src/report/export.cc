#include "src/report/export.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <Eigen/Dense>
#include <glog/logging.h>

#include "src/base/error.h"
#include "src/data/sensor_units.h"
#include "src/model/sensor_model.h"

namespace simucal {

namespace {

std::string Number(double v) {
  if (std::isnan(v)) return ".nan";
  if (v == 0.0) v = 0.0;  // no "-0" (A^-1 of a triangular A)
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

// [a, b, c] in YAML flow style.
std::string Row(const Vec3<double>& v) { return "[" + Number(v[0]) + ", " + Number(v[1]) + ", " + Number(v[2]) + "]"; }

std::string MatrixYaml(const Mat3<double>& m, const std::string& indent) {
  std::string out;
  for (int r = 0; r < 3; ++r) out += indent + "- " + Row(m.row(r).transpose()) + "\n";
  return out;
}

std::string MatrixRows(const Mat3<double>& m) {
  std::string out;
  for (int r = 0; r < 3; ++r) {
    out += Number(m(r, 0)) + " " + Number(m(r, 1)) + " " + Number(m(r, 2)) + "\n";
  }
  return out;
}

}  // namespace

void LowerTimesRotation(const Mat3<double>& a, Mat3<double>* l, Mat3<double>* q) {
  if (!(a.determinant() > 0.0)) {
    throw InputError("the sensor matrix A is singular or a mirror (det A = " + Number(a.determinant()) +
                     "): it has no lower-triangular times rotation form");
  }
  l->setZero();
  for (int r = 0; r < 3; ++r) {
    Vec3<double> v = a.row(r).transpose();
    for (int k = 0; k < r; ++k) {
      (*l)(r, k) = a.row(r).dot(q->row(k));
      v -= (*l)(r, k) * q->row(k).transpose();
    }
    (*l)(r, r) = v.norm();
    q->row(r) = v.transpose() / v.norm();
  }
}

std::string KalibrImuYaml(const RunReport& run, const std::string& source, const KalibrExportOptions& options,
                          std::string* missing) {
  const Params p = run.Values();
  const Extended ext = InOriginGauge(run.ExtendedValues());
  const bool has_gsens = ext.Has(ExtGroup::kGyroGSens), has_k2 = ext.Has(ExtGroup::kAccK2),
             has_lever = ext.Has(ExtGroup::kAccLever), has_tau = ext.Has(ExtGroup::kTimeOffset);
  const Mat3<double> a_acc = SensorMatrix(p.acc), a_gyro = SensorMatrix(p.gyro);
  Mat3<double> m_gyro, c_gyro_i;
  LowerTimesRotation(a_gyro, &m_gyro, &c_gyro_i);
  const double nan = std::nan("");
  const double vrw = options.acc_noise_density >= 0.0
                         ? options.acc_noise_density
                         : (run.fit && run.fit->vrw_mps_sqrt_s > 0.0 ? run.fit->vrw_mps_sqrt_s : nan);
  const double arw = options.gyro_noise_density >= 0.0
                         ? options.gyro_noise_density
                         : (run.fit && run.fit->arw_rad_sqrt_s > 0.0 ? run.fit->arw_rad_sqrt_s : nan);
  const double rate = options.update_rate_hz > 0.0 ? options.update_rate_hz
                                                   : (run.sample_rate_hz > 0.0 ? run.sample_rate_hz : nan);
  const double acc_rw = options.acc_random_walk >= 0.0 ? options.acc_random_walk : nan;
  const double gyro_rw = options.gyro_random_walk >= 0.0 ? options.gyro_random_walk : nan;
  std::string lacking;
  auto note = [&](double v, const char* what) {
    if (std::isnan(v)) lacking += std::string(lacking.empty() ? "" : "; ") + what;
  };
  note(vrw, "accelerometer_noise_density (the report has no fit noise: use a joint calibration)");
  note(arw, "gyroscope_noise_density (the report has no fit noise: use a joint calibration)");
  note(acc_rw, "accelerometer_random_walk (not estimated by simucal: --acc_random_walk)");
  note(gyro_rw, "gyroscope_random_walk (not estimated by simucal: --gyro_random_walk)");
  note(rate, "update_rate (--update_rate_hz)");
  if (missing != nullptr) *missing = lacking;

  std::string out;
  out += "# Kalibr-style IMU description, written by simucal export from " + source + ", run '" + run.name + "'.\n";
  out += R"(#
# How simucal's model maps onto Kalibr's (kalibr_calibrate_imu_camera
# --imu-models scale-misalignment; see README "Exporting a calibration"):
# * simucal, per triad: y = A x + b, A = diag(1 + k) M, rows of M the unit
#   sensitive axes; correction x = A^-1 (y - b). SI units.
# * Kalibr: accelerometers y_a = M_a a_i + b_a(t); gyros
#   y_g = M_g C_gyro_i w_i + A_g a + b_g(t), M_a and M_g lower triangular.
# * Frames: simucal's instrument frame is defined by the accelerometers
#   (their xy, xz, yz angles are zero), so its accelerometer A is lower
#   triangular: accelerometers.M below is simucal's acc A exactly, and the
#   frame i of this file is simucal's b. The gyro A (six angles, full) is
#   factored exactly as A = M_g C_gyro_i (Gram-Schmidt on its rows).
@GSENS@# * Biases: Kalibr estimates them as random walks during its own
#   calibration and has no key for a fixed bias; simucal's constant biases
#   are under simucal: below, with the 21 parameters and their sigmas.
# * Noise: *_noise_density is simucal's white noise used for whitening the
#   fit (VRW in m/s^2/sqrt(Hz) = m/s/sqrt(s), ARW in rad/s/sqrt(Hz) =
#   rad/sqrt(s)). *_random_walk is bias diffusion, which simucal does not
#   estimate (its campaign cannot separate it from the constant bias); it
#   is .nan unless given (--acc_random_walk, --gyro_random_walk), e.g.
#   from an Allan variance of a long static log.
@REST@)";
  {
    // The extended terms (issue 16) where the report models them; a report
    // of the paper's 21 keeps the text it always had.
    const std::string gsens_text =
        has_gsens ? "# * gyroscopes.A (g-sensitivity): Kalibr's A multiplies the specific force in the gyro frame,\n"
                    "#   A C_gyro_i f; simucal's G the specific force in i: A = G C_gyro_i^T exactly.\n"
                  : "# * gyroscopes.A (g-sensitivity): simucal does not model it; written zero.\n";
    std::string rest;
    if (!ext.Any()) {
      rest = "# * Temperature, timing, lever arms (size effect): not modelled by simucal.\n";
    } else {
      rest += has_lever ? "# * Size effect (model scale-misalignment-size-effect): accelerometers.rx_i, ry_i, rz_i are\n"
                          "#   simucal's acc_lever_{x,y,z}_m relative to accelerometer x' (both fix rx_i = 0: a common\n"
                          "#   displacement is the IMU's position). Kalibr adds each axis' lever-arm acceleration in the\n"
                          "#   frame i and then applies M (lower triangular); simucal along the axis's own sensitive\n"
                          "#   direction, then its scale: the same to first order, apart by misalignment x size effect\n"
                          "#   (1e-4 of a size effect that is itself micro-g).\n"
                        : "# * Lever arms (size effect): not modelled in this report.\n";
      if (has_k2 || has_tau) {
        rest += "# * Kalibr's IMU models have no second-order scale nor gyro-accelerometer time offset: under\n"
                "#   simucal: (acc_k2: y_acc_i += k2_i (M f)_i^2; time_offset_s: gyro time minus accelerometer\n"
                "#   time), for a reader that applies them; Kalibr itself leaves them out.\n";
      }
      rest += "# * Temperature: not modelled by simucal.\n";
    }
    auto put = [&](const std::string& key, const std::string& text) { out.replace(out.find(key), key.size(), text); };
    put("@GSENS@", gsens_text);
    put("@REST@", rest);
  }
  if (!options.noise_source.empty()) out += "# * " + options.noise_source + "\n";
  if (!lacking.empty()) out += "# NOT FILLED (written .nan): " + lacking + "\n";
  out += "accelerometer_noise_density: " + Number(vrw) + "  # m/s^2/sqrt(Hz)\n";
  out += "accelerometer_random_walk: " + Number(acc_rw) + "  # m/s^3/sqrt(Hz)\n";
  out += "gyroscope_noise_density: " + Number(arw) + "  # rad/s/sqrt(Hz)\n";
  out += "gyroscope_random_walk: " + Number(gyro_rw) + "  # rad/s^2/sqrt(Hz)\n";
  out += "rostopic: " + options.rostopic + "\n";
  out += "update_rate: " + Number(rate) + "  # Hz\n";
  out += has_lever ? "model: scale-misalignment-size-effect\n" : "model: scale-misalignment\n";
  out += "accelerometers:\n  M:  # = simucal acc A (lower triangular), dimensionless\n" + MatrixYaml(a_acc, "    ");
  if (has_lever) {
    const char* keys[3] = {"rx_i", "ry_i", "rz_i"};
    for (int i = 0; i < 3; ++i) {
      out += std::string("  ") + keys[i] + ": " + Row(ext.acc_lever_m.row(i).transpose()) +
             "  # m, = simucal acc_lever relative to accelerometer x'\n";
    }
  }
  out += "gyroscopes:\n  M:  # lower triangular, dimensionless; M C_gyro_i = simucal gyro A\n" +
         MatrixYaml(m_gyro, "    ");
  if (has_gsens) {
    out += "  A:  # (rad/s)/(m/s^2), = simucal G C_gyro_i^T\n" + MatrixYaml(ext.gyro_gsens * c_gyro_i.transpose(), "    ");
  } else {
    out += "  A:  # (rad/s)/(m/s^2), not modelled by simucal\n" + MatrixYaml(Mat3<double>::Zero(), "    ");
  }
  out += "  C_gyro_i:  # rotation from the frame i (accelerometer-defined) to the gyro frame\n" +
         MatrixYaml(c_gyro_i, "    ");
  out += "simucal:\n";
  out += "  source: \"" + source + "\"\n";
  out += "  run: \"" + run.name + "\"\n";
  out += "  model: \"y = A x + b, A = diag(1 + k) M; x = A^-1 (y - b)\"\n";
  out += "  acc_bias_mps2: " + Row(p.acc.bias) + "\n";
  out += "  gyro_bias_radps: " + Row(p.gyro.bias) + "\n";
  out += "  acc_A:\n" + MatrixYaml(a_acc, "    ");
  out += "  gyro_A:\n" + MatrixYaml(a_gyro, "    ");
  out += "  parameters:  # SI (m/s^2, rad/s, 1, rad); sigma .nan where the report has none\n";
  for (int i = 0; i < kNumParams; ++i) {
    const ParamEstimate& e = run.parameters[i];
    out += std::string("    ") + ParamTable()[i].name + ": {value: " + Number(e.value) +
           ", sigma: " + Number(e.sigma.value_or(nan)) + "}\n";
  }
  if (ext.Any()) {
    out += "  extended:  # the modelled extended terms, SI, as in REPORT.json (lever arms as reported)\n";
    for (int i = 0; i < kNumExtParams; ++i) {
      if (!ext.Has(ExtendedParamTable()[i].group)) continue;
      const ParamEstimate& e = run.extended_parameters[i];
      out += std::string("    ") + ExtendedParamTable()[i].name + ": {value: " + Number(e.value) +
             ", sigma: " + Number(e.sigma.value_or(nan)) + "}\n";
    }
  }
  return out;
}

std::string CalibrationMatrixText(const RunReport& run, const std::string& source, const SensorUnits* units) {
  const Params p = run.Values();
  std::string out;
  out += "# simucal calibration, run '" + run.name + "' of " + source + "\n";
  out += R"(# Model, per triad: y = A x + b, A = diag(1 + k) M (rows of M the unit
# sensitive axes, method.md (P1)), in the instrument frame defined by the
# accelerometers. Correction, as `simucal apply` does it:
#   rate sample:       x = A^-1 (y - b)
#   increment sample: dx = A^-1 (dy - b dt),   dt = t - t_previous
# Units: gyro y, x, b in rad/s (increments rad); accelerometer y, x, b in
# m/s^2 (increments m/s); A and A^-1 dimensionless. Each name line is
# followed by its rows (3 numbers a row; a vector is one row).
)";
  struct Entry {
    const char* name;
    const Triad* triad;
  };
  for (const Entry& e : {Entry{"gyro", &p.gyro}, Entry{"acc", &p.acc}}) {
    const Mat3<double> a = SensorMatrix(*e.triad);
    out += std::string(e.name) + "_A\n" + MatrixRows(a);
    out += std::string(e.name) + "_A_inv\n" + MatrixRows(a.inverse());
    out += std::string(e.name) + (std::string(e.name) == "gyro" ? "_b_radps\n" : "_b_mps2\n");
    out += Number(e.triad->bias[0]) + " " + Number(e.triad->bias[1]) + " " + Number(e.triad->bias[2]) + "\n";
  }
  const Extended ext = run.ExtendedValues();
  if (ext.Any()) {
    // The extended model (issue 16, src/model/extended_model.h): the terms
    // the report models, the others zero.
    out += R"(# Extended model (the terms below; a term not modelled is zero). At one
# instant, omega the angular rate, alpha its derivative, f the specific
# force at the instrument origin, all in the instrument frame, M_a the rows
# of acc_A divided by (1 + k) (the sensitive axes m_i):
#   u_i     = m_i . (f + alpha x r_i + omega x (omega x r_i))   (r_i row i of acc_lever_m)
#   y_acc_i = (1 + k_i) u_i + acc_k2_i u_i^2 + acc_b_i
#   y_gyro  = gyro_A omega + gyro_b + gyro_G f,  sampled time_offset_s after the accelerometers
# Correction, as `simucal apply` does it, over consecutive samples: the gyro
# rows moved back by time_offset_s (interpolated), omega from them with the
# paper's f inside G f, alpha from differences of omega, then per axis the
# root u_i of the quadratic and f = M_a^-1 (u - size effect), omega again
# with that f. Units SI; time_offset_s is one number.
)";
    out += "gyro_G_radps_per_mps2\n" + MatrixRows(ext.gyro_gsens);
    out += "acc_k2_per_mps2\n" + Number(ext.acc_k2[0]) + " " + Number(ext.acc_k2[1]) + " " + Number(ext.acc_k2[2]) + "\n";
    out += "acc_lever_m\n" + MatrixRows(ext.acc_lever_m);
    out += "time_offset_s\n" + Number(ext.time_offset_s) + "\n";
  }
  if (units == nullptr || units->IsSi()) return out;
  const AffineConversion a = AffineOf(*units);
  const bool increment = units->output == OutputKind::kIncrement;
  out += "# Raw samples: output " + std::string(OutputKindName(units->output)) + ", gyros in " + units->gyro_unit +
         ", accelerometers in " + units->acc_unit + (increment ? " (times seconds)" : "") +
         ". y above is SI: convert\n"
         "# each raw sample first with the campaign's nominal conversion, per axis,\n"
         "#   rate sample:       y = (raw - offset) / scale\n"
         "#   increment sample: dy = (raw - offset dt) / scale\n"
         "# (scale in raw units per rad/s or per m/s^2; for deg/s, deg/h and g the\n"
         "# unit's factor, offset 0), and back, raw = y scale + offset (dt).\n";
  auto row = [](const std::array<double, 3>& v) { return Number(v[0]) + " " + Number(v[1]) + " " + Number(v[2]) + "\n"; };
  out += "gyro_nominal_offset\n" + row(a.gyro_offset);
  out += "gyro_nominal_scale\n" + row(a.gyro_scale);
  out += "acc_nominal_offset\n" + row(a.acc_offset);
  out += "acc_nominal_scale\n" + row(a.acc_scale);
  return out;
}

std::string ThermalCompensationCsv(const ThermalReport& th, const std::vector<double>& temps_c,
                                   const std::string& source) {
  const int n = kNumParams * (th.degree + 1);
  CHECK_EQ(th.coefficients.size(), static_cast<size_t>(n));
  char buf[128];
  std::snprintf(buf, sizeof(buf), "%.17g", th.reference_c);
  std::string out = "# simucal thermal compensation table from " + source + ": p(T) = sum_k (T - T0)^k c_k, T0 = " +
                    buf + " degC, degree " + std::to_string(th.degree) + "; SI, sigma 1-sigma\ntemperature_c";
  for (int i = 0; i < kNumParams; ++i) out += std::string(",") + ParamTable()[i].name + "," + ParamTable()[i].name + "_sigma";
  out += "\n";
  const ThermalParams poly = th.Values();
  for (double t : temps_c) {
    std::snprintf(buf, sizeof(buf), "%.17g", t);
    out += buf;
    const Params p = poly.At(t);
    for (int i = 0; i < kNumParams; ++i) {
      std::snprintf(buf, sizeof(buf), ",%.17g,", ParamValue(p, i));
      out += buf;
      if (const std::optional<double> sigma = th.SigmaAt(i, t)) {
        std::snprintf(buf, sizeof(buf), "%.17g", *sigma);
        out += buf;
      }
    }
    out += "\n";
  }
  return out;
}

}  // namespace simucal
