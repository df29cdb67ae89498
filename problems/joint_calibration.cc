#include "problems/joint_calibration.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>

#include "problems/model_selection.h"
#include "src/data/grade.h"
#include "src/methods/closed_form.h"
#include "src/methods/handheld_start.h"
#include "src/base/cpu_time.h"
#include "src/base/error.h"
#include "src/base/statistics.h"
#include "src/model/sensor_model.h"
#include "src/model/strapdown.h"

namespace simucal {

namespace {

// The magnitudes that judge observability: imu.expected, else the typical
// ones of the unit's grade (imu.grade, else InferGrade of the whitening ARW).
void SetExpected(const CampaignConfig& config, const NoiseLevels& noise, JointRun* run, JointInput* in) {
  run->grade = GradeOf(config, noise.arw_rad_sqrt_s);
  in->expected = config.expected;
  if (!in->expected) {
    in->expected = GradeDefaults(run->grade).magnitudes;
    in->expected_source = std::string("typical of a ") + UnitGradeName(run->grade) + "-grade unit; no imu.expected";
  }
}

// The first-order Gauss-Markov instability of campaign.yaml, SI.
std::optional<GaussMarkovBias> BiasInstabilityOf(const CampaignConfig& config) {
  if (!config.bias_instability) return std::nullopt;
  const BiasInstabilitySpec& b = *config.bias_instability;
  return GaussMarkovBias{b.acc_mps2(), b.gyro_radps(), b.tau_s};
}

// A start from the data, for plans the closed-form methods refuse (built as
// a handheld session's): the nominal parameters with the gyro biases of the
// statics, each static's mean rate minus the Earth rate in its levelled
// programmed attitude (up from its accelerometers, north from the plan),
// averaged over the statics. Set-up statics by TRIAD on the accelerometers
// with north from the gyros (gyro_north) or the plan; a static reached by a
// turn is the attitude before it carried through the integrated turn (Earth
// rate compensated), re-levelled by its accelerometers. Unlike TRIAD with
// the plan's north after a turn, this keeps what the gyros say the turn did:
// a full turn ends where it started only if the gyros say so.
Params DataStartParams(const RunMeasurements& m, const Plan& plan, const Site& site) {
  Params start;
  Vec3<double> sum = Vec3<double>::Zero();
  for (const StaticMeasurement& s : m.statics) {
    const Vec3<double> north = plan.steps[s.step].Attitude().row(0).transpose();
    const Mat3<double> l = AttitudeFromUpNorth(s.acc_mps2, north);
    sum += s.gyro_radps - l.transpose() * site.EarthRate();
  }
  if (!m.statics.empty()) start.gyro.bias = sum / static_cast<double>(m.statics.size());
  return start;
}

std::vector<Mat3<double>> DataStartAttitudes(const RunMeasurements& m, const Plan& plan, const Site& site,
                                             const Params& start, bool gyro_north) {
  std::vector<Mat3<double>> out;
  for (size_t s = 0; s < m.statics.size(); ++s) {
    const StaticMeasurement& st = m.statics[s];
    Vec3<double> north = plan.steps[st.step].Attitude().row(0).transpose();
    for (const TurnMeasurement& t : m.turns) {
      if (t.static_after != static_cast<int>(s)) continue;
      StrapdownIntegrator<double> integ;
      for (size_t k = 0; k < t.dtheta.size(); ++k) {
        integ.Add(CorrectIncrement(start.gyro, t.dtheta[k], t.dt_s[k]), t.dt_s[k]);
      }
      north = integ.Attitude(out[t.static_before], site.EarthRate()).row(0).transpose();
      gyro_north = false;  // the turn's, not this static's Earth-rate reading
    }
    if (gyro_north) {
      const Vec3<double> omega = Correct(start.gyro, st.gyro_radps);
      if (omega.cross(st.acc_mps2).norm() > 1e-12 * omega.norm() * st.acc_mps2.norm()) north = omega;
    }
    out.push_back(AttitudeFromUpNorth(st.acc_mps2, north));
  }
  return out;
}

// Whether the mean of the shortest static resolves Earth rate to 10 %.
bool GyrosResolveEarthRate(const RunMeasurements& m, const NoiseLevels& noise, const Site& site) {
  double min_duration = 1e300;
  for (const StaticMeasurement& s : m.statics) min_duration = std::min(min_duration, s.duration_s);
  return noise.arw_rad_sqrt_s / std::sqrt(min_duration) < 0.1 * site.EarthRate().norm();
}

// The joint problem's input for one run and its possible starts: the
// closed-form one (scalar, one iteration, else sequential), else the starts
// from the data, north from the gyros (when they resolve Earth rate) and
// from the plan.
struct Prepared {
  JointInput input;  // initial and initial_attitudes: the first start
  struct Start {
    std::string method;
    Params params;
    std::vector<Mat3<double>> attitudes;
  };
  std::vector<Start> starts;
};

// Says so when scattered sample times (TurnMeasurement::timing_sigma_rad)
// widen a turn's angle noise beyond 0.5 % of its white noise; the sigmas
// hold the term either way.
void NoteTiming(const RunMeasurements& m, const NoiseLevels& noise, std::vector<std::string>* notes) {
  double worst = 0.0;
  const TurnMeasurement* at = nullptr;
  for (const TurnMeasurement& t : m.turns) {
    const double white = noise.arw_rad_sqrt_s * std::sqrt(t.duration_s);
    if (t.timing_sigma_rad > 0.1 * white && t.timing_sigma_rad / white > worst) {
      worst = t.timing_sigma_rad / white;
      at = &t;
    }
  }
  if (at == nullptr) return;
  // The intervals' scatter for the note only: every calibration passes here.
  double scatter2 = 0.0;
  size_t intervals = 0;
  for (const TurnMeasurement& t : m.turns) {
    for (double dt : t.dt_s) scatter2 += (dt - m.median_dt_s) * (dt - m.median_dt_s);
    intervals += t.dt_s.size();
  }
  char buf[480];
  std::snprintf(buf, sizeof(buf),
                "the sample intervals scatter by %.3g ms RMS about their median %.4g ms (receive-time stamps, or a "
                "coarse clock): rates times those intervals put an error in the turn angles that the white noise "
                "does not hold, up to %.3g arcsec (turn '%s', against %.3g arcsec of white noise); it is in the "
                "turns' noise and the sigmas",
                std::sqrt(scatter2 / static_cast<double>(intervals)) * 1e3, m.median_dt_s * 1e3,
                at->timing_sigma_rad / kDegToRad * 3600.0, at->id.c_str(),
                noise.arw_rad_sqrt_s * std::sqrt(at->duration_s) / kDegToRad * 3600.0);
  notes->push_back(buf);
}

Prepared PrepareJoint(const RunMeasurements& m, const Plan* plan, const CampaignConfig& config, const Site& site,
                      JointRun* run, const Params* scalar_start = nullptr) {
  Prepared out;
  run->noise = ResolveNoise(config.noise, m);
  if (!config.noise_source.empty()) run->noise.source = config.noise_source;
  NoteTiming(m, run->noise, &run->notes);
  const bool gyro_north = GyrosResolveEarthRate(m, run->noise, site);
  if (plan != nullptr) {
    for (ClosedFormMethod method : {ClosedFormMethod::kScalar, ClosedFormMethod::kSequential}) {
      try {
        // One iteration is start enough: its errors (~1 % of the parameters)
        // are far inside the joint problem's basin, and it halves the passes
        // over the turn samples.
        ClosedFormOptions start_options;
        start_options.iterations = 1;
        const Params p = CalibrateClosedForm(method, m, *plan, site, start_options).parameters;
        // North from the gyros when the mean of a static resolves Earth rate well.
        out.starts.push_back({ClosedFormMethodName(method), p, InitialAttitudes(m, plan, p, gyro_north)});
        break;
      } catch (const InputError&) {
        // The plan lacks what this method needs: try the next start.
      }
    }
    if (out.starts.empty()) {
      const Params p = DataStartParams(m, *plan, site);
      if (gyro_north) {
        out.starts.push_back({"from the data, north from the gyros", p, DataStartAttitudes(m, *plan, site, p, true)});
      }
      out.starts.push_back({"from the data, north from the plan", p, DataStartAttitudes(m, *plan, site, p, false)});
    }
  } else {
    out.starts.push_back({"zero", Params{}, InitialAttitudes(m, plan, Params{}, gyro_north)});
  }
  JointInput& in = out.input;
  in.measurements = &m;
  in.plan = plan;
  in.site = site;
  in.noise = run->noise;
  in.turntable_accuracy_deg = config.turntable_accuracy_deg;
  in.turn_angle_accuracy_deg = config.turn_angle_accuracy_deg;
  in.bias_instability = BiasInstabilityOf(config);
  SetExpected(config, run->noise, run, &in);
  run->start_method = out.starts[0].method;
  run->start = out.starts[0].params;
  in.initial = out.starts[0].params;
  in.initial_attitudes = out.starts[0].attitudes;
  return out;
}

}  // namespace

JointRun CalibrateJoint(const RunMeasurements& m, const Plan* plan, const CampaignConfig& config,
                        const Site& site, const JointOptions& options, const Params* scalar_start) {
  JointRun run;
  const auto start = ThreadCpuClock::now();
  Prepared prepared = PrepareJoint(m, plan, config, site, &run, scalar_start);
  run.start_s = CpuSecondsSince(start);
  if (prepared.starts.size() == 1) {
    run.result = SolveWithModel(prepared.input, options);
    if (prepared.starts[0].method.rfind("from the data", 0) == 0) {
      run.notes.push_back("no closed-form start for this plan: started " + run.start_method);
    }
    return run;
  }
  // Several starts: each solved, the lower final cost kept (a turn's angle
  // may reach the fit only weakly, and a start far from it can settle in
  // another minimum). A start Ceres cannot use is said and skipped; when
  // every start fails, the first one's error stands.
  std::string costs;
  std::optional<size_t> best;
  std::optional<NumericalError> first_error;
  for (size_t k = 0; k < prepared.starts.size(); ++k) {
    JointInput in = prepared.input;
    in.initial = prepared.starts[k].params;
    in.initial_attitudes = prepared.starts[k].attitudes;
    std::string outcome;
    try {
      JointResult r = SolveWithModel(in, options);
      char buf[64];
      std::snprintf(buf, sizeof(buf), " (chi-square %.6g)", 2.0 * r.final_cost);
      outcome = buf;
      if (!best || r.final_cost < run.result.final_cost) {
        run.result = std::move(r);
        best = k;
      }
    } catch (const NumericalError& e) {
      if (!first_error) first_error = e;
      outcome = " (failed: " + std::string(e.what()) + ")";
    }
    costs += (k > 0 ? "; " : "") + prepared.starts[k].method + outcome;
  }
  if (!best) throw *first_error;
  run.start_method = prepared.starts[*best].method;
  run.start = prepared.starts[*best].params;
  run.notes.push_back("no closed-form start for this plan: solved from " + std::to_string(prepared.starts.size()) +
                      " starts, " + costs + "; kept the lower: " + run.start_method);
  return run;
}

JointInput PrepareJointInput(const RunMeasurements& m, const Plan* plan, const CampaignConfig& config,
                             const Site& site) {
  JointRun run;
  return PrepareJoint(m, plan, config, site, &run).input;
}

std::vector<JointResult> CalibratePooled(const std::vector<const RunMeasurements*>& runs, const Plan* plan,
                                         const CampaignConfig& config, const Site& site,
                                         const JointOptions& options) {
  PooledInput pin;
  std::vector<JointRun> starts(runs.size());
  for (size_t r = 0; r < runs.size(); ++r) {
    pin.runs.push_back(PrepareJoint(*runs[r], plan, config, site, &starts[r]).input);
  }
  return SolveJointPooled(pin, options);
}

JointRun CalibrateHandheld(const RunMeasurements& m, const CampaignConfig& config, const Site& site,
                           const JointOptions& options) {
  if (m.statics.size() < 9) {
    throw InputError("handheld session: " + std::to_string(m.statics.size()) +
                     " statics found; at least 9 different attitudes are needed (12 or more recommended)");
  }
  JointRun run;
  run.start_method = "closed form (accelerometers from |f| = g, gyros from the motions)";
  run.noise = ResolveNoise(config.noise, m);
  if (!config.noise_source.empty()) run.noise.source = config.noise_source;
  NoteTiming(m, run.noise, &run.notes);
  std::vector<double> durations;
  for (const StaticMeasurement& s : m.statics) durations.push_back(s.duration_s);
  const double median_static_s = Median(durations);
  const double sigma_mean_rate = run.noise.arw_rad_sqrt_s / std::sqrt(median_static_s);
  JointInput in;
  in.measurements = &m;
  in.site = site;
  in.noise = run.noise;
  in.bias_instability = BiasInstabilityOf(config);
  SetExpected(config, run.noise, &run, &in);
  // Earth rate needs the latitude: without one (gravity_mps2 alone) the
  // site's latitude 0 means nothing, and Earth rate stays out.
  const bool resolved = sigma_mean_rate <= site.EarthRate().norm();
  in.model_earth_rate = resolved && config.HasLatitude();
  char buf[400];
  std::snprintf(buf, sizeof(buf), "the sigma of a static's mean rate (%.3g deg/h, median static %.1f s) is %s Earth rate (%.3g deg/h)",
                sigma_mean_rate * 3600.0 / kDegToRad, median_static_s, resolved ? "below" : "above",
                site.EarthRate().norm() * 3600.0 / kDegToRad);
  if (config.HasLatitude()) {
    run.notes.push_back(std::string("Earth rate ") + (resolved ? "kept in" : "left out of") + " the gyro model: " + buf);
  } else {
    run.notes.push_back(std::string("Earth rate left out of the gyro model: campaign.yaml gives no site.latitude_deg "
                                    "(give it to model Earth rate); ") + buf);
  }
  // The start: closed-form guesses of both triads, attitudes from gravity
  // and the motions (src/methods/handheld_start.h).
  const auto start = ThreadCpuClock::now();
  HandheldStart hs = StartHandheld(m, site, in.model_earth_rate);
  run.start = hs.params;
  in.initial = run.start;
  in.initial_attitudes = std::move(hs.attitudes);
  run.start_s = CpuSecondsSince(start);
  // Near its minimum the cost of a handheld session changes by its own
  // rounding (about 1e-13 of it over a few hundred residuals, measured on the
  // Xsens log): below 1e-12 Levenberg-Marquardt only takes steps it refuses
  // (26 of 38 iterations there). The estimates then differ from the
  // tightest ones by 5e-6 of their sigma (the Xsens log), less than the
  // choice of start changes them (2e-5).
  JointOptions solve_options = options;
  solve_options.function_tolerance = std::max(options.function_tolerance, 1e-12);
  run.result = SolveWithModel(in, solve_options);
  return run;
}

RunReport MakeJointRunReport(const std::string& name, const JointResult& r) {
  RunReport rr;
  rr.name = name;
  rr.SetValues(r.params);
  for (const std::string& o : r.outliers) rr.notes.push_back("outlier: " + o);
  for (int i = 0; i < kNumParams; ++i) {
    ParamEstimate& e = rr.parameters[i];
    e.has_sigma = true;
    if (std::isfinite(r.sigma[i])) e.sigma = r.sigma[i];
    e.observable = r.observable[i];
    e.weakly_observed = r.weakly_observed[i];
    e.reason = r.reason[i];
  }
  // Correlation from the covariance; NaN where a sigma is null or zero.
  rr.correlation.assign(kNumParams * kNumParams, std::nan(""));
  for (int i = 0; i < kNumParams; ++i) {
    for (int k = 0; k < kNumParams; ++k) {
      const double s = r.sigma[i] * r.sigma[k];
      if (std::isfinite(s) && s > 0.0) rr.correlation[i * kNumParams + k] = r.covariance(i, k) / s;
    }
  }
  for (const JointResult::MeasurementResidual& m : r.residual_list) {
    rr.residuals.push_back({m.id, m.type, {m.whitened[0], m.whitened[1], m.whitened[2]}});
  }
  if (r.extended_active) {
    rr.SetExtendedValues(r.extended);
    for (int i = 0; i < kNumExtParams; ++i) {
      ParamEstimate& e = rr.extended_parameters[i];
      e.has_sigma = true;
      if (std::isfinite(r.extended_sigma[i])) e.sigma = r.extended_sigma[i];
      e.observable = r.extended_observable[i];
      e.reason = r.extended_reason[i];
    }
  }
  rr.model_tests = r.model_tests;
  return rr;
}

}  // namespace simucal
