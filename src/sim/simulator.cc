#include "src/sim/simulator.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>

#include <glog/logging.h>

#include "src/base/error.h"
#include "src/model/frames.h"
#include "src/data/io/campaign_io.h"
#include "src/data/io/file_util.h"
#include "src/data/sensor_units.h"
#include "src/sim/random.h"
#include "src/model/extended_model.h"
#include "src/model/sensor_model.h"
#include "src/model/turn_profile.h"

namespace simucal {

namespace fs = std::filesystem;

namespace {

// Independent streams of one campaign (OpenVINS-style seeding).
enum Stream : uint64_t { kUnitStream = 1, kRunParams, kTable, kNoise, kBiasWalk, kThermal, kThermometer, kExtendedStream, kThermalRate };

// A stretch of the timeline: rest (angle 0) or a smooth turn about a fixed
// geographic axis, starting from attitude l0. Covers the sample intervals
// (t[k0], t[k1]].
struct Phase {
  int64_t k0 = 0, k1 = 0;
  Mat3<double> l0 = Mat3<double>::Identity();
  Vec3<double> axis_n = Vec3<double>::UnitX();
  double angle_rad = 0.0;

  bool moving() const { return angle_rad != 0.0; }
};

double SampleTime(int64_t k, double rate_hz) {
  return static_cast<double>(std::llround(static_cast<double>(k) * 1e6 / rate_hz)) / 1e6;
}

int64_t SampleCount(double seconds, double rate_hz) {
  return static_cast<int64_t>(std::llround(seconds * rate_hz));
}

// The site's Earth rate and specific force in n, formed once a run (each
// Site::EarthRate() is a sincos of the latitude).
struct SiteVectors {
  Vec3<double> omega_n, f_n;
};

// At rest at attitude l: the rates the unit senses, in b; a sample's
// increments are these times its dt.
struct RestRates {
  Vec3<double> omega_b, f_b;
};
RestRates RestRatesAt(const Mat3<double>& l, const SiteVectors& site) {
  return {l.transpose() * site.omega_n, l.transpose() * site.f_n};
}

// The increments of a motion sample over (ta, tb] (dt long) from the table
// angles th_a, th_b at its ends and c, s, the integrals of cos(theta),
// sin(theta) over it: the integral of R(theta)^T v is
// v C - (a x v) S + (a.v) a (dt - C).
void MotionIncrements(const Phase& ph, double th_a, double th_b, double c, double s, double dt,
                      const SiteVectors& site, Vec3<double>* dtheta_b, Vec3<double>* dv_b) {
  const Vec3<double>& omega_n = site.omega_n;
  const Vec3<double>& f_n = site.f_n;
  const Vec3<double>& a = ph.axis_n;
  auto rotated_integral = [&](const Vec3<double>& v) -> Vec3<double> {
    return v * c - a.cross(v) * s + a * (a.dot(v) * (dt - c));
  };
  *dtheta_b = ph.l0.transpose() * (a * (th_b - th_a) + rotated_integral(omega_n));
  *dv_b = ph.l0.transpose() * rotated_integral(f_n);
}

// True increments over (ta, tb] inside one motion (t0, t1 its bounds).
void IntegrateInterval(const Phase& ph, double t0, double t1, double ta, double tb,
                       const SiteVectors& site, Vec3<double>* dtheta_b, Vec3<double>* dv_b) {
  const double dt = tb - ta;
  // C, S by 5-point Gauss-Legendre on panels of at most 0.02 rad.
  const double span = t1 - t0;
  const double th_a = TurnProfileAngle(ph.angle_rad, (ta - t0) / span);
  const double th_b = TurnProfileAngle(ph.angle_rad, (tb - t0) / span);
  using GL = GaussLegendre5;
  const int sub = std::max(1, static_cast<int>(std::ceil(std::abs(th_b - th_a) / 0.02)));
  const double h = dt / sub;
  double c = 0.0, s = 0.0;
  for (int j = 0; j < sub; ++j) {
    const double mid = ta + (j + 0.5) * h;
    for (int q = 0; q < GL::kPoints; ++q) {
      const double t = mid + 0.5 * h * GL::kNodes[q];
      const double th = TurnProfileAngle(ph.angle_rad, (t - t0) / span);
      c += 0.5 * h * GL::kWeights[q] * std::cos(th);
      s += 0.5 * h * GL::kWeights[q] * std::sin(th);
    }
  }
  MotionIncrements(ph, th_a, th_b, c, s, dt, site, dtheta_b, dv_b);
}

}  // namespace

// The profile theta / angle (TurnProfileAngle of angle 1) of one motion
// sample: at its start, end and middle (the middle Gauss-Legendre node),
// and at the other four nodes minus the middle's, of the one panel
// IntegrateInterval uses for a sample that moves at most 0.02 rad.
struct MotionSampleProfile {
  double u_a = 0.0, u_b = 0.0, u_mid = 0.0;
  std::array<double, 4> du{};  // nodes 0, 1, 3, 4
};

struct MotionPhaseProfile {
  int64_t k0 = 0, k1 = 0;
  std::vector<MotionSampleProfile> samples;  // samples k0 + 1 .. k1
};

struct MotionProfiles {
  double rate_hz = 0.0;
  std::vector<MotionPhaseProfile> phases;

  const MotionPhaseProfile* Find(int64_t k0, int64_t k1) const {
    for (const MotionPhaseProfile& p : phases) {
      if (p.k0 == k0 && p.k1 == k1) return &p;
    }
    return nullptr;
  }
};

namespace {

constexpr int kOuterNodes[4] = {0, 1, 3, 4};

MotionPhaseProfile MakePhaseProfile(const Phase& ph, double rate_hz) {
  using GL = GaussLegendre5;
  MotionPhaseProfile out;
  out.k0 = ph.k0;
  out.k1 = ph.k1;
  // IntegrateInterval's arithmetic with sub = 1, angle 1.
  const double t0 = SampleTime(ph.k0, rate_hz), t1 = SampleTime(ph.k1, rate_hz), span = t1 - t0;
  for (int64_t k = ph.k0 + 1; k <= ph.k1; ++k) {
    const double ta = SampleTime(k - 1, rate_hz), tb = SampleTime(k, rate_hz), h = tb - ta;
    const double mid = ta + 0.5 * h;
    auto u = [&](double t) { return TurnProfileAngle(1.0, (t - t0) / span); };
    MotionSampleProfile p;
    p.u_a = u(ta);
    p.u_b = u(tb);
    p.u_mid = u(mid + 0.5 * h * GL::kNodes[2]);
    for (int j = 0; j < 4; ++j) p.du[j] = u(mid + 0.5 * h * GL::kNodes[kOuterNodes[j]]) - p.u_mid;
    out.samples.push_back(p);
  }
  return out;
}

// IntegrateInterval from a sample's tabulated profile: false (nothing
// written) when the sample moves more than its one panel's 0.02 rad. The
// five nodes' cos(theta_mid + d), sin(theta_mid + d) from one sincos at the
// middle and the series of cos d, sin d (|d| < 0.012 rad: the first term
// left out, d^8 / 8! or d^9 / 9!, is below 1e-20).
bool IntegrateTabulated(const Phase& ph, const MotionSampleProfile& p, double dt, const SiteVectors& site,
                        Vec3<double>* dtheta_b, Vec3<double>* dv_b) {
  using GL = GaussLegendre5;
  const double angle = ph.angle_rad;
  const double th_a = angle * p.u_a, th_b = angle * p.u_b;
  if (std::ceil(std::abs(th_b - th_a) / 0.02) > 1.0) return false;
  const double th_mid = angle * p.u_mid;
  const double cos_mid = std::cos(th_mid), sin_mid = std::sin(th_mid);
  double cos_sum = GL::kWeights[2], sin_sum = 0.0;  // sum of w cos d, w sin d
  for (int j = 0; j < 4; ++j) {
    const double d = angle * p.du[j], d2 = d * d;
    const double w = GL::kWeights[kOuterNodes[j]];
    cos_sum += w * (1.0 - d2 * (1.0 / 2.0 - d2 * (1.0 / 24.0 - d2 * (1.0 / 720.0))));
    sin_sum += w * d * (1.0 - d2 * (1.0 / 6.0 - d2 * (1.0 / 120.0 - d2 * (1.0 / 5040.0))));
  }
  const double c = 0.5 * dt * (cos_mid * cos_sum - sin_mid * sin_sum);
  const double s = 0.5 * dt * (sin_mid * cos_sum + cos_mid * sin_sum);
  MotionIncrements(ph, th_a, th_b, c, s, dt, site, dtheta_b, dv_b);
  return true;
}

// The extended model's path: what the unit undergoes at any instant of the
// timeline, and the integral of a reading over any interval of it.
class Timeline {
 public:
  Timeline(const std::vector<Phase>& phases, double rate_hz, const Site& site)
      : phases_(phases), rate_hz_(rate_hz), omega_n_(site.EarthRate()), f_n_(site.SpecificForce()) {}

  // The integral over (a, b] of reading(Kinematics at t): a rest piece is
  // constant, a motion is integrated by 5-point Gauss-Legendre on panels of
  // at most 0.02 rad of table angle, split at the phase bounds. Before the
  // first phase and after the last the unit rests at their attitudes.
  template <typename Reading>
  Vec3<double> Integrate(double a, double b, const Reading& reading) {
    Vec3<double> sum = Vec3<double>::Zero();
    const double start = Time(phases_.front().k0), end = Time(phases_.back().k1);
    if (a < start) {
      const double to = std::min(b, start);
      sum += reading(RestAt(phases_.front().l0)) * (to - a);
      a = to;
    }
    if (b > end && a < b) {
      const double from = std::max(a, end);
      const Phase& last = phases_.back();
      sum += reading(RestAt(RotationAbout<double>(last.axis_n, last.angle_rad) * last.l0)) * (b - from);
      b = from;
    }
    if (a >= b) return sum;
    // The first phase that overlaps (a, b].
    while (hint_ > 0 && Time(phases_[hint_].k0) > a) --hint_;
    while (hint_ + 1 < phases_.size() && Time(phases_[hint_].k1) <= a) ++hint_;
    for (size_t i = hint_; i < phases_.size(); ++i) {
      const Phase& ph = phases_[i];
      const double t0 = Time(ph.k0), t1 = Time(ph.k1);
      if (t0 >= b) break;
      const double lo = std::max(a, t0), hi = std::min(b, t1);
      if (hi <= lo) continue;
      if (!ph.moving()) {
        sum += reading(RestAt(ph.l0)) * (hi - lo);
        continue;
      }
      using GL = GaussLegendre5;
      const double span = t1 - t0;
      const double swept = TurnProfileAngle(ph.angle_rad, (hi - t0) / span) -
                           TurnProfileAngle(ph.angle_rad, (lo - t0) / span);
      const int sub = std::max(1, static_cast<int>(std::ceil(std::abs(swept) / 0.02)));
      const double h = (hi - lo) / sub;
      for (int j = 0; j < sub; ++j) {
        const double mid = lo + (j + 0.5) * h;
        for (int q = 0; q < GL::kPoints; ++q) {
          sum += reading(Moving(ph, t0, span, mid + 0.5 * h * GL::kNodes[q])) * (0.5 * h * GL::kWeights[q]);
        }
      }
    }
    return sum;
  }

 private:
  double Time(int64_t k) const { return SampleTime(k, rate_hz_); }

  Kinematics<double> RestAt(const Mat3<double>& l) const {
    const RestRates r = RestRatesAt(l, {omega_n_, f_n_});
    Kinematics<double> x;
    x.omega_b = r.omega_b;
    x.f_b = r.f_b;
    return x;  // alpha zero: the table is Earth-fixed
  }

  // A motion about the fixed axis a: L = R(a, theta) L0, omega_n = a theta'
  // + Omega_n, and omega_b = L^T omega_n gives alpha_b = L^T (a theta'' -
  // theta' a x Omega_n).
  Kinematics<double> Moving(const Phase& ph, double t0, double span, double t) const {
    const double tau = (t - t0) / span;
    const double rate = TurnProfileRate(ph.angle_rad, span, tau);
    const Mat3<double> lt = (RotationAbout<double>(ph.axis_n, TurnProfileAngle(ph.angle_rad, tau)) * ph.l0).transpose();
    Kinematics<double> x;
    x.omega_b = lt * (ph.axis_n * rate + omega_n_);
    x.alpha_b = lt * (ph.axis_n * TurnProfileAcceleration(ph.angle_rad, span, tau) - rate * ph.axis_n.cross(omega_n_));
    x.f_b = lt * f_n_;
    return x;
  }

  const std::vector<Phase>& phases_;
  double rate_hz_;
  Vec3<double> omega_n_, f_n_;
  size_t hint_ = 0;
};

double GroupSpread(const SimulatorOptions& o, const ParamInfo& info) {
  return info.field == Field::kBias ? o.spread_bias : o.spread_other;
}

// Whether parameter i exists (the accelerometer's xy, xz, yz are zero by
// the definition of the instrument frame).
bool IsFreeParam(const ParamInfo& info) {
  return !(info.sensor == Sensor::kAcc && info.field == Field::kMisalign &&
           (info.index == kXY || info.index == kXZ || info.index == kYZ));
}

Vec3<double> NormalVec3(NormalStream& rng, double sigma) {
  const double x = rng.Normal(), y = rng.Normal(), z = rng.Normal();
  return Vec3<double>(x, y, z) * sigma;
}

// Realised attitudes of the statics and turns of one run.
struct TableRealisation {
  std::vector<Mat3<double>> attitude;  // per step (statics)
  std::vector<Vec3<double>> axis_n;    // per step (rotations)
  std::vector<double> angle_rad;       // per step (rotations)
};

TableRealisation RealiseTable(const SimulatorOptions& o, NormalStream& rng) {
  const Plan& plan = o.plan;
  const size_t n = plan.steps.size();
  TableRealisation tr;
  tr.attitude.assign(n, Mat3<double>::Identity());
  tr.axis_n.assign(n, Vec3<double>::UnitX());
  tr.angle_rad.assign(n, 0.0);
  const double sigma_setup = o.roughness_deg * kDegToRad;
  const double sigma_axis =
      o.turn_axis_roughness_deg.value_or(o.roughness_deg / 3.0) * kDegToRad;
  for (size_t i = 0; i < n; ++i) {
    const Step& st = plan.steps[i];
    if (st.is_static()) {
      if (plan.IsSetUp(static_cast<int>(i))) {
        tr.attitude[i] = ExpSO3<double>(NormalVec3(rng, sigma_setup)) * st.Attitude();
      } else {
        tr.attitude[i] = RotationAbout<double>(tr.axis_n[i - 1], tr.angle_rad[i - 1]) *
                         tr.attitude[i - 2];
      }
    } else {
      tr.axis_n[i] = ExpSO3<double>(NormalVec3(rng, sigma_axis)) * GeoUnit(st.axis);
      tr.angle_rad[i] = st.angle_rad * (1.0 + o.turn_angle_rel * rng.Normal());
    }
  }
  return tr;
}

// The run's timeline: pad, static, pad, motion, pad, static, ... with a
// move between consecutive set-up statics. Fills the segments.
std::vector<Phase> BuildTimeline(const SimulatorOptions& o, const TableRealisation& tr,
                                 std::vector<std::pair<int64_t, int64_t>>* step_ranges) {
  const Plan& plan = o.plan;
  const int64_t n_static = SampleCount(o.static_s, o.rate_hz);
  const int64_t n_turn = SampleCount(o.turn_s, o.rate_hz);
  const int64_t n_move = SampleCount(o.move_s, o.rate_hz);
  const int64_t n_pad = SampleCount(o.pad_s, o.rate_hz);
  std::vector<Phase> phases;
  int64_t k = 0;
  auto add = [&](int64_t count, const Mat3<double>& l0, const Vec3<double>& axis, double angle) {
    if (count <= 0) return;
    Phase ph;
    ph.k0 = k;
    ph.k1 = k + count;
    ph.l0 = l0;
    ph.axis_n = axis;
    ph.angle_rad = angle;
    phases.push_back(ph);
    k += count;
  };
  auto rest = [&](int64_t count, const Mat3<double>& l) { add(count, l, Vec3<double>::UnitX(), 0.0); };
  step_ranges->assign(plan.steps.size(), {0, 0});
  for (size_t i = 0; i < plan.steps.size(); ++i) {
    const Step& st = plan.steps[i];
    if (st.is_static()) {
      const Mat3<double>& l = tr.attitude[i];
      if (i == 0) {
        rest(n_pad, l);
      } else if (plan.steps[i - 1].is_static()) {
        const Mat3<double>& prev = tr.attitude[i - 1];
        const Vec3<double> rot = LogSO3(l * prev.transpose());
        const double angle = rot.norm();
        if (angle > 1e-12) {
          add(n_move, prev, rot / angle, angle);
        } else {
          rest(n_move, prev);
        }
        rest(n_pad, l);
      }
      (*step_ranges)[i] = {k, k + n_static};
      rest(n_static, l);
      rest(n_pad, l);
    } else {
      (*step_ranges)[i] = {k, k + n_turn};
      add(n_turn, tr.attitude[i - 1], tr.axis_n[i], tr.angle_rad[i]);
      rest(n_pad, tr.attitude[i + 1]);
    }
  }
  return phases;
}

Params DrawParams(const ExpectedMagnitudes& mag, NormalStream& rng) {
  Params p;
  for (int i = 0; i < kNumParams; ++i) {
    const ParamInfo& info = ParamTable()[i];
    const double x = rng.Normal();
    if (IsFreeParam(info)) ParamRef(p, i) = mag.ForParam(i) * x;
  }
  return p;
}

// The extended terms of the unit: given, or drawn entry by entry (all 22
// draws always made, so that a group's values do not depend on which others
// are simulated).
Extended DrawExtended(const SimulatorOptions& o) {
  if (o.extended) return *o.extended;
  const ExtendedTermMagnitudes& m = o.extended_magnitudes;
  const double sigma[kNumExtGroups] = {m.gsens_radps_per_mps2, m.acc_k2_per_mps2, m.acc_lever_m, m.time_offset_s};
  NormalStream rng(MixSeed(o.seed, 0, kExtendedStream));
  Extended e;
  for (ExtGroup g : kExtGroups) {
    const double s = sigma[static_cast<int>(g)];
    for (int i = ExtGroupOffset(g); i < ExtGroupOffset(g) + ExtGroupSize(g); ++i) e.At(i) = s * rng.Normal();
    if (s > 0.0) e.modelled |= ExtGroupBit(g);
  }
  return e;
}

// The unit's thermal polynomials about T0, p0 = systematic (issue 17).
ThermalParams DrawThermal(const SimulatorOptions& o, const ExpectedMagnitudes& mag, const Params& systematic) {
  ThermalParams th;
  th.reference_c = ThermalReferenceC(o.temperatures_c);
  th.degree = o.thermal_degree;
  th.p0 = systematic;
  NormalStream rng(MixSeed(o.seed, 0, kThermal));
  for (int k = 1; k <= o.thermal_degree; ++k) {
    const double per_c_k = o.thermal_magnitude / std::pow(kThermalSpanC, k);
    for (int i = 0; i < kNumParams; ++i) {
      const double x = rng.Normal();
      if (IsFreeParam(ParamTable()[i])) ParamRef(th.tc[k - 1], i) = per_c_k * mag.ForParam(i) * x;
    }
  }
  // The rate term from a stream of its own (numbered last), so that a
  // campaign without it draws what it drew before.
  if (o.gyro_bias_tdot > 0.0) {
    NormalStream rate_rng(MixSeed(o.seed, 0, kThermalRate));
    th.gyro_bias_tdot = NormalVec3(rate_rng, o.gyro_bias_tdot);
  }
  return th;
}

SimulatedRun SimulateRun(const SimulatorOptions& o, const Site& site, const NoiseSpec& noise,
                         const ExpectedMagnitudes& mag, const Params& systematic, const Extended& ext,
                         const std::optional<ThermalParams>& thermal, int run) {
  SimulatedRun out;
  char name[32];
  std::snprintf(name, sizeof(name), "run%02d", run + 1);
  out.name = name;

  // Run-to-run: each parameter around the unit's systematic value.
  NormalStream param_rng(MixSeed(o.seed, run, kRunParams));
  Params truth = thermal ? thermal->At(o.temperatures_c[run]) : systematic;
  for (int i = 0; i < kNumParams; ++i) {
    const ParamInfo& info = ParamTable()[i];
    const double x = param_rng.Normal();
    if (IsFreeParam(info)) ParamRef(truth, i) += GroupSpread(o, info) * mag.ForParam(i) * x;
  }
  // A temperature that drifts inside the run: every sample's parameters at
  // the sensor's temperature mid-sample, the run's own offset (its
  // run-to-run spread) kept; the truth is their in-run mean.
  const bool drifting = thermal && TemperatureDrifts(o);
  Params offset;
  if (drifting) {
    const Params at_run = thermal->At(o.temperatures_c[run]);
    for (int i = 0; i < kNumParams; ++i) ParamRef(offset, i) = ParamValue(truth, i) - ParamValue(at_run, i);
  }
  auto params_at = [&](double t_s) {
    const SensorTemperature st = SensorTemperatureAt(o, run, t_s - SampleTime(0, o.rate_hz));
    Params p = thermal->At(st.temp_c, st.rate_c_per_s);
    for (int i = 0; i < kNumParams; ++i) ParamRef(p, i) += ParamValue(offset, i);
    return p;
  };
  std::array<double, kNumParams> truth_sum{};

  NormalStream table_rng(MixSeed(o.seed, run, kTable));
  const TableRealisation tr = RealiseTable(o, table_rng);
  std::vector<std::pair<int64_t, int64_t>> ranges;
  const std::vector<Phase> phases = BuildTimeline(o, tr, &ranges);
  const int64_t n_samples = phases.back().k1 + 1;
  Timeline timeline(phases, o.rate_hz, site);

  for (size_t i = 0; i < o.plan.steps.size(); ++i) {
    const Step& st = o.plan.steps[i];
    out.segments.rows.push_back(
        {st.id, SampleTime(ranges[i].first, o.rate_hz), SampleTime(ranges[i].second, o.rate_hz), 0});
    if (st.is_static()) out.truth.attitudes[st.id] = tr.attitude[i];
  }
  out.t_first_s = SampleTime(0, o.rate_hz);
  out.t_last_s = SampleTime(n_samples - 1, o.rate_hz);
  if (o.truth_only) {
    out.truth.params = truth;
    return out;
  }

  NormalStream noise_rng(MixSeed(o.seed, run, kNoise), o.white_noise);
  NormalStream walk_rng(MixSeed(o.seed, run, kBiasWalk));
  const double arw = noise.arw_rad_sqrt_s();
  const double vrw = noise.vrw_mps_sqrt_s();
  // Noise-free: no draws (adding zeros), a fifth of a noise-free campaign's time.
  const bool noisy = arw > 0.0 || vrw > 0.0;
  const bool walk = o.bias_instability_acc_mps2 > 0.0 || o.bias_instability_gyro_radps > 0.0;
  Vec3<double> walk_acc = Vec3<double>::Zero(), walk_gyro = Vec3<double>::Zero();
  Vec3<double> walk_acc_sum = Vec3<double>::Zero(), walk_gyro_sum = Vec3<double>::Zero();
  if (walk) {
    walk_acc = NormalVec3(walk_rng, o.bias_instability_acc_mps2);
    walk_gyro = NormalVec3(walk_rng, o.bias_instability_gyro_radps);
  }
  Mat3<double> a_acc = SensorMatrix(truth.acc);
  Mat3<double> a_gyro = SensorMatrix(truth.gyro);
  Params at_sample = truth;

  ImuLog& log = out.log;
  log.kind = o.output;
  ReserveLarge(&log.t, n_samples);
  ReserveLarge(&log.v, n_samples);
  ReserveLarge(&log.line, n_samples);
  log.t.resize(n_samples);
  log.v.resize(n_samples);
  log.line.resize(n_samples);
  size_t phase = 0;
  // Of the current phase: a rest's rates, a motion's shared profile
  // (SimulatorOptions::motion_profiles).
  const SiteVectors site_n{site.EarthRate(), site.SpecificForce()};
  size_t current = phases.size();
  RestRates rest;
  const MotionPhaseProfile* profile = nullptr;
  CHECK(!o.motion_profiles || o.motion_profiles->rate_hz == o.rate_hz) << "motion profiles of another rate";
  double total_dt = 0.0;
  for (int64_t k = 0; k < n_samples; ++k) {
    const double tb = SampleTime(k, o.rate_hz);
    // Sample 0 stands for (-1/rate, 0], at rest at the first attitude.
    const double ta = k == 0 ? -1.0 / o.rate_hz : SampleTime(k - 1, o.rate_hz);
    const double dt = tb - ta;
    Vec3<double> dtheta, dv;              // the true increments (the paper's path)
    Vec3<double> read_gyro, read_acc;     // the extended model's readings
    if (ext.Any()) {
      // The extended model's readings integrated over the sample (the
      // gyros' over their own, shifted interval); bias walk and noise below.
      read_gyro = timeline.Integrate(GyroTime(ta, ext), GyroTime(tb, ext), [&](const Kinematics<double>& x) {
        return MeasureGyroExtended(truth.gyro, ext, x.omega_b, x.f_b);
      });
      read_acc =
          timeline.Integrate(ta, tb, [&](const Kinematics<double>& x) { return MeasureAccExtended(truth.acc, ext, x); });
    } else if (k == 0) {
      // At rest at the first attitude.
      const RestRates r = RestRatesAt(phases.front().l0, site_n);
      dtheta = r.omega_b * dt;
      dv = r.f_b * dt;
    } else {
      while (phases[phase].k1 < k) ++phase;
      const Phase& ph = phases[phase];
      if (phase != current) {
        current = phase;
        if (!ph.moving()) rest = RestRatesAt(ph.l0, site_n);
        profile = o.motion_profiles && ph.moving() ? o.motion_profiles->Find(ph.k0, ph.k1) : nullptr;
      }
      if (!ph.moving()) {
        dtheta = rest.omega_b * dt;
        dv = rest.f_b * dt;
      } else if (profile == nullptr ||
                 !IntegrateTabulated(ph, profile->samples[k - ph.k0 - 1], dt, site_n, &dtheta, &dv)) {
        IntegrateInterval(ph, SampleTime(ph.k0, o.rate_hz), SampleTime(ph.k1, o.rate_hz), ta, tb, site_n,
                          &dtheta, &dv);
      }
    }
    if (walk) {
      const double phi = std::exp(-dt / o.bias_tau_s);
      const double q = std::sqrt(1.0 - phi * phi);
      walk_acc = phi * walk_acc + NormalVec3(walk_rng, q * o.bias_instability_acc_mps2);
      walk_gyro = phi * walk_gyro + NormalVec3(walk_rng, q * o.bias_instability_gyro_radps);
      if (k > 0) {
        walk_acc_sum += walk_acc * dt;
        walk_gyro_sum += walk_gyro * dt;
      }
    }
    if (k > 0) total_dt += dt;
    if (drifting) {
      at_sample = params_at(0.5 * (ta + tb));
      a_acc = SensorMatrix(at_sample.acc);
      a_gyro = SensorMatrix(at_sample.gyro);
      if (k > 0) {
        for (int i = 0; i < kNumParams; ++i) truth_sum[i] += ParamValue(at_sample, i) * dt;
      }
    }
    // The same noise draws, in the same order, on either path.
    Vec3<double> meas_gyro, meas_acc;
    if (ext.Any()) {
      meas_gyro = read_gyro + walk_gyro * dt;
      meas_acc = read_acc + walk_acc * dt;
    } else {
      meas_gyro = a_gyro * dtheta + (at_sample.gyro.bias + walk_gyro) * dt;
      meas_acc = a_acc * dv + (at_sample.acc.bias + walk_acc) * dt;
    }
    if (noisy) {
      meas_gyro += NormalVec3(noise_rng, arw * std::sqrt(dt));
      meas_acc += NormalVec3(noise_rng, vrw * std::sqrt(dt));
    }
    const double div = o.output == OutputKind::kRate ? dt : 1.0;
    log.t[k] = tb;
    for (int j = 0; j < 3; ++j) {
      log.v[k][j] = meas_gyro[j] / div;
      log.v[k][3 + j] = meas_acc[j] / div;
    }
    log.line[k] = static_cast<int>(k + 2);  // line 1 is the header
  }
  if (thermal) {
    NormalStream thermometer_rng(MixSeed(o.seed, run, kThermometer));
    ReserveLarge(&log.temp_gyro_c, n_samples);
    log.temp_gyro_c.resize(n_samples);
    if (!TemperatureDrifts(o)) {
      for (int64_t k = 0; k < n_samples; ++k) {
        log.temp_gyro_c[k] = o.temperatures_c[run] + o.thermometer_noise_c * thermometer_rng.Normal();
      }
    } else {
      // The thermometer's first-order lag, exact for a temperature linear
      // over each sample interval, starting settled at T(0).
      const double lag = o.thermometer_lag_s;
      double reading = SensorTemperatureAt(o, run, 0.0).temp_c, previous = reading;
      for (int64_t k = 0; k < n_samples; ++k) {
        const double t_s = SampleTime(k, o.rate_hz) - SampleTime(0, o.rate_hz);
        const double temp = SensorTemperatureAt(o, run, t_s).temp_c;
        if (k > 0 && lag > 0.0) {
          // y' = (T - y) / lag with T linear from `previous` to `temp` over dt.
          const double dt = 1.0 / o.rate_hz;
          const double slope = (temp - previous) / dt;
          reading = temp - slope * lag + (reading - previous + slope * lag) * std::exp(-dt / lag);
        } else {
          reading = temp;
        }
        previous = temp;
        log.temp_gyro_c[k] = reading + o.thermometer_noise_c * thermometer_rng.Normal();
      }
    }
  }
  if (drifting) {
    for (int i = 0; i < kNumParams; ++i) ParamRef(truth, i) = truth_sum[i] / total_dt;
  }
  // The truth is the in-run mean of each parameter (method.md section 1).
  if (walk) {
    truth.acc.bias += walk_acc_sum / total_dt;
    truth.gyro.bias += walk_gyro_sum / total_dt;
  }
  out.truth.params = truth;
  out.truth.extended = ext;
  return out;
}

}  // namespace

bool TemperatureDrifts(const SimulatorOptions& o) {
  const bool ramp = std::any_of(o.ramp_c_per_min.begin(), o.ramp_c_per_min.end(), [](double r) { return r != 0.0; });
  return ramp || o.settle_from_c.has_value() || o.gyro_bias_tdot > 0.0;
}

SensorTemperature SensorTemperatureAt(const SimulatorOptions& o, int run, double t_s) {
  CHECK(run >= 0 && static_cast<size_t>(run) < o.temperatures_c.size());
  SensorTemperature out;
  out.temp_c = o.temperatures_c[run];
  if (!o.ramp_c_per_min.empty()) {
    const double rate = o.ramp_c_per_min[o.ramp_c_per_min.size() == 1 ? 0 : run] / 60.0;
    out.temp_c += rate * t_s;
    out.rate_c_per_s += rate;
  }
  if (o.settle_from_c) {
    const double step = *o.settle_from_c - o.temperatures_c[run];
    const double tau = o.settle_tau_s;
    const double decay = std::exp(-t_s / tau);
    if (o.overshoot > 0.0) {
      const double w = kPi / std::log(1.0 / o.overshoot) / tau;
      out.temp_c += step * decay * (std::cos(w * t_s) + std::sin(w * t_s) / (w * tau));
      out.rate_c_per_s -= step * decay * std::sin(w * t_s) * (w + 1.0 / (w * tau * tau));
    } else {
      out.temp_c += step * decay;
      out.rate_c_per_s -= step * decay / tau;
    }
  }
  return out;
}

bool ExtendedTermMagnitudes::Any() const {
  return gsens_radps_per_mps2 > 0.0 || acc_k2_per_mps2 > 0.0 || acc_lever_m > 0.0 || time_offset_s > 0.0;
}

void ValidateSimulatorOptions(const SimulatorOptions& o) {
  auto require = [](bool ok, const std::string& what) {
    if (!ok) throw InputError("simulate: " + what);
  };
  Preset(o.preset);
  require(o.runs >= 1 && o.runs <= 99, "--runs must be between 1 and 99");
  require(std::isfinite(o.rate_hz) && o.rate_hz > 0.0 && o.rate_hz <= 1e5,
          "--rate_hz must be in (0, 100000]");
  require(o.static_s * o.rate_hz >= 2.0, "--static_s must hold at least two samples");
  require(o.turn_s * o.rate_hz >= 2.0, "--turn_s must hold at least two samples");
  require(o.move_s * o.rate_hz >= 2.0, "--move_s must hold at least two samples");
  require(o.pad_s >= 0.0, "--pad_s must not be negative");
  require(o.roughness_deg >= 0.0 && o.roughness_deg <= 20.0, "--roughness_deg must be in [0, 20]");
  require(o.turn_angle_rel >= 0.0 && o.turn_angle_rel < 0.1, "turn angle error must be in [0, 0.1)");
  require(o.spread_bias >= 0.0 && o.spread_other >= 0.0, "run-to-run spreads must not be negative");
  require(o.bias_instability_acc_mps2 >= 0.0 && o.bias_instability_gyro_radps >= 0.0,
          "bias instability must not be negative");
  require(o.bias_tau_s > 0.0, "--bias_tau_s must be positive");
  require(std::abs(o.latitude_deg) <= 90.0, "--latitude_deg must be in [-90, 90]");
  const ExtendedTermMagnitudes& x = o.extended_magnitudes;
  for (double m : {x.gsens_radps_per_mps2, x.acc_k2_per_mps2, x.acc_lever_m, x.time_offset_s}) {
    require(std::isfinite(m) && m >= 0.0, "extended term magnitudes must be finite and not negative");
  }
  require(x.gsens_radps_per_mps2 <= 1e-2 && x.acc_k2_per_mps2 <= 1e-2 && x.acc_lever_m <= 1.0 &&
              x.time_offset_s <= 1.0,
          "extended term magnitudes beyond any unit: --gsens_radps_per_mps2 and --acc_k2_per_mps2 at most 1e-2, "
          "--acc_lever_m and --time_offset_s at most 1");
  require(o.temperatures_c.empty() || o.temperatures_c.size() == static_cast<size_t>(o.runs),
          "--temperatures_c must give one temperature a run (" + std::to_string(o.runs) + " runs, " +
              std::to_string(o.temperatures_c.size()) + " temperatures)");
  require(std::all_of(o.temperatures_c.begin(), o.temperatures_c.end(),
                      [](double t) { return std::isfinite(t) && t > -273.15 && t < 1000.0; }),
          "--temperatures_c must be in (-273.15, 1000) degC");
  require(o.thermal_degree >= 0 && o.thermal_degree <= kMaxThermalDegree, "--thermal_true_degree must be 0 to 3");
  require(o.thermal_magnitude >= 0.0 && o.thermometer_noise_c >= 0.0,
          "--thermal_magnitude and --thermometer_noise_c must not be negative");
  const bool profile = !o.ramp_c_per_min.empty() || o.settle_from_c || o.gyro_bias_tdot != 0.0 ||
                       o.thermometer_lag_s != 0.0;
  require(!profile || !o.temperatures_c.empty(),
          "a temperature profile (--ramp_c_per_min, --settle_from_c, --thermometer_lag_s, --gyro_bias_tdot) "
          "needs --temperatures_c");
  require(o.ramp_c_per_min.size() <= 1 || o.ramp_c_per_min.size() == o.temperatures_c.size(),
          "--ramp_c_per_min must give one rate for every run or one a run");
  require(std::all_of(o.ramp_c_per_min.begin(), o.ramp_c_per_min.end(),
                      [](double r) { return std::isfinite(r) && std::abs(r) <= 100.0; }),
          "--ramp_c_per_min must be within +-100 degC/min");
  require(std::isfinite(o.settle_tau_s) && o.settle_tau_s > 0.0, "--settle_tau_s must be positive");
  require(o.overshoot >= 0.0 && o.overshoot < 1.0, "--overshoot must be in [0, 1)");
  require(!o.settle_from_c || (std::isfinite(*o.settle_from_c) && *o.settle_from_c > -273.15),
          "--settle_from_c must be above -273.15 degC");
  require(std::isfinite(o.thermometer_lag_s) && o.thermometer_lag_s >= 0.0, "--thermometer_lag_s must not be negative");
  require(std::isfinite(o.gyro_bias_tdot) && o.gyro_bias_tdot >= 0.0, "--gyro_bias_tdot must not be negative");
  require(!(TemperatureDrifts(o) && o.extended_magnitudes.Any() && !o.temperatures_c.empty()),
          "a temperature that drifts inside a run is simulated with the paper's model only (no extended terms)");
  if (o.noise) {
    require(o.noise->arw_deg_sqrt_h >= 0.0 && o.noise->vrw_mps_sqrt_h >= 0.0,
            "noise levels must not be negative");
  }
  require(!o.plan.steps.empty(), "the plan has no steps");
  require(!o.truth_only || (o.bias_instability_acc_mps2 == 0.0 && o.bias_instability_gyro_radps == 0.0),
          "the truth without samples cannot hold the bias instability's in-run mean");
  auto known = [](const std::string& unit, const std::vector<UnitName>& names) {
    return std::any_of(names.begin(), names.end(), [&](const UnitName& n) { return unit == n.name; });
  };
  require(known(o.gyro_unit, GyroUnitNames()), "--gyro_unit must be rad/s, deg/s, deg/h or counts");
  require(known(o.acc_unit, AccUnitNames()), "--acc_unit must be m/s^2, g or counts");
  require(o.nominal.has_value() || (o.gyro_unit != "counts" && o.acc_unit != "counts"),
          "counts need a nominal conversion");
  if (o.nominal) {
    for (int i = 0; i < 3; ++i) {
      require(o.nominal->gyro_scale[i] != 0.0 && o.nominal->acc_scale[i] != 0.0,
              "a nominal scale must not be zero");
    }
  }
}

std::shared_ptr<const MotionProfiles> MakeMotionProfiles(const SimulatorOptions& o) {
  ValidateSimulatorOptions(o);
  ValidatePlan(o.plan, "plan");
  auto out = std::make_shared<MotionProfiles>();
  out->rate_hz = o.rate_hz;
  // The timeline's bounds come from the plan and the durations; a draw
  // only decides whether a move between equal attitudes is a rest.
  NormalStream table_rng(MixSeed(o.seed, 0, kTable));
  std::vector<std::pair<int64_t, int64_t>> ranges;
  for (const Phase& ph : BuildTimeline(o, RealiseTable(o, table_rng), &ranges)) {
    if (ph.moving()) out->phases.push_back(MakePhaseProfile(ph, o.rate_hz));
  }
  return out;
}

SimulatedCampaign Simulate(const SimulatorOptions& o) {
  ValidateSimulatorOptions(o);
  ValidatePlan(o.plan, "plan");
  const GradePreset preset = Preset(o.preset);
  const NoiseSpec noise = o.noise.value_or(preset.noise);
  const ExpectedMagnitudes mag = o.magnitudes.value_or(preset.magnitudes);

  SimulatedCampaign c;
  c.plan = o.plan;
  c.site.latitude_rad = o.latitude_deg * kDegToRad;
  c.site.height_m = o.height_m;
  c.site.gravity_mps2 = o.gravity_mps2.value_or(NormalGravity(c.site.latitude_rad, o.height_m));

  CampaignConfig& cfg = c.config;
  cfg.latitude_deg = o.latitude_deg;
  cfg.height_m = o.height_m;
  cfg.gravity_mps2 = c.site.gravity_mps2;
  cfg.output = o.output;
  cfg.turntable_accuracy_deg = o.roughness_deg;
  cfg.noise = noise;
  cfg.expected = mag;
  cfg.gyro_unit = o.gyro_unit;
  cfg.acc_unit = o.acc_unit;
  if (o.gyro_unit == "counts" || o.acc_unit == "counts") cfg.nominal = o.nominal;
  if (o.bias_instability_acc_mps2 > 0.0 || o.bias_instability_gyro_radps > 0.0) {
    BiasInstabilitySpec b;
    b.acc_ug = o.bias_instability_acc_mps2 / (1e-6 * kStandardGravityMps2);
    b.gyro_deg_h = o.bias_instability_gyro_radps * 3600.0 / kDegToRad;
    b.tau_s = o.bias_tau_s;
    cfg.bias_instability = b;
  }

  NormalStream unit_rng(MixSeed(o.seed, 0, kUnitStream));
  const Params systematic = o.systematic.value_or(DrawParams(mag, unit_rng));
  const Extended ext = DrawExtended(o);
  if (!o.temperatures_c.empty()) c.thermal = DrawThermal(o, mag, systematic);
  for (int r = 0; r < o.runs; ++r) {
    c.runs.push_back(SimulateRun(o, c.site, noise, mag, systematic, ext, c.thermal, r));
    ConvertLogFromSi(cfg.Units(), &c.runs.back().log);
    cfg.runs.push_back(c.runs.back().name);
  }

  auto num = [](double x) {
    char buf[64];
    std::snprintf(buf, sizeof(buf), "%.10g", x);
    return std::string(buf);
  };
  cfg.simulation["generator"] = "simucal simulate";
  cfg.simulation["seed"] = std::to_string(o.seed);
  cfg.simulation["preset"] = o.preset;
  cfg.simulation["rate_hz"] = num(o.rate_hz);
  cfg.simulation["static_s"] = num(o.static_s);
  cfg.simulation["turn_s"] = num(o.turn_s);
  cfg.simulation["move_s"] = num(o.move_s);
  cfg.simulation["roughness_deg"] = num(o.roughness_deg);
  cfg.simulation["turn_axis_roughness_deg"] =
      num(o.turn_axis_roughness_deg.value_or(o.roughness_deg / 3.0));
  cfg.simulation["turn_angle_rel"] = num(o.turn_angle_rel);
  cfg.simulation["spread_bias"] = num(o.spread_bias);
  cfg.simulation["spread_other"] = num(o.spread_other);
  cfg.simulation["bias_instability_acc_mps2"] = num(o.bias_instability_acc_mps2);
  cfg.simulation["bias_instability_gyro_radps"] = num(o.bias_instability_gyro_radps);
  cfg.simulation["bias_tau_s"] = num(o.bias_tau_s);
  // Only when simulated, so that a campaign without them is as before.
  const ExtendedTermMagnitudes& x = o.extended_magnitudes;
  if (x.gsens_radps_per_mps2 > 0.0) cfg.simulation["gsens_radps_per_mps2"] = num(x.gsens_radps_per_mps2);
  if (x.acc_k2_per_mps2 > 0.0) cfg.simulation["acc_k2_per_mps2"] = num(x.acc_k2_per_mps2);
  if (x.acc_lever_m > 0.0) cfg.simulation["acc_lever_m"] = num(x.acc_lever_m);
  if (x.time_offset_s > 0.0) cfg.simulation["time_offset_s"] = num(x.time_offset_s);
  if (c.thermal) {
    std::string temps;
    for (double t : o.temperatures_c) temps += (temps.empty() ? "" : ",") + num(t);
    cfg.simulation["temperatures_c"] = temps;
    cfg.simulation["thermal_degree"] = std::to_string(o.thermal_degree);
    cfg.simulation["thermal_magnitude"] = num(o.thermal_magnitude);
    cfg.simulation["thermometer_noise_c"] = num(o.thermometer_noise_c);
    // The profile only when given, so that a soak campaign is as before.
    std::string ramps;
    for (double r : o.ramp_c_per_min) ramps += (ramps.empty() ? "" : ",") + num(r);
    if (!ramps.empty()) cfg.simulation["ramp_c_per_min"] = ramps;
    if (o.settle_from_c) {
      cfg.simulation["settle_from_c"] = num(*o.settle_from_c);
      cfg.simulation["settle_tau_s"] = num(o.settle_tau_s);
      cfg.simulation["overshoot"] = num(o.overshoot);
    }
    if (o.thermometer_lag_s > 0.0) cfg.simulation["thermometer_lag_s"] = num(o.thermometer_lag_s);
    if (o.gyro_bias_tdot > 0.0) cfg.simulation["gyro_bias_tdot"] = num(o.gyro_bias_tdot);
  }
  return c;
}

Truth SimulatedCampaign::MakeTruth() const {
  Truth t;
  for (const SimulatedRun& r : runs) t.runs[r.name] = r.truth;
  t.thermal = thermal;
  return t;
}

void WriteSimulatedCampaign(const SimulatedCampaign& c, const std::string& dir, bool gzip) {
  WriteCampaignFolder(dir, [&](const std::string& tmp) {
    // A perfect table (roughness 0) is stated as kPerfectTableAccuracyDeg:
    // campaign.yaml needs a positive accuracy.
    CampaignConfig config = c.config;
    if (!(config.turntable_accuracy_deg > 0.0)) config.turntable_accuracy_deg = kPerfectTableAccuracyDeg;
    WriteCampaignYaml(config, JoinPath(tmp, "campaign.yaml"));
    WritePlanYaml(c.plan, JoinPath(tmp, "plan.yaml"));
    for (const SimulatedRun& r : c.runs) {
      const std::string run_dir = JoinPath(tmp, r.name);
      fs::create_directories(run_dir);
      WriteImuCsv(r.log, JoinPath(run_dir, gzip ? "imu.csv.gz" : "imu.csv"));
      WriteSegmentsCsv(r.segments, JoinPath(run_dir, "segments.csv"));
    }
    WriteTruthJson(c.MakeTruth(), JoinPath(tmp, "truth.json"));
  });
}

}  // namespace simucal
