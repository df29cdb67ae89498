// The joint estimator: functor Jacobians, preintegration, recovery of the
// truth, chi-square cost, observability.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cost_functions/attitude_prior_cost.h"
#include "cost_functions/static_cost.h"
#include "cost_functions/turn_angle_prior_cost.h"
#include "cost_functions/turn_cost.h"
#include "problems/joint_calibration.h"
#include "src/base/error.h"
#include "src/methods/closed_form.h"
#include "src/sim/random.h"
#include "src/model/sensor_model.h"
#include "src/sim/simulator.h"
#include "src/model/strapdown.h"
#include "cost_functions/turn_preintegration.h"
#include "tests/jacobian_check.h"
#include "tests/test_campaigns.h"

namespace simucal {
namespace {

SimulatorOptions Short(uint64_t seed) {
  SimulatorOptions o;
  o.seed = seed;
  o.rate_hz = 50.0;
  o.static_s = 20.0;
  o.turn_s = 10.0;
  o.move_s = 2.0;
  return o;
}

JointRun SolveCase(const Case& c, const JointOptions& opt = {}) {
  return CalibrateJoint(c.measurements, &c.campaign.plan, c.campaign.config, c.campaign.site, opt);
}

TEST(JointFunctorTest, JacobiansAgreeWithNumericDifferentiation) {
  NormalStream rng(77);
  for (double angle_scale : {0.0, 1e-8, 0.3}) {
    double acc[kAccBlockSize], gyro[kGyroBlockSize];
    for (double& a : acc) a = 1e-3 * rng.Normal();
    for (double& g : gyro) g = 1e-4 * rng.Normal();
    const Mat3<double> l1 =
        ExpSO3<double>(Vec3<double>(rng.Normal(), rng.Normal(), rng.Normal()) * angle_scale);
    const Mat3<double> l2 = RotationAbout<double>(Vec3<double>(1, 0, 0), 3.0) * l1;
    double q1[4], q2[4];
    AttitudeToQuaternion(l1, q1);
    AttitudeToQuaternion(l2, q2);
    const Vec3<double> sigma(1e-5, 2e-5, 3e-5);
    ExpectJacobiansMatch(StaticAccCost::Create(Vec3<double>(0.1, 9.8, 0.2), sigma, Vec3<double>(0, 9.81, 0)),
                         {acc, acc + kBiasBlockSize, q1}, {false, false, true});
    ExpectJacobiansMatch(StaticGyroCost::Create(Vec3<double>(4e-5, 6e-5, 1e-6), Vec3<double>::Constant(1e-7),
                                                Vec3<double>(4e-5, 6e-5, 0)),
                         {gyro, gyro + kBiasBlockSize, q1}, {false, false, true});
    ExpectJacobiansMatch(CreateTablePrior(l1 * ExpSO3<double>(Vec3<double>(0.01, 0.02, -0.01)), 0.02),
                         {q1}, {true});
    ExpectJacobiansMatch(CreateYawGauge(l1 * ExpSO3<double>(Vec3<double>(-0.02, 0.01, 0.03)), 1e-3), {q1},
                         {true});
    // The turn angle prior about the turn's axis x, the table off the
    // programmed turn by a small rotation (where it works: near a half-turn
    // error the rotation vector flips and no derivative exists).
    ExpectJacobiansMatch(
        TurnAnglePriorCost::Create(Vec3<double>(1, 0, 0),
                                   ExpSO3<double>(Vec3<double>(0.01, -0.02, 0.005)) *
                                       RotationAbout<double>(Vec3<double>(1, 0, 0), 3.0),
                                   1e-3),
        {q1, q2}, {true, true});
    // A turn preintegrated at a point other than gyro.
    TurnMeasurement turn;
    for (int k = 0; k < 100; ++k) {
      turn.dtheta.push_back(Vec3<double>(0.03, 0.001, -0.002));
      turn.dt_s.push_back(0.01);
      turn.dv.push_back(Vec3<double>::Zero());
    }
    const PreintegratedTurn pre = Preintegrate(turn, Triad{});
    ExpectJacobiansMatch(TurnCost::Create(pre, Vec3<double>(4e-5, 6e-5, 0), 1e-5),
                         {gyro, gyro + kBiasBlockSize, q1, q2}, {false, false, true, true});
  }
}

// The first-order correction of a turn, E0 Exp(J dp), against a fresh
// integration at p0 + dp, on every turn of three seeded noise-free runs per
// grade and turn length (nav and MEMS, p0 the run's truth, dp drawn with the
// grade's 1-sigma gyro magnitudes, 4 directions a turn; 5 and 20 s turns at
// 50 Hz: 432 draws), each direction scaled to |J dp| = step for steps around
// the 1e-5 rad re-integration threshold. Measured: err/step^2 at most 23.4,
// 20.3, 19.4 at steps 3e-6, 1e-5, 3e-5, median 0.52 at 1e-5. The worst
// draw is err = a step + C step^2 with C = 18.9 and a = 1.4e-5, the small
// first-order part from the coning term's derivative that G_k leaves out
// (cost_functions/turn_preintegration.h). So at the threshold the neglected
// error is typically 5e-11 rad and here at most 2e-9 rad. C has a tail from
// directions a turn barely sees at first order (a scale factor about an axis
// across the turn, a bias and a scale factor that cancel) but that still act
// at second order: with ten seeds and 20 directions a turn it reached 130.
TEST(PreintegrationTest, FirstOrderCorrectionIsSecondOrderAccurateOnEveryTurn) {
  const double steps[] = {3e-6, 1e-5, 3e-5};
  double worst[3] = {0.0, 0.0, 0.0};
  std::vector<double> at_threshold;
  for (const char* grade : {"nav", "mems"}) {
    const ExpectedMagnitudes size = Preset(grade).magnitudes;
    for (double turn_s : {5.0, 20.0}) {
      for (uint64_t seed : {1, 2, 3}) {
        SimulatorOptions o = NoiseFreeShort(1.5, seed);
        o.preset = grade;
        o.turn_s = turn_s;
        const Case c = Make(o);
        NormalStream rng(seed);
        for (const TurnMeasurement& turn : c.measurements.turns) {
          const PreintegratedTurn pre = Preintegrate(turn, c.truth().gyro);
          for (int d = 0; d < 4; ++d) {
            Eigen::Matrix<double, kGyroBlockSize, 1> dir;
            for (int j = 0; j < kGyroBlockSize; ++j) {
              const double sigma = j < 3 ? size.gyro_bias_radps : j < 6 ? size.gyro_scale : size.gyro_misalign_rad;
              dir[j] = sigma * rng.Normal();
            }
            const double unit = (pre.jacobian * dir).norm();
            for (int s = 0; s < 3; ++s) {
              const Eigen::Matrix<double, kGyroBlockSize, 1> p = pre.p0 + dir * (steps[s] / unit);
              const double step = CorrectionAngle(pre, p.data());
              const Mat3<double> predicted = pre.body * ExpSO3<double>(pre.jacobian * (p - pre.p0));
              const Mat3<double> fresh = Preintegrate(turn, TriadFromBlock<Sensor::kGyro>(p.data())).body;
              const double c2 = AngleBetween(predicted, fresh) / (step * step);
              worst[s] = std::max(worst[s], c2);
              if (s == 1) at_threshold.push_back(c2);
            }
          }
        }
      }
    }
  }
  std::sort(at_threshold.begin(), at_threshold.end());
  std::printf("err/step^2: max %.2f %.2f %.2f at steps 3e-6 1e-5 3e-5; median %.2f of %zu draws\n", worst[0], worst[1],
              worst[2], at_threshold[at_threshold.size() / 2], at_threshold.size());
  // Second order: over a tenfold range of step, err/step^2 changes by less
  // than 25 % (a first-order error would change it tenfold).
  EXPECT_NEAR(worst[0] / worst[1], 1.0, 0.25);
  EXPECT_NEAR(worst[2] / worst[1], 1.0, 0.25);
  // The measured constant at the threshold, 20.3, with a margin of 1.5
  // (rounding and platform differences in the simulated samples).
  EXPECT_LT(worst[1], 30.0);
}

TEST(JointTest, NoiseFreeRoughTableGivesTheTruthFarBelowTheNoise) {
  SimulatorOptions o = Short(11);
  o.roughness_deg = 3.0;
  o.noise = NoiseSpec{};
  const Case c = Make(o);
  const JointRun r = SolveCase(c);
  // The navigation-grade sigmas of the same plan (the joint covariance with
  // the nav preset's noise): the noise-free error must be 100 times smaller.
  SimulatorOptions noisy = Short(11);
  noisy.roughness_deg = 3.0;
  const Case cn = Make(noisy);
  const JointRun rn = SolveCase(cn);
  double worst = 0.0;
  for (int i = 0; i < kNumParams; ++i) {
    const double err = ParamValue(r.result.params, i) - ParamValue(c.truth(), i);
    EXPECT_LT(std::abs(err), rn.result.sigma[i] / 100.0) << ParamTable()[i].name;
    worst = std::max(worst, std::abs(err) / rn.result.sigma[i]);
  }
  // The table's roughness is estimated, not suffered. What remains is the
  // turn integration (two-sample coning at 50 Hz) and the neglected second
  // order of the preintegration (about 5e-11 rad, at most 1.7e-9 rad after
  // re-integration: PreintegrationTest).
  std::printf("worst noise-free error: %.2e of the nav-grade sigma\n", worst);
}

// A joint input for a simulated case: its first run, started from `start`
// with attitudes by TRIAD on the measurements corrected by it.
JointInput InputOf(const Case& c, const RunMeasurements& m, const Params& start) {
  JointInput in;
  in.measurements = &m;
  in.plan = &c.campaign.plan;
  in.site = c.campaign.site;
  in.noise = ResolveNoise(c.campaign.config.noise, m);
  in.initial = start;
  in.initial_attitudes = InitialAttitudes(m, in.plan, start, /*gyro_north=*/false);
  return in;
}

TEST(JointTest, SolverSummaryIsKeptAndTheRelinearizationCapIsSaid) {
  const Case c = Make(NoiseFreeShort(1.5, 41));
  // From zero: the nav unit's parameters (1e-4) move every turn's
  // correction far beyond 1e-5 rad, so the turns are re-integrated.
  const JointInput in = InputOf(c, c.measurements, Params{});
  const JointResult r = SolveJoint(in, JointOptions{});
  const JointSolverSummary& s = r.solver;
  EXPECT_TRUE(s.converged) << s.brief_report;
  EXPECT_EQ(s.termination, ceres::CONVERGENCE);
  EXPECT_GT(s.iterations, 0);
  // Noise-free data: the cost falls from the start by orders of magnitude.
  EXPECT_LT(r.final_cost, 1e-6 * s.initial_cost);
  EXPECT_GE(s.gradient_max_norm, 0.0);
  EXPECT_THAT(s.brief_report, ::testing::HasSubstr("CONVERGENCE"));
  EXPECT_THAT(s.full_report, ::testing::HasSubstr("Termination:"));
  EXPECT_GE(s.relinearizations, 1);
  EXPECT_FALSE(s.relinearization_cap_hit);
  JointOptions no_relinearization;
  no_relinearization.max_relinearizations = 0;
  const JointSolverSummary capped = SolveJoint(in, no_relinearization).solver;
  EXPECT_EQ(capped.relinearizations, 0);
  EXPECT_TRUE(capped.relinearization_cap_hit);
}

TEST(JointTest, ASolveCeresCannotUseIsANumericalErrorNotAnInputError) {
  const Case c = Make(NoiseFreeShort(1.5, 42));
  RunMeasurements m = c.measurements;
  JointInput in = InputOf(c, c.measurements, c.truth());
  // A non-finite mean (the readers would refuse it first; here it stands
  // for any evaluation that goes non-finite): Ceres fails at the start.
  m.statics[0].acc_mps2[0] = std::numeric_limits<double>::quiet_NaN();
  in.measurements = &m;
  EXPECT_THROW(SolveJoint(in, JointOptions{}), NumericalError);
}

TEST(JointTest, NoisyCampaignChiSquareAndErrorsWithinSigma) {
  const Case c = Make(Short(12));
  const JointRun r = SolveCase(c);
  const double chi2 = 2.0 * r.result.final_cost;
  const int dof = r.result.degrees_of_freedom;
  std::printf("chi2 %.1f dof %d relinearizations %d iterations %d\n", chi2, dof, r.result.solver.relinearizations,
              r.result.solver.iterations);
  // chi-square with dof degrees of freedom: mean dof, sigma sqrt(2 dof).
  EXPECT_NEAR(chi2, dof, 4.0 * std::sqrt(2.0 * dof));
  for (int i = 0; i < kNumParams; ++i) {
    const double z = (ParamValue(r.result.params, i) - ParamValue(c.truth(), i)) / r.result.sigma[i];
    std::printf("%-18s z %+.2f sigma %.3e\n", ParamTable()[i].name, z, r.result.sigma[i]);
    EXPECT_LT(std::abs(z), 4.5) << ParamTable()[i].name;
  }
}

}  // namespace
}  // namespace simucal

namespace simucal {
namespace {

TEST(JointTest, WithoutTurnsGyroScalesAndAnglesAreMarkedNotObservable) {
  SimulatorOptions o = Short(13);
  Plan statics_only;
  for (const Step& s : o.plan.steps) {
    if (s.is_static()) statics_only.steps.push_back(s);
  }
  o.plan = statics_only;
  const Case c = Make(o);
  ASSERT_TRUE(c.campaign.config.expected.has_value());
  const JointRun r = SolveCase(c);
  // Stage 4 has no turns: no closed-form start, a start from the data.
  EXPECT_THAT(r.start_method, ::testing::StartsWith("from the data"));
  for (int i = 0; i < kNumParams; ++i) {
    const ParamInfo& info = ParamTable()[i];
    const bool gyro_turn_param = info.sensor == Sensor::kGyro && info.field != Field::kBias;
    EXPECT_EQ(r.result.observable[i], !gyro_turn_param) << info.name << " sigma " << r.result.sigma[i];
    if (gyro_turn_param) {
      // Earth rate alone gives a numeric sigma, far above the expected magnitude.
      EXPECT_TRUE(std::isfinite(r.result.sigma[i])) << info.name;
      EXPECT_GT(r.result.sigma[i], c.campaign.config.expected->ForParam(i)) << info.name;
      EXPECT_THAT(r.result.reason[i], ::testing::HasSubstr("needs turns of the rotation series"));
    } else {
      const double z = (ParamValue(r.result.params, i) - ParamValue(c.truth(), i)) / r.result.sigma[i];
      EXPECT_LT(std::abs(z), 4.5) << info.name;
    }
  }
}

}  // namespace
}  // namespace simucal

#include "problems/joint_study.h"

namespace simucal {
namespace {

TEST(JointStudyTest, ResultsAreBitIdenticalForOneAndTwoThreads) {
  JointStudyOptions o;
  o.simulator = Short(0);
  o.simulator.static_s = 5.0;
  o.simulator.turn_s = 5.0;
  o.trials = 6;
  o.closed_form_iterations = 2;
  o.seed = 321;
  o.threads = 1;
  const std::vector<JointTrial> one = RunJointStudy(o, nullptr);
  o.threads = 2;
  const std::vector<JointTrial> two = RunJointStudy(o, nullptr);
  ASSERT_EQ(one.size(), two.size());
  for (size_t t = 0; t < one.size(); ++t) {
    for (int i = 0; i < kNumParams; ++i) {
      // Exact equality on purpose: each trial's arithmetic is independent of
      // the thread that runs it.
      EXPECT_EQ(ParamValue(one[t].joint, i), ParamValue(two[t].joint, i)) << t << " " << i;
      EXPECT_EQ(one[t].sigma[i], two[t].sigma[i]);
      EXPECT_EQ(ParamValue(one[t].scalar[1], i), ParamValue(two[t].scalar[1], i));
    }
    EXPECT_EQ(one[t].nees, two[t].nees);
  }
  // Different trials are different campaigns.
  EXPECT_NE(ParamValue(one[0].truth, 0), ParamValue(one[1].truth, 0));
}

// The trials' looser stopping rule (issue 18: stop at a relative cost
// change of 1e-10, not calibrate's 1e-16): the estimates stay within 1e-3
// of their sigma of the tight solve's (the bound from the rule: the
// remaining cost decrease, at most 1e-10 of a cost of tens, is half the
// squared distance in sigmas, so about 1e-4), and so do NEES and chi-square.
TEST(JointStudyTest, TrialStoppingRuleKeepsTheEstimates) {
  JointStudyOptions o;
  o.simulator = Short(0);
  o.trials = 4;
  o.closed_form_iterations = 1;
  o.seed = 44;
  o.threads = 2;
  const std::vector<JointTrial> loose = RunJointStudy(o, nullptr);
  o.trial_function_tolerance = o.joint.function_tolerance;
  const std::vector<JointTrial> tight = RunJointStudy(o, nullptr);
  ASSERT_EQ(loose.size(), tight.size());
  for (size_t t = 0; t < loose.size(); ++t) {
    for (int i = 0; i < kNumParams; ++i) {
      EXPECT_NEAR(ParamValue(loose[t].joint, i), ParamValue(tight[t].joint, i), 1e-3 * tight[t].sigma[i]) << t << " " << i;
      EXPECT_NEAR(loose[t].sigma[i], tight[t].sigma[i], 1e-3 * tight[t].sigma[i]);
    }
    EXPECT_NEAR(loose[t].nees, tight[t].nees, 1e-3);
    EXPECT_NEAR(loose[t].chi_square, tight[t].chi_square, 1e-6 * tight[t].chi_square);
  }
}

// The Monte Carlo trials' two shortcuts (issue 18) on one noisy campaign
// with attitude priors: the Schur solve reaches dense QR's optimum, and
// leaving out the measurements-alone covariance leaves the full one as it
// was.
TEST(JointStudyTest, TrialSolverShortcutsKeepTheEstimateAndItsCovariance) {
  const Case c = Make(Short(45));
  const JointRun qr = SolveCase(c);
  JointOptions schur_opt;
  schur_opt.schur_single_run = true;
  const JointRun schur = SolveCase(c, schur_opt);
  JointOptions lean_opt;
  lean_opt.measurement_sigmas = false;
  const JointRun lean = SolveCase(c, lean_opt);
  for (int i = 0; i < kNumParams; ++i) {
    // Both stop where a step changes the cost (about 50) by its rounding,
    // 1e-10 of it: the estimates within sqrt(2 * 1e-10 * 50) = 1e-4 sigma.
    EXPECT_NEAR(ParamValue(schur.result.params, i), ParamValue(qr.result.params, i), 1e-4 * qr.result.sigma[i])
        << ParamTable()[i].name;
    EXPECT_NEAR(schur.result.sigma[i], qr.result.sigma[i], 1e-4 * qr.result.sigma[i]) << ParamTable()[i].name;
    // The same solve and the same SVD of the same Jacobian: bit for bit.
    EXPECT_EQ(lean.result.sigma[i], qr.result.sigma[i]) << ParamTable()[i].name;
    EXPECT_EQ(ParamValue(lean.result.params, i), ParamValue(qr.result.params, i)) << ParamTable()[i].name;
  }
  EXPECT_NEAR(2.0 * schur.result.final_cost, 2.0 * qr.result.final_cost, 1e-8 * qr.result.final_cost);
  EXPECT_TRUE(lean.result.covariance == qr.result.covariance);
  // The priors were there: without them the measurements alone are less
  // certain, and the lean solve reports the white sigmas in their place.
  int wider = 0;
  for (int i = 0; i < kNumParams; ++i) {
    wider += qr.result.sigma_measurements[i] > qr.result.sigma[i];
    EXPECT_EQ(lean.result.sigma_measurements[i], lean.result.sigma[i]);
  }
  EXPECT_GT(wider, 0);
}

}  // namespace
}  // namespace simucal

namespace simucal {
namespace {

TEST(PooledTest, SharedScaleFactorsAndAnglesBeatEverySingleRun) {
  // Seven runs (the paper's campaign) of one unit whose scale factors and
  // angles do not change from run to run; biases vary 30 %.
  SimulatorOptions o = Short(21);
  o.runs = 7;
  o.spread_other = 0.0;
  const SimulatedCampaign c = Simulate(o);
  std::vector<RunMeasurements> m;
  for (const SimulatedRun& run : c.runs) m.push_back(ExtractMeasurements(run.log, run.segments, c.plan, "sim"));
  std::vector<const RunMeasurements*> ptrs;
  for (const RunMeasurements& x : m) ptrs.push_back(&x);
  const std::vector<JointResult> pooled = CalibratePooled(ptrs, &c.plan, c.config, c.site, JointOptions{});
  ASSERT_EQ(pooled.size(), 7u);
  std::vector<JointRun> single;
  for (const RunMeasurements& x : m) single.push_back(CalibrateJoint(x, &c.plan, c.config, c.site, JointOptions{}));
  // One problem: six fewer sets of 15 scale factors and angles to fit.
  EXPECT_EQ(pooled[0].degrees_of_freedom, 7 * single[0].result.degrees_of_freedom + 6 * 15);
  for (int i = 0; i < kNumParams; ++i) {
    const ParamInfo& info = ParamTable()[i];
    const bool shared = info.field != Field::kBias;
    for (size_t r = 0; r < 7; ++r) {
      const double truth = ParamValue(c.runs[r].truth.params, i);
      const double z = (ParamValue(pooled[r].params, i) - truth) / pooled[r].sigma[i];
      EXPECT_LT(std::abs(z), 4.5) << info.name << " run " << r;
      if (shared) {
        EXPECT_EQ(ParamValue(pooled[r].params, i), ParamValue(pooled[0].params, i));
        // About sqrt(7) smaller than any single run's sigma (allow 1.5).
        EXPECT_LT(pooled[r].sigma[i] * 1.5, single[r].result.sigma[i]) << info.name << " run " << r;
      }
    }
  }
  const double chi2 = 2.0 * pooled[0].final_cost;
  const double dof = pooled[0].degrees_of_freedom;
  EXPECT_NEAR(chi2, dof, 4.0 * std::sqrt(2.0 * dof));
}

}  // namespace
}  // namespace simucal

namespace simucal {
namespace {

TEST(RobustTest, AKnockDuringAStaticIsReportedAndDownWeighted) {
  SimulatorOptions o = Short(31);
  SimulatedCampaign c = Simulate(o);
  SimulatedRun& run = c.runs[0];
  // A knock: 0.3 m/s^2 on the y accelerometer for 0.4 s inside static A3.
  const Segment* a3 = run.segments.Find("A3");
  int hit = 0;
  for (size_t i = 1; i < run.log.size() && hit < 20; ++i) {
    if (run.log.t[i] > a3->t_start + 5.0) {
      run.log.v[i][4] += 0.3 * (run.log.t[i] - run.log.t[i - 1]);  // increments: m/s
      ++hit;
    }
  }
  const RunMeasurements m = ExtractMeasurements(run.log, run.segments, c.plan, "sim");
  const JointRun plain = CalibrateJoint(m, &c.plan, c.config, c.site, JointOptions{});
  ASSERT_FALSE(plain.result.outliers.empty());
  EXPECT_THAT(plain.result.outliers[0], ::testing::HasSubstr("static 'A3' accelerometers"));
  JointOptions robust;
  robust.robust_loss_scale = 3.0;
  const JointRun r = CalibrateJoint(m, &c.plan, c.config, c.site, robust);
  ASSERT_FALSE(r.result.outliers.empty());
  EXPECT_THAT(r.result.outliers[0], ::testing::HasSubstr("static 'A3' accelerometers"));
  double worst_plain = 0.0, worst_robust = 0.0;
  for (int i = 0; i < kNumParams; ++i) {
    const double t = ParamValue(run.truth.params, i);
    worst_plain = std::max(worst_plain, std::abs(ParamValue(plain.result.params, i) - t) / plain.result.sigma[i]);
    worst_robust = std::max(worst_robust, std::abs(ParamValue(r.result.params, i) - t) / r.result.sigma[i]);
  }
  // The knock (6e-3 m/s^2 on a 20 s mean whose sigma is 4e-5) drags the
  // plain solution far out; the Huber loss brings it back within 4.5 sigma.
  EXPECT_GT(worst_plain, 10.0);
  EXPECT_LT(worst_robust, 4.5);
}

}  // namespace
}  // namespace simucal
