#include "src/methods/diagnosis.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <Eigen/Eigenvalues>

#include "src/model/frames.h"

namespace simucal {

namespace {

constexpr double kRadToDeg = 1.0 / kDegToRad;

double Angle(const Vec3<double>& a, const Vec3<double>& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

// The columns of a triad in imu.csv.
std::array<const char*, 3> Columns(OutputKind output, bool gyro) {
  const ImuCsvColumnNames& all = ImuCsvColumns(output);
  const int first = gyro ? 1 : 4;
  return {all[first], all[first + 1], all[first + 2]};
}

// "gyro axes x and y look swapped (left-handed triad; columns gx, gy)" and
// the like.
std::string Describe(const AxisMap& map, bool gyro, OutputKind output) {
  const char* kAxis = "xyz";
  const std::array<const char*, 3> col = Columns(output, gyro);
  const std::string triad = gyro ? "gyro" : "accelerometer";
  const std::string handed = map.right_handed() ? "" : "left-handed triad; ";
  std::vector<int> moved, reversed;
  for (int i = 0; i < 3; ++i) {
    if (map.column[i] != i) moved.push_back(i);
    if (map.sign[i] < 0) reversed.push_back(i);
  }
  auto columns_of = [&](const std::vector<int>& axes) {
    std::string s;
    for (int i : axes) s += std::string(s.empty() ? "" : ", ") + col[i];
    return s;
  };
  if (moved.size() == 2 && reversed.empty()) {
    return triad + " axes " + kAxis[moved[0]] + " and " + kAxis[moved[1]] + " look swapped (" + handed +
           "columns " + columns_of(moved) + ")";
  }
  if (moved.empty() && reversed.size() == 1) {
    return triad + " " + kAxis[reversed[0]] + " axis looks reversed (" + handed + "column " +
           col[reversed[0]] + ")";
  }
  if (moved.empty()) {
    std::string names;
    for (int i : reversed) names += std::string(names.empty() ? "" : " and ") + kAxis[i];
    return triad + " axes " + names + " look reversed (" + handed + "columns " + columns_of(reversed) + ")";
  }
  // In general: which instrument axis each column holds.
  std::string holds;
  for (int c = 0; c < 3; ++c) {
    for (int i = 0; i < 3; ++i) {
      if (map.column[i] != c) continue;
      holds += std::string(holds.empty() ? "" : ", ") + col[c] + " holds " + (map.sign[i] < 0 ? "-" : "+") + kAxis[i];
    }
  }
  return triad + " axes look permuted (" + handed + "columns: " + holds + ")";
}

// The rotation of the body since the start of a motion, from its gyro
// increments less the rate of the static before it (bias and Earth rate),
// for the columns as read (plus) and negated (minus): a map P of
// determinant +1 then turns it into P plus P^T, one of determinant -1
// (P = -Q) into Q minus Q^T, since Exp(R v) = R Exp(v) R^T for a rotation
// R. Coning is left out: it is second order, far below the degrees that
// tell maps apart.
struct LinkRotation {
  Mat3<double> plus = Mat3<double>::Identity(), minus = Mat3<double>::Identity();
  Mat3<double> For(const Mat3<double>& p) const {
    if (p.determinant() > 0.0) return p * plus * p.transpose();
    const Mat3<double> q = -p;
    return q * minus * q.transpose();
  }
};

// A point of a motion where the specific force is known: the rotation so
// far and the accelerometers' reading there (raw columns).
struct Checkpoint {
  LinkRotation rotation;
  Vec3<double> acc_mps2;
};

// The checkpoints of a motion: its end (the static after it), and for a
// table turn also its quarter points, the accelerometers averaged over 5 %
// of the turn around each. A table turn is slow enough that gravity is the
// only force there; its quarter points tell the sign of a 180-degree turn,
// which its ends cannot (a half turn either way ends alike). A handheld
// motion has hand accelerations on the way: only its end counts.
std::vector<Checkpoint> Checkpoints(const TurnMeasurement& t, const Vec3<double>& rate_before,
                                    const Vec3<double>& acc_after, bool table_turn) {
  std::vector<Checkpoint> out;
  const size_t n = t.dtheta.size();
  const size_t half_window = std::max<size_t>(1, n / 40);
  std::vector<size_t> at;
  if (table_turn && n >= 8) at = {n / 4, n / 2, 3 * n / 4};
  LinkRotation r;
  size_t next = 0;
  for (size_t k = 0; k < n; ++k) {
    const Vec3<double> d = t.dtheta[k] - rate_before * t.dt_s[k];
    r.plus = r.plus * ExpSO3<double>(d);
    r.minus = r.minus * ExpSO3<double>(-d);
    if (next < at.size() && k + 1 == at[next]) {
      Vec3<double> dv = Vec3<double>::Zero();
      double dt = 0.0;
      for (size_t i = k + 1 > half_window ? k + 1 - half_window : 0; i < std::min(n, k + 1 + half_window); ++i) {
        dv += t.dv[i];
        dt += t.dt_s[i];
      }
      out.push_back({r, dv / dt});
      ++next;
    }
  }
  out.push_back({r, acc_after});
  return out;
}

// The 1-sigma of a static's mean rate from its sample scatter, norm.
double MeanRateSigma(const StaticMeasurement& s) {
  return s.samples > 0 ? s.gyro_sample_sigma_radps.norm() / std::sqrt(static_cast<double>(s.samples)) : 1e300;
}

// Whether the gyro means of a static resolve the horizontal Earth rate
// well enough to give its heading: the mean's noise below 3 % of it, so
// the heading's noise is below 2 deg, far inside the tolerance.
bool ResolvesHeading(const StaticMeasurement& s, const Site& site) {
  return MeanRateSigma(s) < 0.03 * site.EarthRate().norm() * std::cos(site.latitude_rad);
}

// The unique map of the 48 whose score is within the tolerance, when the
// file's own (the identity) is not; scores: the worst angle over the
// evidence, or nothing when a map has no evidence.
template <typename Score>
std::optional<AxisMap> UniqueFit(const Score& score, double tolerance) {
  std::optional<AxisMap> fit;
  int fitting = 0;
  for (const AxisMap& map : AxisMap::All()) {
    const std::optional<double> s = score(map);
    if (!s) return std::nullopt;
    if (*s > tolerance) continue;
    if (map.identity()) return std::nullopt;  // the file's columns fit
    ++fitting;
    fit = map;
  }
  return fitting == 1 ? fit : std::nullopt;
}

// The programmed statics of a run: (index into statics, plan step).
std::vector<std::pair<size_t, const Step*>> PlannedStatics(const DiagnosisInput& in) {
  std::vector<std::pair<size_t, const Step*>> out;
  if (in.plan == nullptr) return out;
  const std::vector<StaticMeasurement>& st = in.measurements->statics;
  for (size_t j = 0; j < st.size(); ++j) {
    if (st[j].step >= 0) out.push_back({j, &in.plan->steps[st[j].step]});
  }
  return out;
}

std::string Deg(double rad, int decimals = 0) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, rad * kRadToDeg);
  return buf;
}

std::string Where(const DiagnosisInput& in, const Step& step) {
  return in.plan_path + (step.line > 0 ? ":" + std::to_string(step.line) : "");
}

// The gyro bias from the vertical components of the static means
// (w . u = Omega sin(B) + b . u whatever the heading), least squares over
// the statics that resolve Earth rate; nothing when their ups do not span
// the three axes (smallest eigenvalue of sum u u^T below a tenth of their
// number) or a static's horizontal rate, bias removed, is not Earth's
// within 30 % (a g-sensitive gyro, a bias that moves): then no heading is
// judged.
std::optional<Vec3<double>> GyroBiasFromVerticals(const DiagnosisInput& in, const Mat3<double>& pa,
                                                  const Mat3<double>& pg) {
  const std::vector<StaticMeasurement>& st = in.measurements->statics;
  const double omega = in.site.EarthRate().norm();
  const double vertical = omega * std::sin(in.site.latitude_rad);
  const double horizontal = omega * std::cos(in.site.latitude_rad);
  Mat3<double> normal = Mat3<double>::Zero();
  Vec3<double> rhs = Vec3<double>::Zero();
  int n = 0;
  for (const StaticMeasurement& s : st) {
    if (!ResolvesHeading(s, in.site)) continue;
    const Vec3<double> u = (pa * s.acc_mps2).normalized();
    normal += u * u.transpose();
    rhs += u * ((pg * s.gyro_radps).dot(u) - vertical);
    ++n;
  }
  if (n < 3) return std::nullopt;
  Eigen::SelfAdjointEigenSolver<Mat3<double>> eig(normal);
  if (eig.eigenvalues()[0] < 0.1 * n) return std::nullopt;
  const Vec3<double> bias = normal.ldlt().solve(rhs);
  for (const StaticMeasurement& s : st) {
    if (!ResolvesHeading(s, in.site)) continue;
    const Vec3<double> u = (pa * s.acc_mps2).normalized();
    const Vec3<double> w = pg * s.gyro_radps - bias;
    if (std::abs((w - w.dot(u) * u).norm() - horizontal) > 0.3 * horizontal) return std::nullopt;
  }
  return bias;
}

}  // namespace

bool AxisMap::identity() const {
  return column == std::array<int, 3>{{0, 1, 2}} && sign == std::array<int, 3>{{1, 1, 1}};
}

bool AxisMap::right_handed() const { return Matrix().determinant() > 0.0; }

Mat3<double> AxisMap::Matrix() const {
  Mat3<double> p = Mat3<double>::Zero();
  for (int i = 0; i < 3; ++i) p(i, column[i]) = sign[i];
  return p;
}

std::vector<AxisMap> AxisMap::All() {
  std::vector<AxisMap> all;
  std::array<int, 3> perm{{0, 1, 2}};
  do {
    for (int s = 0; s < 8; ++s) {
      AxisMap m;
      m.column = perm;
      for (int i = 0; i < 3; ++i) m.sign[i] = (s >> i) & 1 ? -1 : 1;
      all.push_back(m);
    }
  } while (std::next_permutation(perm.begin(), perm.end()));
  return all;  // the first permutation with no sign flipped: the identity
}

double DiagnosisToleranceRad(double turntable_accuracy_deg) {
  return std::max(10.0, 5.0 * turntable_accuracy_deg) * kDegToRad;
}

AxisDiagnosis DiagnoseAxes(const DiagnosisInput& in) {
  AxisDiagnosis d;
  const RunMeasurements& m = *in.measurements;
  const double tol = DiagnosisToleranceRad(in.turntable_accuracy_deg);
  const auto planned = PlannedStatics(in);
  // Accelerometers against the programmed ups (a handheld session has
  // none: there the accelerometers define the axes).
  if (planned.size() >= 2) {
    d.acc = UniqueFit(
        [&](const AxisMap& map) -> std::optional<double> {
          const Mat3<double> p = map.Matrix();
          double worst = 0.0;
          for (const auto& [j, step] : planned) worst = std::max(worst, Angle(p * m.statics[j].acc_mps2, step->up_b));
          return worst;
        },
        tol);
  }
  const Mat3<double> pa = d.acc ? d.acc->Matrix() : Mat3<double>::Identity();
  // Gyros against the accelerometers through every turn or motion: the
  // rotation so far must carry the specific force of the static before
  // onto the one read at each checkpoint, f = E^T f_before.
  struct Link {
    Vec3<double> acc_before;
    std::vector<Checkpoint> checkpoints;
  };
  std::vector<Link> links;
  for (const TurnMeasurement& t : m.turns) {
    if (t.static_before < 0 || t.static_after < 0) continue;
    const StaticMeasurement& before = m.statics[t.static_before];
    links.push_back({before.acc_mps2, Checkpoints(t, before.gyro_radps, m.statics[t.static_after].acc_mps2,
                                                  in.plan != nullptr && t.step >= 0)});
  }
  if (!links.empty()) {
    // A map fits within 45 deg: the raw integration of a consumer unit's
    // handheld motions errs by up to 25 deg (the Xsens log, nominal
    // conversion: axes 2 deg off, scale factors 0.2 %, over motions of
    // several hundred degrees), while a wrong map errs by 90 deg or more at
    // some checkpoint (158 deg at least on that log; a half turn's sign
    // shows at its quarter points).
    const double link_tolerance = std::max(tol, 45.0 * kDegToRad);
    d.gyro = UniqueFit(
        [&](const AxisMap& map) -> std::optional<double> {
          const Mat3<double> p = map.Matrix();
          double worst = 0.0;
          for (const Link& link : links) {
            const Vec3<double> before = pa * link.acc_before;
            for (const Checkpoint& c : link.checkpoints) {
              worst = std::max(worst, Angle(c.rotation.For(p).transpose() * before, pa * c.acc_mps2));
            }
          }
          return worst;
        },
        link_tolerance);
    return d;
  }
  // No motions: against Earth rate in the programmed attitudes (measured
  // up, programmed north), where every static resolves it.
  std::vector<std::pair<size_t, const Step*>> resolved;
  for (const auto& e : planned) {
    if (!ResolvesHeading(m.statics[e.first], in.site)) return d;
    resolved.push_back(e);
  }
  if (resolved.size() < 2) return d;
  const Vec3<double> earth_n = in.site.EarthRate();
  d.gyro = UniqueFit(
      [&](const AxisMap& map) -> std::optional<double> {
        const Mat3<double> p = map.Matrix();
        double worst = 0.0;
        for (const auto& [j, step] : resolved) {
          const Mat3<double> l = AttitudeFromUpNorth<double>(pa * m.statics[j].acc_mps2, step->north_b);
          worst = std::max(worst, Angle(p * m.statics[j].gyro_radps, l.transpose() * earth_n));
        }
        return worst;
      },
      tol);
  return d;
}

std::vector<std::string> DiagnoseRun(const DiagnosisInput& in) {
  std::vector<std::string> findings;
  const RunMeasurements& m = *in.measurements;
  const AxisDiagnosis axes = DiagnoseAxes(in);
  if (axes.acc) findings.push_back(in.imu_path + ": " + Describe(*axes.acc, false, in.output));
  if (axes.gyro) findings.push_back(in.imu_path + ": " + Describe(*axes.gyro, true, in.output));
  if (in.plan == nullptr) return findings;
  const Mat3<double> pa = axes.acc ? axes.acc->Matrix() : Mat3<double>::Identity();
  const Mat3<double> pg = axes.gyro ? axes.gyro->Matrix() : Mat3<double>::Identity();
  const double tol = DiagnosisToleranceRad(in.turntable_accuracy_deg);
  const std::optional<Vec3<double>> bias = GyroBiasFromVerticals(in, pa, pg);

  // Each static's up, and its heading where the gyros resolve it.
  for (const auto& [j, step] : PlannedStatics(in)) {
    const StaticMeasurement& s = m.statics[j];
    const Vec3<double> up = (pa * s.acc_mps2).normalized();
    const double up_error = Angle(up, step->up_b);
    if (up_error > tol) {
      findings.push_back(s.id + ": measured up " + Deg(up_error) + " deg from " + Where(in, *step));
      continue;
    }
    if (!bias || !ResolvesHeading(s, in.site)) continue;
    const Vec3<double> w = pg * s.gyro_radps - *bias;
    const Vec3<double> north_measured = w - w.dot(up) * up;  // horizontal Earth rate points north
    const Vec3<double> north_plan = step->north_b - step->north_b.dot(up) * up;
    const double heading_error = std::atan2(north_plan.cross(north_measured).dot(up), north_plan.dot(north_measured));
    if (std::abs(heading_error) > tol) {
      findings.push_back(s.id + ": measured heading " + Deg(std::abs(heading_error)) + " deg from " +
                         Where(in, *step) + " (up agrees within " + Deg(up_error, 1) + " deg)");
    }
  }

  // Each turn: the summed increments (less the rate of the static before)
  // are its angle times its axis in b, the table turning about a fixed axis.
  for (const TurnMeasurement& t : m.turns) {
    if (t.step < 0 || t.static_before < 0) continue;
    const Step& step = in.plan->steps[t.step];
    const StaticMeasurement& before = m.statics[t.static_before];
    if (before.step < 0) continue;
    const Mat3<double> l = AttitudeFromUpNorth<double>(pa * before.acc_mps2, in.plan->steps[before.step].north_b);
    const Vec3<double> axis_b = l.transpose() * GeoUnit(step.axis);
    Vec3<double> turned = Vec3<double>::Zero();
    for (size_t k = 0; k < t.dtheta.size(); ++k) turned += pg * (t.dtheta[k] - before.gyro_radps * t.dt_s[k]);
    const double about = turned.dot(axis_b);
    const double axis_error = Angle(turned, step.angle_rad >= 0.0 ? axis_b : Vec3<double>(-axis_b));
    char says[64];
    std::snprintf(says, sizeof(says), "%+.0f", step.angle_rad * kRadToDeg);
    const std::string where = Where(in, step) + " says " + says;
    const std::string axis_name = GeoAxisName(step.axis);
    if (std::abs(step.angle_rad) >= 2.0 * tol && axis_error > tol && axis_error < kPi - tol) {
      char buf[160];
      std::snprintf(buf, sizeof(buf), "%s: the gyros turned %.0f deg about an axis %.0f deg from %s; ", t.id.c_str(),
                    turned.norm() * kRadToDeg, axis_error * kRadToDeg, axis_name.c_str());
      findings.push_back(buf + where + " about " + axis_name);
    } else if (std::abs(about - step.angle_rad) > tol) {
      char buf[160];
      std::snprintf(buf, sizeof(buf), "%s: the gyros turned %+.0f deg about %s; ", t.id.c_str(), about * kRadToDeg,
                    axis_name.c_str());
      findings.push_back(buf + where);
    }
  }
  return findings;
}

bool MapOntoPlan(const Plan& plan, RunMeasurements* m) {
  const std::vector<int> statics = plan.StaticIndices();
  if (m->statics.size() != statics.size()) return false;
  for (size_t j = 0; j < statics.size(); ++j) {
    m->statics[j].step = statics[j];
    m->statics[j].id = plan.steps[statics[j]].id;
  }
  std::vector<TurnMeasurement> turns;
  for (TurnMeasurement& t : m->turns) {
    const int b = t.static_before, a = t.static_after;
    if (b < 0 || a != b + 1 || statics[a] != statics[b] + 2) continue;  // a free move between set-ups
    t.step = statics[b] + 1;
    t.id = plan.steps[t.step].id;
    turns.push_back(std::move(t));
  }
  m->turns = std::move(turns);
  return true;
}

ImuLog WithAxesMapped(const ImuLog& log, const AxisDiagnosis& d) {
  ImuLog out = log;
  const AxisMap gyro = d.gyro.value_or(AxisMap{}), acc = d.acc.value_or(AxisMap{});
  for (std::array<double, 6>& v : out.v) {
    const std::array<double, 6> raw = v;
    for (int i = 0; i < 3; ++i) {
      v[i] = gyro.sign[i] * raw[gyro.column[i]];
      v[3 + i] = acc.sign[i] * raw[3 + acc.column[i]];
    }
  }
  return out;
}

}  // namespace simucal
