#include "problems/plan_evaluate.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <glog/logging.h>
#include <nlohmann/json.hpp>

#include "problems/joint_calibration.h"
#include "problems/joint_problem.h"
#include "src/base/error.h"
#include "src/data/measurements.h"
#include "src/base/parallel.h"
#include "src/model/sensor_model.h"
#include "src/sim/simulator.h"
#include "src/methods/study.h"
#include "src/model/units.h"

namespace simucal {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A noise-free campaign of the bench with the unit's magnitudes; g_true is
// the g the simulated unit senses. Its static means do not depend on the
// static length, nor its turns on the moves between set-ups: the samples
// are simulated with short ones and the measurements given the bench's
// timeline (Timeline, OnTimeline).
SimulatedCampaign NoiseFreeCampaign(const BenchSettings& bench, const UnitSpec& unit,
                                    const EvaluateOptions& options, double static_s, double g_true,
                                    bool truth_only = false) {
  SimulatorOptions so = SimulatorOptionsFor(bench, unit);
  so.truth_only = truth_only;
  if (!truth_only) so.move_s = std::max(1.0, 2.0 / options.model_rate_hz);
  const SimulatorOptions defaults;
  so.seed = options.seed;
  so.noise = NoiseSpec{};
  so.bias_instability_acc_mps2 = defaults.bias_instability_acc_mps2;
  so.bias_instability_gyro_radps = defaults.bias_instability_gyro_radps;
  so.bias_tau_s = defaults.bias_tau_s;
  so.rate_hz = options.model_rate_hz;
  so.static_s = static_s;
  so.gravity_mps2 = g_true;
  return Simulate(so);
}

// The bench's timeline (segments, first and last sample; they depend on
// neither the seed nor the truth) without samples: a campaign at the
// bench's durations and the unit's rate.
SimulatedCampaign Timeline(const BenchSettings& bench, const UnitSpec& unit) {
  EvaluateOptions options;
  options.model_rate_hz = unit.rate_hz;
  return NoiseFreeCampaign(bench, unit, options, bench.static_s, unit.MakeSite().gravity_mps2, /*truth_only=*/true);
}

const Segment& SegmentOf(const SimulatedCampaign& timeline, const std::string& step) {
  const Segment* seg = timeline.runs[0].segments.Find(step);
  if (seg == nullptr) throw InputError("plan evaluate: no segment for step '" + step + "'");
  return *seg;
}

// Measurements of a campaign with short statics, given the statics of the
// timeline: their interval and duration (hence their whitening).
void OnTimeline(const SimulatedCampaign& timeline, RunMeasurements* m) {
  for (StaticMeasurement& s : m->statics) {
    const Segment& seg = SegmentOf(timeline, s.id);
    s.t_start = seg.t_start;
    s.t_end = seg.t_end;
    s.duration_s = seg.t_end - seg.t_start;
  }
}

}  // namespace

JointInput JointInputAtTruth(const SimulatedRun& run, const Plan& plan, const RunMeasurements& m, const Site& site,
                             const UnitSpec& unit, const BenchSettings& bench, bool extended) {
  JointInput in;
  in.measurements = &m;
  in.plan = &plan;
  in.site = site;
  in.noise.arw_rad_sqrt_s = unit.noise.arw_rad_sqrt_s();
  in.noise.vrw_mps_sqrt_s = unit.noise.vrw_mps_sqrt_s();
  in.turntable_accuracy_deg = bench.roughness_deg;
  in.expected = unit.expected;
  in.initial = run.truth.params;
  for (const StaticMeasurement& s : m.statics) in.initial_attitudes.push_back(run.truth.attitudes.at(s.id));
  if (extended) {
    in.extended.active = true;
    in.extended.groups = kAllExtGroups;
    in.extended.initial = run.truth.extended;
  }
  return in;
}

JointResult JointAtTruth(const SimulatedCampaign& c, const RunMeasurements& m, const Site& site,
                         const UnitSpec& unit, const BenchSettings& bench, bool covariance, bool response,
                         bool extended) {
  const JointInput in = JointInputAtTruth(c.runs[0], c.plan, m, site, unit, bench, extended);
  JointOptions options;
  options.covariance = covariance;
  options.response = response;
  return SolveJoint(in, options);
}

namespace {

RunMeasurements MeasurementsOf(const SimulatedCampaign& c) {
  return ExtractMeasurements(c.runs[0].log, c.runs[0].segments, c.plan, "simulated");
}

// The bias instability's part of the joint error variance. The joint
// problem weights with white noise only, so under a Gauss-Markov bias its
// error is H d: H = d(estimate) / d(measurement summaries), the linear
// response of the joint solution at the truth of the noise-free campaign
// (JointResult::response: a static mean's accelerometer or gyro component,
// or a constant gyro rate over a turn's samples, which is its mean bias to
// first order), and d the summaries' bias errors: the bias mean over each
// static or turn minus its mean over the run, which the truth holds. d's
// covariance follows from the process (GaussMarkovMeanCovariance); axes
// and sensors are independent. Returns diag(H cov(d) H^T).
std::array<double, kNumParams> JointInstabilityVariance(const SimulatedCampaign& timeline, const RunMeasurements& m0,
                                                        const JointResult& base, const UnitSpec& unit) {
  const double sigma[2] = {unit.bias_instability_acc_mps2, unit.bias_instability_gyro_radps};
  const int n_statics = static_cast<int>(m0.statics.size());
  CHECK_EQ(base.response.cols(), 6 * n_statics + 3 * static_cast<int>(m0.turns.size()));
  std::vector<BiasSummary> summaries;
  std::vector<int> columns;  // of the response
  for (int sensor = 0; sensor < 2; ++sensor) {
    if (sigma[sensor] <= 0.0) continue;
    for (int axis = 0; axis < 3; ++axis) {
      for (int s = 0; s < n_statics; ++s) {
        summaries.push_back({sensor, axis, m0.statics[s].t_start, m0.statics[s].t_end});
        columns.push_back(6 * s + 3 * sensor + axis);
      }
      // The joint problem uses only the gyros of a turn.
      for (size_t t = 0; sensor == 1 && t < m0.turns.size(); ++t) {
        const Segment& seg = SegmentOf(timeline, m0.turns[t].id);
        summaries.push_back({sensor, axis, seg.t_start, seg.t_end});
        columns.push_back(6 * n_statics + 3 * static_cast<int>(t) + axis);
      }
    }
  }
  Eigen::MatrixXd h(kNumParams, columns.size());
  for (size_t k = 0; k < columns.size(); ++k) h.col(k) = base.response.col(columns[k]);
  const SimulatedRun& run = timeline.runs[0];
  const Eigen::MatrixXd cov = BiasSummaryCovariance(summaries, unit.BiasInstability(), run.t_first_s, run.t_last_s);
  const Eigen::MatrixXd hch = h * cov * h.transpose();
  std::array<double, kNumParams> out;
  for (int i = 0; i < kNumParams; ++i) out[i] = std::max(0.0, hch(i, i));
  return out;
}

std::string NeedsReason(const std::string& message) {
  std::string s = message;
  const std::string prefix = "plan: ";
  if (s.rfind(prefix, 0) == 0) s = s.substr(prefix.size());
  return s;
}

double Hypot4(double a, double b, double c, double d) { return std::sqrt(a * a + b * b + c * c + d * d); }

void FlagAboveExpected(const UnitSpec& unit, std::array<ParamPrediction, kNumParams>* params) {
  for (int i = 0; i < kNumParams; ++i) {
    ParamPrediction& p = (*params)[i];
    if (!p.observable) continue;
    const double expected = unit.expected.ForParam(i);
    if (expected > 0.0 && p.sigma > expected) {
      p.observable = false;
      p.reason = "sigma above the expected magnitude";
    }
  }
}

}  // namespace

SimulatorOptions SimulatorOptionsFor(const BenchSettings& bench, const UnitSpec& unit) {
  SimulatorOptions so;
  so.plan = bench.plan;
  so.roughness_deg = bench.roughness_deg;
  so.static_s = bench.static_s;
  so.turn_s = bench.turn_s;
  so.move_s = bench.move_s;
  so.rate_hz = unit.rate_hz;
  so.noise = unit.noise;
  so.magnitudes = unit.expected;
  so.bias_instability_acc_mps2 = unit.bias_instability_acc_mps2;
  so.bias_instability_gyro_radps = unit.bias_instability_gyro_radps;
  so.bias_tau_s = unit.bias_tau_s;
  so.latitude_deg = unit.latitude_deg;
  so.height_m = unit.height_m;
  so.gravity_mps2 = unit.gravity_mps2;
  return so;
}

std::string MethodPrediction::label() const {
  return iteration == 0 ? method : method + " it" + std::to_string(iteration);
}

const MethodPrediction* PlanEvaluation::Find(const std::string& method, int iteration) const {
  for (const MethodPrediction& m : methods) {
    if (m.method == method && m.iteration == iteration) return &m;
  }
  return nullptr;
}

MethodPrediction PredictJoint(const BenchSettings& bench, const UnitSpec& unit, const EvaluateOptions& options) {
  const Site site = unit.MakeSite();
  const SimulatedCampaign c = NoiseFreeCampaign(bench, unit, options, 1.0, site.gravity_mps2);
  const SimulatedCampaign timeline = Timeline(bench, unit);
  RunMeasurements m = MeasurementsOf(c);
  OnTimeline(timeline, &m);
  const bool instability = unit.bias_instability_acc_mps2 > 0.0 || unit.bias_instability_gyro_radps > 0.0;
  const bool gravity = unit.gravity_sigma_mps2 > 0.0;
  const JointResult white = JointAtTruth(c, m, site, unit, bench, /*covariance=*/true, instability || gravity);
  std::array<double, kNumParams> instability2{};
  if (instability) instability2 = JointInstabilityVariance(timeline, m, white, unit);
  // Knowledge of g: a unit sensing g + sigma_g calibrated with g. Its static
  // accelerometer means are those at g times (g + sigma_g) / g, bias
  // excepted; the estimate's change is the joint solution's response to
  // that (first order; the second, (sigma_g / g)^2, is 1e-13 of it).
  Eigen::Matrix<double, kNumParams, 1> gravity_shift = Eigen::Matrix<double, kNumParams, 1>::Zero();
  if (gravity) {
    const Vec3<double> bias = c.runs[0].truth.params.acc.bias;
    for (size_t s = 0; s < m.statics.size(); ++s) {
      const Vec3<double> d = (m.statics[s].acc_mps2 - bias) * (unit.gravity_sigma_mps2 / site.gravity_mps2);
      gravity_shift += white.response.middleCols<3>(6 * s) * d;
    }
  }
  MethodPrediction out;
  out.method = "joint";
  for (int i = 0; i < kNumParams; ++i) {
    ParamPrediction& p = out.params[i];
    p.noise = white.sigma[i];
    p.instability = std::sqrt(instability2[i]);
    p.gravity = std::abs(gravity_shift[i]);
    p.sigma = std::isfinite(white.sigma[i]) ? Hypot4(p.noise, p.instability, 0.0, p.gravity) : kNaN;
    p.observable = white.observable[i] && std::isfinite(p.sigma);
    p.reason = white.reason[i];
  }
  if (options.extended) {
    // The extended terms beside the 21: their white-noise CRB; the 21's
    // noise part is that of this solve (estimating the terms costs the 21
    // some information), their instability part the paper model's sandwich.
    const JointResult ext = JointAtTruth(c, m, site, unit, bench, /*covariance=*/true, /*response=*/false,
                                         /*extended=*/true);
    for (int i = 0; i < kNumParams; ++i) {
      ParamPrediction& p = out.params[i];
      p.noise = ext.sigma[i];
      p.sigma = std::isfinite(ext.sigma[i]) ? Hypot4(p.noise, p.instability, 0.0, p.gravity) : kNaN;
      p.observable = ext.observable[i] && std::isfinite(p.sigma);
      p.reason = ext.reason[i];
    }
    out.has_extended = true;
    for (int i = 0; i < kNumExtParams; ++i) {
      ParamPrediction& p = out.extended[i];
      p.noise = ext.extended_sigma[i];
      p.sigma = ext.extended_observable[i] ? p.noise : kNaN;
      p.observable = ext.extended_observable[i] && std::isfinite(p.sigma);
      p.reason = ext.extended_reason[i];
    }
  }
  FlagAboveExpected(unit, &out.params);
  return out;
}

ClosedFormModel BuildClosedFormModel(ClosedFormMethod method, const BenchSettings& bench, const UnitSpec& unit,
                                     const EvaluateOptions& options) {
  const Site site = unit.MakeSite();
  // Noise-free data: the static means do not depend on the static length.
  // At least four samples a turn piece.
  EvaluateOptions model_options = options;
  model_options.model_rate_hz = std::max(options.cf_model_rate_hz, 4.0 * options.turn_pieces / bench.turn_s);
  const SimulatedCampaign c = NoiseFreeCampaign(bench, unit, model_options, 1.0, site.gravity_mps2);
  const SimulatedRun& run = c.runs[0];
  const RunMeasurements m0 = ExtractMeasurements(run.log, run.segments, c.plan, "simulated");
  ClosedFormOptions co;
  co.iterations = 2;
  co.skip_stages_without_input = true;
  auto solve = [&](const RunMeasurements& m) {
    return ComposeIterations(CalibrateClosedForm(method, m, c.plan, site, co).iterations);
  };
  ClosedFormModel model;
  model.method = method;
  model.gaps = ClosedFormGaps(method, m0, c.plan, site, co);
  model.statics = static_cast<int>(m0.statics.size());
  for (const StaticMeasurement& st : m0.statics) model.static_ids.push_back(st.id);
  for (const TurnMeasurement& t : m0.turns) model.turn_ids.push_back(t.id);
  const int pieces = options.turn_pieces;
  model.pieces = pieces;
  model.turn_inputs = static_cast<int>(m0.turns.size()) * pieces * 3;
  const int columns = 6 * model.statics + model.turn_inputs;
  // One-sided differences from the unperturbed solution (half the solves of
  // central ones), with steps small against the inputs' scales (g, Earth
  // rate, a turn piece's angle) and far above rounding: against central
  // differences with steps 1e-5, 1e-9, 1e-6 the nav unit's noise and
  // instability parts moved by at most 6e-7 relative.
  const double h_acc = 2e-6, h_gyro = 1e-9, h_turn = 1e-6;
  auto perturb = [&](int col, double sign, RunMeasurements* m) -> double {
    if (col < 6 * model.statics) {
      StaticMeasurement& s = m->statics[col / 6];
      const int axis = col % 6;
      if (axis < 3) {
        s.acc_mps2[axis] += sign * h_acc;
        return h_acc;
      }
      s.gyro_radps[axis - 3] += sign * h_gyro;
      return h_gyro;
    }
    const int k = col - 6 * model.statics;
    TurnMeasurement& t = m->turns[k / (3 * pieces)];
    const int piece = (k / 3) % pieces, axis = k % 3;
    const size_t n = t.dtheta.size();
    const size_t begin = piece * n / pieces, end = (piece + 1) * n / pieces;
    for (size_t j = begin; j < end; ++j) t.dtheta[j][axis] += sign * h_turn / static_cast<double>(end - begin);
    return h_turn;
  };
  for (int k = 0; k < 2; ++k) model.jacobian[k] = Eigen::MatrixXd::Zero(kNumParams, columns);
  const std::vector<Params> base = solve(m0);
  ParallelFor(columns, options.threads, [&](int col) {
    RunMeasurements plus = m0;
    const double h = perturb(col, 1.0, &plus);
    const std::vector<Params> a = solve(plus);
    for (int k = 0; k < 2; ++k) {
      for (int i = 0; i < kNumParams; ++i) {
        model.jacobian[k](i, col) = (ParamValue(a[k], i) - ParamValue(base[k], i)) / h;
      }
    }
  });
  if (unit.gravity_sigma_mps2 > 0.0) {
    const SimulatedCampaign shifted =
        NoiseFreeCampaign(bench, unit, model_options, 1.0, site.gravity_mps2 + unit.gravity_sigma_mps2);
    const RunMeasurements ms = ExtractMeasurements(shifted.runs[0].log, shifted.runs[0].segments, c.plan, "simulated");
    const std::vector<Params> a = solve(ms), b = solve(m0);
    for (int k = 0; k < 2; ++k) {
      for (int i = 0; i < kNumParams; ++i) ParamRef(model.gravity_shift[k], i) = ParamValue(a[k], i) - ParamValue(b[k], i);
    }
  }
  return model;
}

int SimulatedTrials(const EvaluateOptions& options) {
  if (options.cf_simulated_trials > 0) return std::min(options.cf_simulated_trials, options.cf_trials);
  return std::max(options.cf_trials / 10, std::min(options.cf_trials, 10));
}

std::vector<RoughnessPart> ClosedFormRoughness(const BenchSettings& bench, const UnitSpec& unit,
                                               const std::vector<double>& roughness_deg,
                                               const EvaluateOptions& options) {
  AccuracyStudyOptions so;
  so.roughness_deg = roughness_deg;
  std::vector<int> slot;  // RoughnessPart's index of each study method
  so.methods.clear();
  for (ClosedFormMethod m : options.closed_form) {
    so.methods.push_back(StudyMethodByName(ClosedFormMethodName(m)));
    slot.push_back(m == ClosedFormMethod::kSequential ? 0 : 1);
  }
  if (so.methods.empty()) throw InputError("plan evaluate: no closed-form method for the roughness part");
  so.trials = options.cf_trials;
  so.simulated_trials = SimulatedTrials(options);
  so.seed = options.seed;
  so.threads = options.threads;
  so.plan = bench.plan;
  so.magnitudes = unit.expected;
  so.latitude_deg = unit.latitude_deg;
  so.turn_s = bench.turn_s;
  so.skip_stages_without_input = true;
  const AccuracyStudy study = RunAccuracyStudy(so, {});
  std::vector<RoughnessPart> out;
  for (const StudyRoughness& row : study.rows) {
    RoughnessPart part;
    part.roughness_deg = row.roughness_deg;
    for (size_t m = 0; m < slot.size(); ++m) {
      const int j = slot[m];
      const StudyMethodSums& s = row.methods[m];
      for (int k = 0; k < 2; ++k) {
        for (int i = 0; i < kNumParams; ++i) {
          // A bound on |error| is not its RMS (the scalar method's first
          // iteration: on the nav unit at 1.5 deg its bound on acc_bias_x
          // is 1.4 ug, the simulated error 0.025 ug): there, as where no
          // relation exists, the simulated noise-free error of the first
          // SimulatedTrials campaigns.
          const bool analytic = s.relation[k][i] == Relation::kFirstOrder;
          part.rms[j][k][i] = analytic ? std::sqrt(s.predicted2[k][i] / so.trials)
                                       : std::sqrt(s.simulated2[k][i] / std::max(1, s.simulated));
          part.source[j][k][i] = analytic ? "analytic" : "simulated";
        }
      }
    }
    out.push_back(part);
  }
  return out;
}

MethodPrediction CombineClosedForm(const ClosedFormModel& model, const RoughnessPart& roughness, int iteration,
                                   const BenchSettings& bench, const UnitSpec& unit) {
  const int k = iteration - 1;
  const int j = model.method == ClosedFormMethod::kSequential ? 0 : 1;
  const double t = bench.static_s;
  const double arw = unit.noise.arw_rad_sqrt_s(), vrw = unit.noise.vrw_mps_sqrt_s();
  // White input variances: static means rw^2 / T; a turn piece ARW^2 T_turn / pieces.
  const int columns = static_cast<int>(model.jacobian[k].cols());
  Eigen::VectorXd var_white(columns);
  for (int col = 0; col < columns; ++col) {
    if (col < 6 * model.statics) {
      var_white[col] = std::pow(col % 6 < 3 ? vrw : arw, 2) / t;
    } else {
      var_white[col] = arw * arw * bench.turn_s / model.pieces;
    }
  }
  // The bias instability: J cov J^T over the bench's timeline.
  Eigen::VectorXd var_instability = Eigen::VectorXd::Zero(kNumParams);
  if (unit.bias_instability_acc_mps2 > 0.0 || unit.bias_instability_gyro_radps > 0.0) {
    const SimulatedCampaign timeline = Timeline(bench, unit);
    std::vector<BiasSummary> in;
    for (int col = 0; col < columns; ++col) {
      if (col < 6 * model.statics) {
        const Segment& seg = SegmentOf(timeline, model.static_ids[col / 6]);
        in.push_back({col % 6 < 3 ? 0 : 1, col % 3, seg.t_start, seg.t_end});
      } else {
        const int j = col - 6 * model.statics;
        const Segment& seg = SegmentOf(timeline, model.turn_ids[j / (3 * model.pieces)]);
        const double piece_s = (seg.t_end - seg.t_start) / model.pieces;
        const double t0 = seg.t_start + ((j / 3) % model.pieces) * piece_s;
        in.push_back({1, j % 3, t0, t0 + piece_s, piece_s});  // a piece's gyro angle: its bias times its duration
      }
    }
    const SimulatedRun& run = timeline.runs[0];
    const Eigen::MatrixXd cov = BiasSummaryCovariance(in, unit.BiasInstability(), run.t_first_s, run.t_last_s);
    var_instability = (model.jacobian[k] * cov * model.jacobian[k].transpose()).diagonal();
  }
  MethodPrediction out;
  out.method = ClosedFormMethodName(model.method);
  out.iteration = iteration;
  for (int i = 0; i < kNumParams; ++i) {
    ParamPrediction& p = out.params[i];
    const Eigen::ArrayXd row2 = model.jacobian[k].row(i).array().square().transpose();
    p.noise = std::sqrt((row2 * var_white.array()).sum());
    p.instability = std::sqrt(std::max(0.0, var_instability[i]));
    p.roughness = roughness.rms[j][k][i];
    p.roughness_source = roughness.source[j][k][i];
    p.gravity = std::abs(ParamValue(model.gravity_shift[k], i));
    p.sigma = Hypot4(p.noise, p.instability, p.roughness, p.gravity);
    if (!model.gaps[i].empty()) {
      p.sigma = kNaN;
      p.observable = false;
      p.reason = NeedsReason(model.gaps[i]);
    }
  }
  FlagAboveExpected(unit, &out.params);
  return out;
}

ClosedFormParts BuildClosedFormParts(const BenchSettings& bench, const UnitSpec& unit, const EvaluateOptions& options,
                                     const Progress& progress) {
  auto say = [&](const std::string& s) {
    if (progress) progress(s);
  };
  ClosedFormParts parts;
  say("closed form: roughness part by the analytic relations on " + std::to_string(options.cf_trials) +
      " table draws, simulated on " + std::to_string(SimulatedTrials(options)) + " where they are not first order");
  parts.roughness = ClosedFormRoughness(bench, unit, {bench.roughness_deg}, options)[0];
  for (ClosedFormMethod method : options.closed_form) {
    say(std::string("closed form: noise propagation through the ") + ClosedFormMethodName(method) + " method");
    parts.models.push_back(BuildClosedFormModel(method, bench, unit, options));
  }
  return parts;
}

RunReport SoakCrb(const BenchSettings& bench, const UnitSpec& unit, const EvaluateOptions& options) {
  const Site site = unit.MakeSite();
  const SimulatedCampaign c = NoiseFreeCampaign(bench, unit, options, 1.0, site.gravity_mps2);
  RunMeasurements m = MeasurementsOf(c);
  OnTimeline(Timeline(bench, unit), &m);  // the bench's static durations (PredictJoint's)
  RunReport crb = MakeJointRunReport("plan", JointAtTruth(c, m, site, unit, bench));
  for (ParamEstimate& e : crb.parameters) e.value = 0.0;
  return crb;
}

PlanEvaluation EvaluatePlan(const BenchSettings& bench, const UnitSpec& unit, const EvaluateOptions& options,
                            const Progress& progress) {
  PlanEvaluation ev;
  ev.bench = bench;
  if (options.joint) {
    if (progress) progress("joint: Cramer-Rao bound of the joint problem");
    ev.methods.push_back(PredictJoint(bench, unit, options));
  }
  if (!options.closed_form.empty()) {
    const ClosedFormParts parts = BuildClosedFormParts(bench, unit, options, progress);
    for (const ClosedFormModel& model : parts.models) {
      for (int it = 1; it <= 2; ++it) ev.methods.push_back(CombineClosedForm(model, parts.roughness, it, bench, unit));
    }
  }
  return ev;
}

std::string FormatPlanEvaluation(const PlanEvaluation& ev, const UnitSpec& unit) {
  std::string out;
  char buf[512];
  std::snprintf(buf, sizeof(buf),
                "Predicted 1-sigma per parameter (%zu statics, %zu turns; table %.3g deg per axis; statics %.4g s, "
                "turns %.4g s)\nARW %.4g deg/sqrt(h), VRW %.4g m/s/sqrt(h); each cell: sigma and its main source "
                "(n noise, i bias instability, r table roughness, g knowledge of g)\n\n",
                ev.bench.plan.StaticIndices().size(), ev.bench.plan.RotationIndices().size(), ev.bench.roughness_deg,
                ev.bench.static_s, ev.bench.turn_s, unit.noise.arw_deg_sqrt_h, unit.noise.vrw_mps_sqrt_h);
  out += buf;
  std::snprintf(buf, sizeof(buf), "%-18s %-7s", "parameter", "unit");
  out += buf;
  for (const MethodPrediction& m : ev.methods) {
    std::snprintf(buf, sizeof(buf), " %15s", m.label().c_str());
    out += buf;
  }
  out += "\n";
  std::vector<std::string> notes;
  // One row: a parameter's cell per method (`of` its prediction there, or
  // null: not predicted, "-").
  auto row = [&](const char* name, const NaturalUnit& u,
                 const std::function<const ParamPrediction*(const MethodPrediction&)>& of) {
    std::snprintf(buf, sizeof(buf), "%-18s %-7s", name, u.name);
    out += buf;
    for (const MethodPrediction& m : ev.methods) {
      const ParamPrediction* p = of(m);
      std::string cell;
      if (p == nullptr || !std::isfinite(p->sigma)) {
        cell = "-";
      } else {
        const double parts[4] = {p->noise, p->instability, p->roughness, p->gravity};
        const char* names = "nirg";
        const int main = static_cast<int>(std::max_element(parts, parts + 4) - parts);
        std::snprintf(buf, sizeof(buf), "%.4g %c%s", p->sigma * u.per_si, names[main], p->observable ? " " : "*");
        cell = buf;
      }
      std::snprintf(buf, sizeof(buf), " %15s", cell.c_str());
      out += buf;
      if (p != nullptr && !p->observable) notes.push_back(m.label() + ": " + name + " not observable: " + p->reason);
    }
    out += "\n";
  };
  for (int i = 0; i < kNumParams; ++i) {
    const ParamInfo& info = ParamTable()[i];
    row(info.name, NaturalUnitOf(info), [&](const MethodPrediction& m) { return &m.params[i]; });
  }
  bool extended = false;
  for (const MethodPrediction& m : ev.methods) extended = extended || m.has_extended;
  if (extended) {
    out += "extended terms (white noise only; lever arms relative to accelerometer x'):\n";
    for (int i = 0; i < kNumExtParams; ++i) {
      const ExtParamInfo& info = ExtendedParamTable()[i];
      row(info.name, NaturalUnitOf(info.group),
          [&](const MethodPrediction& m) { return m.has_extended ? &m.extended[i] : nullptr; });
    }
  }
  if (!notes.empty()) {
    out += "\n* not observable (\"-\": the method cannot estimate it):\n";
    for (const std::string& n : notes) out += "  " + n + "\n";
  }
  return out;
}

std::string PlanEvaluationJson(const PlanEvaluation& ev) {
  nlohmann::json j;
  j["bench"] = {{"statics", ev.bench.plan.StaticIndices().size()},
                {"turns", ev.bench.plan.RotationIndices().size()},
                {"roughness_deg", ev.bench.roughness_deg},
                {"static_s", ev.bench.static_s},
                {"turn_s", ev.bench.turn_s}};
  j["methods"] = nlohmann::json::array();
  // One prediction; the extended terms' have the white-noise part only.
  auto prediction = [](const ParamPrediction& p, bool parts) {
    nlohmann::json e;
    e["sigma"] = std::isfinite(p.sigma) ? nlohmann::json(p.sigma) : nlohmann::json(nullptr);
    e["noise"] = p.noise;
    if (parts) {
      e["instability"] = p.instability;
      e["roughness"] = p.roughness;
      e["gravity"] = p.gravity;
      if (!p.roughness_source.empty()) e["roughness_source"] = p.roughness_source;
    }
    e["observable"] = p.observable;
    if (!p.observable) e["reason"] = p.reason;
    return e;
  };
  for (const MethodPrediction& m : ev.methods) {
    nlohmann::json params;
    for (int i = 0; i < kNumParams; ++i) params[ParamTable()[i].name] = prediction(m.params[i], true);
    if (m.has_extended) {
      for (int i = 0; i < kNumExtParams; ++i) params[ExtendedParamTable()[i].name] = prediction(m.extended[i], false);
    }
    j["methods"].push_back({{"method", m.method}, {"iteration", m.iteration}, {"parameters", params}});
  }
  return j.dump(2) + "\n";
}

}  // namespace simucal
