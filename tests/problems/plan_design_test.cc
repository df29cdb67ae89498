// Designing a campaign: plan evaluate (joint CRB, closed-form prediction),
// plan require, plan make, unit.yaml / target.yaml, the CLI.
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "problems/joint_calibration.h"
#include "problems/joint_problem.h"
#include "problems/joint_study.h"
#include "problems/plan_evaluate.h"
#include "problems/plan_require.h"
#include "src/base/error.h"
#include "src/data/measurements.h"
#include "src/plan/plan_make.h"
#include "src/sim/simulator.h"
#include "src/data/unit_spec.h"
#include "tests/cli_helpers.h"

namespace simucal {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

int Index(const std::string& name) {
  for (int i = 0; i < kNumParams; ++i) {
    if (name == ParamTable()[i].name) return i;
  }
  return -1;
}

// The nav preset as a unit spec, white noise only, g known exactly.
UnitSpec NavUnit() {
  UnitSpec u;
  const GradePreset p = Preset("nav");
  u.noise = p.noise;
  u.expected = p.magnitudes;
  return u;
}

EvaluateOptions Fast() {
  EvaluateOptions o;
  o.cf_trials = 4;
  return o;
}

TEST(PlanEvaluate, JointCrbMatchesSeededMonteCarlo) {
  const UnitSpec unit = NavUnit();
  BenchSettings bench;
  bench.static_s = 20.0;
  bench.turn_s = 10.0;
  const MethodPrediction crb = PredictJoint(bench, unit, Fast());
  JointStudyOptions o;
  o.trials = 40;
  o.closed_form_iterations = 1;
  o.seed = 2024;
  o.simulator.plan = bench.plan;
  o.simulator.static_s = bench.static_s;
  o.simulator.turn_s = bench.turn_s;
  o.simulator.rate_hz = 20.0;
  o.simulator.noise = unit.noise;
  o.simulator.roughness_deg = bench.roughness_deg;
  const std::vector<JointTrial> trials = RunJointStudy(o, {});
  const int n = static_cast<int>(trials.size());
  // The RMS of N normal errors over their sigma has a relative 1-sigma of
  // 1/sqrt(2N): each parameter within 3 of those (0.34 for N = 40), and the
  // mean ratio over the 21 (correlated) parameters within 0.15.
  const double band = 3.0 / std::sqrt(2.0 * n);
  double mean_ratio = 0.0;
  for (int i = 0; i < kNumParams; ++i) {
    double s = 0.0;
    for (const JointTrial& t : trials) s += std::pow(ParamValue(t.joint, i) - ParamValue(t.truth, i), 2);
    const double ratio = std::sqrt(s / n) / crb.params[i].sigma;
    EXPECT_NEAR(ratio, 1.0, band) << ParamTable()[i].name;
    mean_ratio += ratio / kNumParams;
  }
  EXPECT_NEAR(mean_ratio, 1.0, 0.15);
}

TEST(PlanEvaluate, WithoutPairsSequentialCannotEstimateAccAnglesJointKeepsThem) {
  const UnitSpec unit = NavUnit();
  BenchSettings paper, no_pairs;
  no_pairs.plan = StandardPlan(StandardPlanVariant("no-pairs"));
  const PlanEvaluation a = EvaluatePlan(paper, unit, Fast());
  const PlanEvaluation b = EvaluatePlan(no_pairs, unit, Fast());
  for (const char* name : {"acc_misalign_yx", "acc_misalign_zx", "acc_misalign_zy"}) {
    const int i = Index(name);
    const ParamPrediction& seq = b.Find("sequential", 2)->params[i];
    EXPECT_FALSE(std::isfinite(seq.sigma)) << name;
    EXPECT_FALSE(seq.observable);
    EXPECT_THAT(seq.reason, HasSubstr("stage 2 needs the symmetric-pair static"));
    const double joint_a = a.Find("joint", 0)->params[i].sigma, joint_b = b.Find("joint", 0)->params[i].sigma;
    EXPECT_TRUE(b.Find("joint", 0)->params[i].observable) << name;
    // The joint keeps them through the series; fewer statics, larger sigma
    // (1.2-1.4x on the nav unit), but far below 30 arcsec.
    EXPECT_GT(joint_b, joint_a) << name;
    EXPECT_LT(joint_b, 2.0 * joint_a) << name;
    std::printf("%s: joint sigma grows %.2fx without the pairs\n", name, joint_b / joint_a);
  }
}

TEST(GaussMarkov, MeanCovarianceMatchesTheDoubleIntegral) {
  const double sigma = 2.0, tau = 30.0;
  // Overlapping, nested, touching and distant intervals against a midpoint
  // double sum of sigma^2 exp(-|t - s| / tau) over both, divided by T1 T2.
  const double cases[][4] = {{0, 10, 0, 10}, {0, 10, 5, 40}, {0, 60, 20, 30}, {0, 10, 10, 20}, {0, 20, 200, 260}};
  for (const auto& c : cases) {
    const int n = 2000;
    const double d1 = (c[1] - c[0]) / n, d2 = (c[3] - c[2]) / n;
    double sum = 0.0;
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) sum += std::exp(-std::abs(c[0] + (i + 0.5) * d1 - c[2] - (j + 0.5) * d2) / tau);
    }
    const double numeric = sigma * sigma * sum / (n * n);
    EXPECT_NEAR(GaussMarkovMeanCovariance(sigma, tau, c[0], c[1], c[2], c[3]), numeric, 1e-4 * numeric)
        << c[0] << " " << c[1] << " " << c[2] << " " << c[3];
  }
  // The variance of one mean: 2 s^2 r (1 - r (1 - exp(-1 / r))), r = tau / T.
  const double t = 60.0, r = tau / t;
  EXPECT_NEAR(2.0 * sigma * sigma * r * (1.0 - r * (1.0 - std::exp(-1.0 / r))),
              GaussMarkovMeanCovariance(sigma, tau, 0.0, t, 0.0, t), 1e-12);
}

// The joint instability part is the sandwich H cov H^T over the campaign's
// timeline; two limits check it without a Monte Carlo.
// * A bias nearly constant over the run (tau = 1e9 s): the truth holds the
//   in-run mean, so the error is only the bias's wander over the ~1000 s run,
//   sigma sqrt(2 L / tau) ~ 1.4e-3 sigma (an independent-per-static model
//   would give ~sigma / sqrt(21), hundreds of times more).
// * A bias far shorter than every static (tau = 0.01 s) is white noise of
//   density sigma sqrt(2 tau); chosen equal to the unit's white noise, the
//   sandwich is the accelerometers' part of the CRB. The accelerometer scale
//   factors come from the statics' accelerometers alone: equal within 1 %.
//   Elsewhere it can only be smaller (the gyros', the attitude priors' part
//   is not in it; the truth's run mean absorbs part of the bias error).
TEST(PlanEvaluate, JointInstabilityLimitsConstantBiasAndWhiteNoise) {
  UnitSpec unit = NavUnit();
  BenchSettings bench;
  bench.static_s = 20.0;
  bench.turn_s = 10.0;
  EvaluateOptions o = Fast();
  o.model_rate_hz = 10.0;
  unit.bias_instability_acc_mps2 = 1e-5;
  unit.bias_instability_gyro_radps = 1e-8;
  unit.bias_tau_s = 1e9;
  const MethodPrediction constant = PredictJoint(bench, unit, o);
  for (int i = 0; i < kNumParams; ++i) {
    EXPECT_LT(constant.params[i].instability, 1e-2 * constant.params[i].noise) << ParamTable()[i].name;
  }
  unit.bias_tau_s = 0.01;
  unit.bias_instability_acc_mps2 = unit.noise.vrw_mps_sqrt_s() / std::sqrt(2.0 * unit.bias_tau_s);
  unit.bias_instability_gyro_radps = 0.0;  // the scale factors' check needs only the accelerometers
  const MethodPrediction white = PredictJoint(bench, unit, o);
  for (int i = 0; i < kNumParams; ++i) {
    const ParamPrediction& p = white.params[i];
    const std::string name = ParamTable()[i].name;
    EXPECT_LE(p.instability, p.noise * 1.01) << name;
    if (name.rfind("acc_scale", 0) == 0) {
      EXPECT_NEAR(p.instability / p.noise, 1.0, 0.01) << name;
    }
  }
}

// JointResult::response, the sandwich's H, is the first-order change of the
// solution: against re-solving with one summary moved by a step (a static's
// accelerometer and gyro mean, a constant rate over a turn), the largest
// difference within 1e-3 of the column's largest entry. It is the
// Gauss-Newton response, without the curvature of the residuals left at
// the solution (the attitude priors: the realised set-ups are a prior
// sigma from the programmed ones): 2e-7, 3e-5 and 3e-4 of it here, the same
// with steps ten times smaller (not the solves' convergence).
TEST(PlanEvaluate, JointResponseIsTheChangeOfTheSolution) {
  const UnitSpec unit = NavUnit();
  SimulatorOptions so;
  so.rate_hz = 10.0;
  so.static_s = 20.0;
  so.turn_s = 10.0;
  so.noise = NoiseSpec{};
  const SimulatedCampaign c = Simulate(so);
  const SimulatedRun& run = c.runs[0];
  const RunMeasurements m0 = ExtractMeasurements(run.log, run.segments, c.plan, "test");
  BenchSettings bench;
  bench.roughness_deg = so.roughness_deg;
  auto solve = [&](const RunMeasurements& m, bool response) {
    return JointAtTruth(c, m, c.site, unit, bench, /*covariance=*/response, response);
  };
  const JointResult base = solve(m0, true);
  const int n_statics = static_cast<int>(m0.statics.size());
  ASSERT_EQ(base.response.cols(), 6 * n_statics + 3 * static_cast<int>(m0.turns.size()));
  struct Column {
    int static_index, turn_index, component;  // component: 0-2 acc, 3-5 gyro (statics); 0-2 gyro (turns)
    double step;
  };
  for (const Column& col : {Column{3, -1, 1, 1e-5}, Column{5, -1, 3, 1e-7}, Column{-1, 2, 2, 1e-7}}) {
    RunMeasurements m = m0;
    int column;
    if (col.static_index >= 0) {
      StaticMeasurement& s = m.statics[col.static_index];
      (col.component < 3 ? s.acc_mps2 : s.gyro_radps)[col.component % 3] += col.step;
      column = 6 * col.static_index + col.component;
    } else {
      TurnMeasurement& t = m.turns[col.turn_index];
      for (size_t j = 0; j < t.dtheta.size(); ++j) t.dtheta[j][col.component] += col.step * t.dt_s[j];
      column = 6 * n_statics + 3 * col.turn_index + col.component;
    }
    const JointResult moved = solve(m, false);
    const Eigen::VectorXd predicted = base.response.col(column);
    double worst = 0.0;
    for (int i = 0; i < kNumParams; ++i) {
      const double solved = (ParamValue(moved.params, i) - ParamValue(base.params, i)) / col.step;
      worst = std::max(worst, std::abs(solved - predicted[i]));
    }
    EXPECT_LT(worst, 1e-3 * predicted.cwiseAbs().maxCoeff()) << "column " << column;
  }
}

// PredictJoint solves a campaign with short statics given the bench's
// durations, and takes the knowledge of g from the solution's response:
// the same as solving the campaign simulated at the bench (sigmas within
// 1e-6) and a unit sensing g + sigma_g calibrated with g (its acc scale
// factors move by sigma_g / g = 1.02e-6; the response gives that within
// 1e-4 of it, the second order being (sigma_g / g)^2).
TEST(PlanEvaluate, JointPredictionIsTheSolveOfTheCampaignAtTheBench) {
  UnitSpec unit = NavUnit();
  unit.gravity_sigma_mps2 = 1e-5;  // 1 mGal
  unit.rate_hz = 10.0;
  BenchSettings bench;
  bench.static_s = 40.0;
  bench.turn_s = 10.0;
  EvaluateOptions o = Fast();
  o.model_rate_hz = 10.0;
  const MethodPrediction p = PredictJoint(bench, unit, o);
  const Site site = unit.MakeSite();
  auto solve = [&](double g_true, bool covariance) {
    SimulatorOptions so = SimulatorOptionsFor(bench, unit);
    so.noise = NoiseSpec{};
    so.seed = o.seed;
    so.gravity_mps2 = g_true;
    const SimulatedCampaign c = Simulate(so);
    const RunMeasurements m = ExtractMeasurements(c.runs[0].log, c.runs[0].segments, c.plan, "test");
    return JointAtTruth(c, m, site, unit, bench, covariance);
  };
  const JointResult at_g = solve(site.gravity_mps2, true);
  const JointResult shifted = solve(site.gravity_mps2 + unit.gravity_sigma_mps2, false);
  for (int i = 0; i < kNumParams; ++i) {
    const std::string name = ParamTable()[i].name;
    EXPECT_NEAR(p.params[i].noise, at_g.sigma[i], 1e-6 * at_g.sigma[i]) << name;
    const double change = std::abs(ParamValue(shifted.params, i) - ParamValue(at_g.params, i));
    if (name.rfind("acc_scale", 0) == 0) {
      EXPECT_NEAR(change, unit.gravity_sigma_mps2 / site.gravity_mps2, 1e-8) << name;
      EXPECT_NEAR(p.params[i].gravity, change, 1e-4 * change) << name;
    } else {
      EXPECT_LT(p.params[i].gravity, 1e-4 * p.params[i].noise) << name;
    }
  }
}

// plan evaluate --model extended (issue 16): the extended terms' predicted
// sigmas are those of the joint fit (calibrate --model extended) of a noisy
// campaign simulated at the bench: the covariance at the estimate instead
// of at the truth differs by the curvature times the estimate's error, well
// below 1 % for a nav unit (measured: the covariance at the truth of the
// noisy measurements is the fit's to 4 digits); the 21 predicted beside
// them likewise.
TEST(PlanEvaluate, ExtendedSigmasAreTheJointFitsCovarianceOnACampaignOfThePlan) {
  UnitSpec unit = NavUnit();
  unit.rate_hz = 20.0;
  BenchSettings bench;
  bench.static_s = 20.0;
  bench.turn_s = 10.0;
  EvaluateOptions o = Fast();
  o.closed_form.clear();
  o.extended = true;
  const MethodPrediction p = PredictJoint(bench, unit, o);
  ASSERT_TRUE(p.has_extended);
  SimulatorOptions so = SimulatorOptionsFor(bench, unit);
  // The prediction's seed: the same unit and the same set-ups drawn from
  // the table's roughness (the information depends on the realised
  // attitudes: at 1.5 deg another draw moves k2's sigma by 3-4 %).
  so.seed = o.seed;
  const SimulatedCampaign c = Simulate(so);
  const RunMeasurements m = ExtractMeasurements(c.runs[0].log, c.runs[0].segments, c.plan, "test");
  CampaignConfig config = c.config;
  config.noise = unit.noise;  // the prediction's whitening
  config.turntable_accuracy_deg = bench.roughness_deg;
  JointOptions jo;
  jo.model = ModelChoice::kExtended;
  const JointRun fit = CalibrateJoint(m, &c.plan, config, c.site, jo);
  ASSERT_TRUE(fit.result.extended_active);
  int compared = 0;
  for (int i = 0; i < kNumExtParams; ++i) {
    const char* name = ExtendedParamTable()[i].name;
    EXPECT_EQ(p.extended[i].observable, fit.result.extended_observable[i]) << name;
    if (!fit.result.extended_observable[i]) continue;
    EXPECT_NEAR(p.extended[i].sigma / fit.result.extended_sigma[i], 1.0, 0.01) << name;
    ++compared;
  }
  EXPECT_EQ(compared, kNumExtParams - 3);  // all but the gauge's lever arm of accelerometer x'
  for (int i = 0; i < kNumParams; ++i) {
    EXPECT_NEAR(p.params[i].noise / fit.result.sigma[i], 1.0, 0.01) << ParamTable()[i].name;
  }
}

// plan make --variant extended: the paper's plan with the mirrored pairs
// and two turns about east per series. Added measurements (each new static
// with its own attitude, tied by the table prior) only add information, so
// no extended term's CRB grows; the second-order scale, which needs
// attitudes between up and horizontal tied by turns, at least halves
// (nav: 7.5, 4.8, 3.8 ug/g^2 to 1.9), and every term but the gauge's is
// observed.
TEST(PlanEvaluate, ExtendedVariantObservesEveryExtendedTermBetter) {
  const UnitSpec unit = NavUnit();
  BenchSettings paper, extended;
  extended.plan = StandardPlan(StandardPlanVariant("extended"));
  EvaluateOptions o = Fast();
  o.closed_form.clear();
  o.extended = true;
  const MethodPrediction a = PredictJoint(paper, unit, o), b = PredictJoint(extended, unit, o);
  for (int i = 0; i < kNumExtParams; ++i) {
    const ExtParamInfo& info = ExtendedParamTable()[i];
    if (info.group == ExtGroup::kAccLever && i < ExtGroupOffset(ExtGroup::kAccLever) + 3) {
      EXPECT_FALSE(b.extended[i].observable) << info.name;  // the gauge
      continue;
    }
    ASSERT_TRUE(b.extended[i].observable) << info.name << ": " << b.extended[i].reason;
    ASSERT_TRUE(a.extended[i].observable) << info.name << ": " << a.extended[i].reason;
    EXPECT_LE(b.extended[i].sigma, a.extended[i].sigma * (1.0 + 1e-6)) << info.name;
    if (info.group == ExtGroup::kAccK2) EXPECT_LT(b.extended[i].sigma, 0.55 * a.extended[i].sigma) << info.name;
    std::printf("%-16s sigma %.3g -> %.3g\n", info.name, a.extended[i].sigma, b.extended[i].sigma);
  }
}

TEST(PlanEvaluate, WithoutSeries1GyroScaleXAndMisalignXyGrowTenfoldAndAreNamed) {
  const UnitSpec unit = NavUnit();
  BenchSettings paper, no_s1;
  no_s1.plan = StandardPlan(StandardPlanVariant("no-series1"));
  EvaluateOptions o = Fast();
  o.closed_form.clear();
  const MethodPrediction a = PredictJoint(paper, unit, o), b = PredictJoint(no_s1, unit, o);
  for (const char* name : {"gyro_scale_x", "gyro_misalign_xy"}) {
    const int i = Index(name);
    const double factor = b.params[i].sigma / a.params[i].sigma;
    EXPECT_GE(factor, 10.0) << name;
    EXPECT_FALSE(b.params[i].observable) << name;
    EXPECT_THAT(b.params[i].reason, HasSubstr("needs turns of the rotation series"));
    std::printf("%s: joint sigma grows %.1fx without series 1\n", name, factor);
  }
  // No other gyro parameter depends on series 1 alone: none grows tenfold.
  for (int i = 0; i < kNumParams; ++i) {
    const std::string name = ParamTable()[i].name;
    if (name == "gyro_scale_x" || name == "gyro_misalign_xy") continue;
    EXPECT_LT(b.params[i].sigma / a.params[i].sigma, 10.0) << name;
  }
}

// plan require predicts one closed-form method at a time: its table part
// must be the one plan evaluate, predicting both, prints.
TEST(PlanEvaluate, ClosedFormTablePartOfOneMethodIsThatOfBoth) {
  const UnitSpec unit = NavUnit();
  const BenchSettings bench;
  EvaluateOptions both = Fast();
  const RoughnessPart b = ClosedFormRoughness(bench, unit, {bench.roughness_deg}, both)[0];
  for (ClosedFormMethod m : {ClosedFormMethod::kSequential, ClosedFormMethod::kScalar}) {
    EvaluateOptions one = both;
    one.closed_form = {m};
    const RoughnessPart a = ClosedFormRoughness(bench, unit, {bench.roughness_deg}, one)[0];
    const int j = m == ClosedFormMethod::kSequential ? 0 : 1;
    for (int k = 0; k < 2; ++k) {
      for (int i = 0; i < kNumParams; ++i) {
        EXPECT_EQ(a.rms[j][k][i], b.rms[j][k][i]) << ClosedFormMethodName(m) << " " << ParamTable()[i].name;
        EXPECT_EQ(a.source[j][k][i], b.source[j][k][i]);
        EXPECT_GT(b.rms[j][k][i], 0.0);
      }
    }
  }
}

// The answer is the shortest: plan evaluate (EvaluatePlan, the full
// forward computation, not the search's parts) meets the targets at the
// answered statics and misses them at 5 % shorter, and the ratios are
// those the answer prints.
void ExpectTheShortestThatMeets(const MethodRequirement& r, const UnitSpec& unit, const TargetSpec& target,
                                const RequireOptions& o);

TEST(PlanRequire, AnswerIsTheShortestThatMeetsTheTargetsWhenEvaluated) {
  const UnitSpec unit = NavUnit();
  TargetSpec target;
  target.methods = {"joint", "sequential"};
  target.sigma[Index("acc_bias_x")] = 5e-6 * 9.80665;   // 5 ug
  target.sigma[Index("gyro_scale_x")] = 5e-6;           // 5 ppm
  target.sigma[Index("acc_misalign_yx")] = 2.0 * 4.8481368e-6;  // 2 arcsec
  RequireOptions o;
  o.evaluate = Fast();
  o.grid_cf_trials = 4;
  o.roughness_grid_deg = {0.25, 0.5, 1.0, 2.0};
  o.max_static_s = 300.0;  // the targets need about a minute; keeps the search short
  o.max_turn_s = 60.0;
  o.evaluate.model_rate_hz = 10.0;
  const std::vector<MethodRequirement> reqs = RequireBench(DefaultPlan(), unit, target, 20.0, o);
  ASSERT_EQ(reqs.size(), 2u);
  for (const MethodRequirement& r : reqs) ExpectTheShortestThatMeets(r, unit, target, o);
}

// A search over a short roughness grid at the fast evaluation's draws.
RequireOptions QuickRequire(const std::vector<double>& roughness_grid_deg) {
  RequireOptions o;
  o.evaluate = Fast();
  o.evaluate.model_rate_hz = 10.0;
  o.roughness_grid_deg = roughness_grid_deg;
  return o;
}

// g known to 1 mGal is 1 ppm of every accelerometer scale factor: a 1.2 ppm
// target leaves the statics less than half of its variance, which the
// roughness step once read as "cannot meet" though long statics meet it
// (plan evaluate at 600 s: 1.19 ppm); below 1 ppm nothing meets it.
TEST(PlanRequire, ATargetMostlyTakenByGIsMetByLongStatics) {
  UnitSpec unit = NavUnit();
  unit.gravity_sigma_mps2 = 1e-5;  // 1 mGal
  TargetSpec target;
  target.methods = {"joint"};
  target.sigma[Index("acc_scale_x")] = 1.2e-6;
  const RequireOptions o = QuickRequire({0.5, 1.0, 2.0});
  const std::vector<MethodRequirement> reqs = RequireBench(DefaultPlan(), unit, target, 20.0, o);
  ASSERT_EQ(reqs.size(), 1u);
  ExpectTheShortestThatMeets(reqs[0], unit, target, o);
  target.sigma[Index("acc_scale_x")] = 0.95e-6;
  const MethodRequirement none = RequireBench(DefaultPlan(), unit, target, 20.0, o)[0];
  EXPECT_FALSE(none.feasible);
  EXPECT_THAT(none.why_not, HasSubstr("knowledge of local g"));
}

// A plan of statics only observes a gyro scale factor through Earth rate
// alone: no statics meet a 10 ppm target, and the answer says the plan
// lacks turns rather than blaming the noise.
TEST(PlanRequire, AGyroScaleTargetWithoutTurnsNamesTheMissingTurns) {
  Plan statics;
  for (const Step& s : DefaultPlan().steps) {
    if (s.is_static() && s.id[0] == 'A') statics.steps.push_back(s);
  }
  ASSERT_EQ(statics.steps.size(), 9u);
  TargetSpec target;
  target.methods = {"joint"};
  target.sigma[Index("gyro_scale_x")] = 10e-6;
  const RequireOptions o = QuickRequire({0.5, 1.0});
  const MethodRequirement r = RequireBench(statics, NavUnit(), target, 20.0, o)[0];
  EXPECT_FALSE(r.feasible);
  EXPECT_THAT(r.why_not, HasSubstr("the plan does not observe it"));
  EXPECT_THAT(r.why_not, HasSubstr("needs turns"));
}

void ExpectTheShortestThatMeets(const MethodRequirement& r, const UnitSpec& unit, const TargetSpec& target,
                                const RequireOptions& o) {
  {
    ASSERT_TRUE(r.feasible) << r.method << ": " << r.why_not;
    EXPECT_EQ(r.turn_s, 20.0);
    // make -> evaluate: the answer's own plan at the answer's bench.
    BenchSettings bench;
    bench.plan = StandardPlan(StandardPlanVariant("paper"));
    bench.roughness_deg = r.roughness_deg;
    bench.static_s = r.static_s;
    bench.turn_s = r.turn_s;
    // Only the answer's method: the others are not what is checked.
    EvaluateOptions eo = o.evaluate;
    eo.joint = r.method == "joint";
    if (eo.joint) eo.closed_form.clear();
    else eo.closed_form = {ClosedFormMethod::kSequential};
    const TargetCheck c = CheckTargets(*EvaluatePlan(bench, unit, eo).Find(r.method, r.iteration), target);
    EXPECT_LE(c.ratio, 1.0) << r.method << " " << ParamTable()[c.param].name;
    EXPECT_DOUBLE_EQ(c.ratio, r.check_ratio) << r.method;
    EXPECT_LE(r.shorter_static_s, 0.95 * r.static_s);
    bench.static_s = r.shorter_static_s;
    const TargetCheck shorter = CheckTargets(*EvaluatePlan(bench, unit, eo).Find(r.method, r.iteration), target);
    EXPECT_GT(shorter.ratio, 1.0) << r.method << " " << ParamTable()[shorter.param].name;
    EXPECT_DOUBLE_EQ(shorter.ratio, r.shorter_ratio) << r.method;
    EXPECT_FALSE(r.static_binding.empty());
    EXPECT_LE(r.turn_min_s, r.turn_s);
    EXPECT_GE(r.turn_max_s, r.turn_s);
  }
}

fs::path Write(const std::string& name, const std::string& text) {
  const fs::path p = fs::temp_directory_path() / ("simucal_plan_test_" + std::to_string(getpid()) + "_" + name);
  std::ofstream(p) << text;
  return p;
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(UnitYaml, ReadsAndRejectsWithFileAndLine) {
  const std::string good =
      "noise:\n  arw_deg_sqrt_h: 0.005\n  vrw_mps_sqrt_h: 0.01\nexpected:\n  acc_bias_mps2: 1e-3\n  acc_scale: 3e-4\n"
      "  acc_misalign_rad: 1.5e-4\n  gyro_bias_radps: 1.5e-6\n  gyro_scale: 1e-4\n  gyro_misalign_rad: 7e-5\n"
      "gravity_sigma_mgal: 2\n";
  const UnitSpec u = ReadUnitYaml(Write("good.yaml", good).string());
  EXPECT_DOUBLE_EQ(u.noise.arw_deg_sqrt_h, 0.005);
  EXPECT_DOUBLE_EQ(u.gravity_sigma_mps2, 2e-5);
  const fs::path bad = Write("bad.yaml", "noise:\n  arw_deg_sqrt_h: -1\n  vrw_mps_sqrt_h: 0.01\n");
  EXPECT_THAT(ErrorOf([&] { ReadUnitYaml(bad.string()); }), HasSubstr(bad.string() + ":2: noise.arw_deg_sqrt_h"));
  const fs::path typo = Write("typo.yaml", good + "nosie: 1\n");
  EXPECT_THAT(ErrorOf([&] { ReadUnitYaml(typo.string()); }), HasSubstr(":12: unknown key 'nosie'"));
}

TEST(TargetYaml, GroupsParametersUnitsAndErrors) {
  const TargetSpec t = ReadTargetYaml(
      Write("t.yaml", "sigma:\n  gyro_scale_ppm: 10\n  gyro_scale_x_ppm: 5\n  acc_bias_ug: 20\n").string());
  EXPECT_DOUBLE_EQ(*t.sigma[Index("gyro_scale_x")], 5e-6);  // the parameter's key wins over its group's
  EXPECT_DOUBLE_EQ(*t.sigma[Index("gyro_scale_y")], 10e-6);
  EXPECT_FALSE(t.sigma[Index("gyro_bias_x")].has_value());
  const fs::path unit = Write("u.yaml", "sigma:\n  acc_bias_x_arcsec: 3\n");
  EXPECT_THAT(ErrorOf([&] { ReadTargetYaml(unit.string()); }), HasSubstr(unit.string() + ":2: sigma.acc_bias_x_arcsec: the unit"));
  const fs::path method = Write("m.yaml", "sigma:\n  acc_bias_ug: 3\nmethods: [joint, magic]\n");
  EXPECT_THAT(ErrorOf([&] { ReadTargetYaml(method.string()); }), HasSubstr(":3: methods: unknown method 'magic'"));
}

using testing_cli::Result;
using testing_cli::RunSimucal;

TEST(PlanCli, MakeEvaluateAndErrors) {
  const fs::path plan = Write("plan.yaml", "");
  fs::remove(plan);
  const Result make = RunSimucal("plan make --variant no-series1 --out " + plan.string());
  ASSERT_EQ(make.code, 0) << make.out;
  EXPECT_THAT(make.out, HasSubstr("17 statics, 6 turns"));
  const std::string unit = std::string(SIMUCAL_SOURCE_DIR) + "/datasets/units/nav.yaml";
  const fs::path json = Write("eval.json", "");
  fs::remove(json);
  const Result ev = RunSimucal("plan evaluate --unit " + unit + " --plan " + plan.string() +
                               " --cf_trials 3 --out " + json.string());
  ASSERT_EQ(ev.code, 0) << ev.out;
  EXPECT_THAT(ev.out, HasSubstr("joint: gyro_scale_x not observable"));
  EXPECT_TRUE(fs::exists(json));
  const fs::path bad = Write("bad_unit.yaml", "noise: 3\n");
  const fs::path out = Write("none.json", "");
  fs::remove(out);
  const Result err = RunSimucal("plan evaluate --unit " + bad.string() + " --out " + out.string());
  EXPECT_EQ(err.code, 2);
  EXPECT_THAT(err.out, HasSubstr(bad.string() + ":1: noise: expected a map"));
  EXPECT_FALSE(fs::exists(out));
  EXPECT_THAT(RunSimucal("plan make --variant nine --out " + out.string()).out, HasSubstr("unknown plan variant"));
  EXPECT_THAT(RunSimucal("--help").out, HasSubstr("plan require"));
}

}  // namespace
}  // namespace simucal
