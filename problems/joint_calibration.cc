#include "problems/joint_calibration.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "problems/model_selection.h"
#include "src/methods/closed_form.h"
#include "src/base/error.h"
#include "src/base/statistics.h"
#include "src/model/sensor_model.h"
#include "src/model/strapdown.h"

namespace simucal {

namespace {

// The closed-form start and the joint problem's input for one run.
JointInput PrepareJoint(const RunMeasurements& m, const Plan* plan, const CampaignConfig& config,
                        const Site& site, JointRun* run) {
  run->start_method = "zero";
  if (plan != nullptr) {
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
                        const Site& site, const JointOptions& options) {
  JointRun run;
  const JointInput in = PrepareJoint(m, plan, config, site, &run);
  run.result = SolveWithModel(in, options);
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
  run.start_method = "nominal, gyro biases of the longest static";
  run.noise = ResolveNoise(config.noise, m);
  std::vector<double> durations;
  size_t longest = 0;
  for (size_t s = 0; s < m.statics.size(); ++s) {
    durations.push_back(m.statics[s].duration_s);
    if (m.statics[s].duration_s > m.statics[longest].duration_s) longest = s;
  }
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
  // The start: nominal conversion, gyro biases from the longest static.
  run.start.gyro.bias = m.statics[longest].gyro_radps;
  if (in.model_earth_rate) run.start.gyro.bias.setZero();
  in.initial = run.start;
  // Attitudes: the first levelled with an arbitrary azimuth, each next one
  // the previous carried through the motion by the gyros, then levelled.
  for (size_t s = 0; s < m.statics.size(); ++s) {
    const Vec3<double> up = m.statics[s].acc_mps2;
    Vec3<double> north = up.unitOrthogonal();
    if (s > 0) {
      Mat3<double> l = in.initial_attitudes.back();
      for (const TurnMeasurement& t : m.turns) {
        if (t.static_after != static_cast<int>(s)) continue;
        StrapdownIntegrator<double> integ;
        for (size_t k = 0; k < t.dtheta.size(); ++k) {
          integ.Add(CorrectIncrement(run.start.gyro, t.dtheta[k], t.dt_s[k]), t.dt_s[k]);
        }
        l = l * integ.body();
      }
      north = l.row(0).transpose();
    }
    in.initial_attitudes.push_back(AttitudeFromUpNorth(up, north));
  }
  run.result = SolveWithModel(in, options);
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
