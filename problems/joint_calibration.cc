#include "problems/joint_calibration.h"

#include <algorithm>
#include <cmath>

#include "src/closed_form.h"
#include "src/error.h"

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

RunReport MakeJointRunReport(const std::string& name, const JointResult& r) {
  RunReport rr;
  rr.name = name;
  rr.SetValues(r.params);
  for (int i = 0; i < kNumParams; ++i) {
    ParamEstimate& e = rr.parameters[i];
    e.has_sigma = true;
    if (std::isfinite(r.sigma[i])) e.sigma = r.sigma[i];
    e.observable = r.observable[i];
    e.reason = r.reason[i];
  }
  return rr;
}

}  // namespace simucal
