#include "problems/joint_calibration.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "src/methods/closed_form.h"
#include "src/methods/handheld_start.h"
#include "src/base/cpu_time.h"
#include "src/base/error.h"
#include "src/base/statistics.h"
#include "src/model/sensor_model.h"
#include "src/model/strapdown.h"

namespace simucal {

namespace {

// The closed-form start and the joint problem's input for one run.
JointInput PrepareJoint(const RunMeasurements& m, const Plan* plan, const CampaignConfig& config,
                        const Site& site, JointRun* run, const Params* scalar_start = nullptr) {
  run->start_method = "zero";
  if (scalar_start != nullptr) {
    run->start = *scalar_start;
    run->start_method = ClosedFormMethodName(ClosedFormMethod::kScalar);
  } else if (plan != nullptr) {
    for (ClosedFormMethod method : {ClosedFormMethod::kScalar, ClosedFormMethod::kSequential}) {
      try {
        // One iteration is start enough: its errors (~1 % of the parameters)
        // are far inside the joint problem's basin, and it halves the passes
        // over the turn samples.
        ClosedFormOptions start_options;
        start_options.iterations = 1;
        run->start = CalibrateClosedForm(method, m, *plan, site, start_options).parameters;
        run->start_method = ClosedFormMethodName(method);
        break;
      } catch (const InputError&) {
        // The plan lacks what this method needs: try the next start.
      }
    }
  }
  run->noise = ResolveNoise(config.noise, m);
  JointInput in;
  in.measurements = &m;
  in.plan = plan;
  in.site = site;
  in.noise = run->noise;
  in.turntable_accuracy_deg = config.turntable_accuracy_deg;
  in.expected = config.expected;
  in.initial = run->start;
  // North from the gyros when the mean of a static resolves Earth rate well.
  double min_duration = 1e300;
  for (const StaticMeasurement& s : m.statics) min_duration = std::min(min_duration, s.duration_s);
  const bool gyro_north = run->noise.arw_rad_sqrt_s / std::sqrt(min_duration) < 0.1 * site.EarthRate().norm();
  in.initial_attitudes = InitialAttitudes(m, plan, run->start, gyro_north);
  return in;
}

}  // namespace

JointRun CalibrateJoint(const RunMeasurements& m, const Plan* plan, const CampaignConfig& config,
                        const Site& site, const JointOptions& options, const Params* scalar_start) {
  JointRun run;
  const auto start = ThreadCpuClock::now();
  const JointInput in = PrepareJoint(m, plan, config, site, &run, scalar_start);
  run.start_s = CpuSecondsSince(start);
  run.result = SolveJoint(in, options);
  return run;
}

std::vector<JointResult> CalibratePooled(const std::vector<const RunMeasurements*>& runs, const Plan* plan,
                                         const CampaignConfig& config, const Site& site,
                                         const JointOptions& options) {
  PooledInput pin;
  std::vector<JointRun> starts(runs.size());
  for (size_t r = 0; r < runs.size(); ++r) pin.runs.push_back(PrepareJoint(*runs[r], plan, config, site, &starts[r]));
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
  std::vector<double> durations;
  for (const StaticMeasurement& s : m.statics) durations.push_back(s.duration_s);
  const double median_static_s = Median(durations);
  const double sigma_mean_rate = run.noise.arw_rad_sqrt_s / std::sqrt(median_static_s);
  JointInput in;
  in.measurements = &m;
  in.site = site;
  in.noise = run.noise;
  in.expected = config.expected;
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
  run.result = SolveJoint(in, solve_options);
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
  return rr;
}

}  // namespace simucal
