// Issue 13 ("no confident nonsense"), the estimator's part: priors that mean
// what they say (turn angle prior, priors among the outliers), starts for
// plans the closed-form methods refuse, observability judged on the
// measurements, sigmas that hold under bias instability, noise measured
// from block means.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cost_functions/rotation.h"
#include "cost_functions/turn_angle_prior_cost.h"
#include "problems/jacobian_covariance.h"
#include "problems/campaign_calibration.h"
#include "problems/joint_calibration.h"
#include "src/data/grade.h"
#include "src/data/segmentation.h"
#include "src/model/frames.h"
#include "src/model/units.h"
#include "src/report/verdict.h"
#include "src/sim/random.h"
#include "tests/in_memory_campaign.h"
#include "tests/test_campaigns.h"
#include "tests/xsens_log.h"

namespace simucal {
namespace {

using ::testing::Contains;
using ::testing::HasSubstr;

// Short campaigns at 20 Hz keep every test here well under a second a solve.
SimulatorOptions Quick(uint64_t seed) {
  SimulatorOptions o;
  o.seed = seed;
  o.rate_hz = 20.0;
  o.static_s = 20.0;
  o.turn_s = 8.0;
  o.move_s = 2.0;
  return o;
}

JointRun Solve(const Case& c, const CampaignConfig& config) {
  return CalibrateJoint(c.measurements, &c.campaign.plan, config, c.campaign.site, JointOptions{});
}

double Error(const JointRun& r, const Case& c, int i) {
  return ParamValue(r.result.params, i) - ParamValue(c.truth(), i);
}

Vec3<double> Axis(int i) { return Vec3<double>::Unit(i); }

int ParamIndex(const std::string& name) {
  for (int i = 0; i < kNumParams; ++i) {
    if (name == ParamTable()[i].name) return i;
  }
  ADD_FAILURE() << "no parameter " << name;
  return 0;
}

// ---------------------------------------------------------------------------
// Item 1: the turn angle prior and the priors among the outliers.

// r = a^T Log(L_after L_before^T R_plan^T) / sigma: an angle error about the
// programmed axis is the residual, an axis error across it is not.
TEST(TurnAnglePriorTest, ResidualIsTheAngleErrorAboutTheProgrammedAxis) {
  NormalStream rng(5);
  const Vec3<double> up(0, 1, 0), north(1, 0, 0);
  const Mat3<double> before = ExpSO3<double>(Vec3<double>(rng.Normal(), rng.Normal(), rng.Normal()));
  const Mat3<double> plan = RotationAbout<double>(up, kPi);
  const double sigma = 2e-5, delta = 3e-4;
  double qb[4], qa[4], r = 0.0;
  AttitudeToQuaternion(before, qb);
  const double* blocks[2] = {qb, qa};
  auto residual = [&](const Mat3<double>& after) {
    AttitudeToQuaternion(after, qa);
    ceres::CostFunction* cost = TurnAnglePriorCost::Create(up, plan, sigma);
    cost->Evaluate(blocks, &r, nullptr);
    delete cost;
    return r;
  };
  // The table turned delta too far: delta / sigma (rounding of the
  // quaternions: 1e-16 rad against 2e-5).
  EXPECT_NEAR(residual(RotationAbout<double>(up, kPi + delta) * before), delta / sigma, 1e-9);
  // Its axis tilted by delta toward north: no angle error (two half-turns
  // about axes delta apart compose to a rotation across up).
  const Vec3<double> tilted = (up + delta * north).normalized();
  EXPECT_NEAR(residual(RotationAbout<double>(tilted, kPi) * before), 0.0, 1e-9);
}

// Issue 13 case 4: a table stated far better than it is (0.05 deg for a
// 1.5 deg table: 30 sigma) shows in the set-up priors as outliers, each
// one named; with the true accuracy none is (12 priors of 3 components,
// P(RMS > 4) ~ 1e-7 each).
TEST(PriorOutlierTest, PriorsBeyondFourSigmaAreListedAsOutliers) {
  const Case c = Make(Quick(31));
  const auto prior_outliers = [](const JointRun& r) {
    std::vector<std::string> out;
    for (const std::string& o : r.result.outliers) {
      if (o.find("attitude prior '") != std::string::npos) out.push_back(o);
    }
    return out;
  };
  EXPECT_THAT(prior_outliers(Solve(c, c.campaign.config)), ::testing::IsEmpty());
  CampaignConfig overstated = c.campaign.config;
  overstated.turntable_accuracy_deg = 0.05;
  const std::vector<std::string> found = prior_outliers(Solve(c, overstated));
  EXPECT_GE(found.size(), 6u);  // most of the 12 set-ups are off by 20-60 sigma
  ASSERT_FALSE(found.empty());
  EXPECT_THAT(found[0], ::testing::MatchesRegex("run 1 attitude prior '[A-Z0-9]+': residual [0-9.]+ sigma.*"));
}

// A single-axis table (turns about up only, each axis up and down): the
// gyro scale along up is seen only as the heading after the turn, which a
// 20 s static resolves from Earth rate to ~0.5 deg, so 2e-3 of scale
// (expected 1e-4: not observable). An encoder good to 0.002 deg per turn
// (the simulated table's angle error: 1e-5 of 180 deg) gives it to 1e-5.
TEST(TurnAnglePriorTest, ASingleAxisPlanReachesGyroScaleWithItNotWithout) {
  SimulatorOptions o = Quick(41);
  o.turn_angle_rel = 1e-5;
  Plan plan;
  for (int i = 0; i < 3; ++i) {
    for (double sign : {1.0, -1.0}) {
      const std::string id = std::string("U") + "xyz"[i] + (sign > 0 ? "p" : "m");
      const Vec3<double> up = sign * Axis(i), north = Axis((i + 1) % 3);
      plan.steps.push_back(StaticStep(id + "0", up, north));
      plan.steps.push_back(RotationStep(id + "R", GeoAxis::kUp, kPi));
      plan.steps.push_back(StaticStep(id + "1", up, -north));
    }
  }
  o.plan = plan;
  const Case c = Make(o);
  const JointRun without = Solve(c, c.campaign.config);
  CampaignConfig encoder = c.campaign.config;
  encoder.turn_angle_accuracy_deg = 0.002;
  const JointRun with = Solve(c, encoder);
  bool typed = false;
  for (const JointResult::TypeFit& t : with.result.by_type) {
    if (t.type == "turn angle priors") typed = t.residuals == 6;
  }
  EXPECT_TRUE(typed) << "the fit table has a row for the 6 turn angle priors";
  const double expected = c.campaign.config.expected->gyro_scale;
  for (int i = 0; i < 3; ++i) {
    const int k = ParamIndex(std::string("gyro_scale_") + "xyz"[i]);
    EXPECT_FALSE(without.result.observable[k]) << "sigma " << without.result.sigma[k];
    EXPECT_GT(without.result.sigma[k], expected);
    EXPECT_TRUE(with.result.observable[k]);
    EXPECT_LT(with.result.sigma[k], 0.1 * expected);
    EXPECT_LT(std::abs(Error(with, c, k)), 4.5 * with.result.sigma[k]) << ParamTable()[k].name;
  }
}

// ---------------------------------------------------------------------------
// Item 2: a start for plans the closed-form methods refuse.

// Issue 13 case 2, a Ferraris-style session: six faces, then a full turn
// about each instrument axis (set along north, so that the turn tilts the
// unit and the accelerometers see where it ends). No closed-form method
// takes the plan. A full turn averages the cross-axis couplings out (the
// error rate about a body axis turns with the body through 360 deg), so the
// gyro angles are left to Earth rate: not observable, with honest sigmas;
// the scale factors are plausible, never a whole extra turn.
Case FerrarisSession(SimulatorOptions o) {
  Plan plan;
  for (int i = 0; i < 3; ++i) {
    plan.steps.push_back(StaticStep(std::string("F") + "xyz"[i] + "p", Axis(i), Axis((i + 1) % 3)));
    plan.steps.push_back(StaticStep(std::string("F") + "xyz"[i] + "m", -Axis(i), Axis((i + 1) % 3)));
  }
  for (int i = 0; i < 3; ++i) {
    const std::string id = std::string("T") + "xyz"[i];
    plan.steps.push_back(StaticStep(id + "0", Axis((i + 1) % 3), Axis(i)));
    plan.steps.push_back(RotationStep(id + "R", GeoAxis::kNorth, 2.0 * kPi));
    plan.steps.push_back(StaticStep(id + "1", Axis((i + 1) % 3), Axis(i)));
  }
  o.plan = plan;
  return Make(o);
}

void ExpectPlausibleGyros(const JointRun& r, const Case& c, UnitGrade grade) {
  EXPECT_THAT(r.start_method, ::testing::StartsWith("from the data"));
  ASSERT_FALSE(r.notes.empty());
  EXPECT_THAT(r.notes[0], HasSubstr("no closed-form start for this plan"));
  for (int i = 0; i < kNumParams; ++i) {
    const ParamInfo& info = ParamTable()[i];
    if (info.sensor != Sensor::kGyro || info.field == Field::kBias) continue;
    if (info.field == Field::kScale) {
      EXPECT_LT(std::abs(ParamValue(r.result.params, i)), PlausibleLimit(grade, i)) << info.name;
      EXPECT_LT(std::abs(Error(r, c, i)), 4.5 * r.result.sigma[i]) << info.name;
    } else {
      EXPECT_FALSE(r.result.observable[i]) << info.name;
      EXPECT_THAT(r.result.reason[i], HasSubstr("needs turns of the rotation series"));
    }
  }
}

TEST(DataStartTest, AFerrarisSessionEndsWithPlausibleGyroParameters) {
  const Case nav = FerrarisSession(Quick(51));
  const JointRun r = Solve(nav, nav.campaign.config);
  ExpectPlausibleGyros(r, nav, UnitGrade::kNavigation);
  // Earth rate resolved: both starts (north from the gyros, from the plan).
  EXPECT_THAT(r.notes[0], HasSubstr("solved from 2 starts"));
  // A MEMS unit with a consumer unit's gyro offsets (2 deg/s: 16 deg of a
  // turn), the session of the issue.
  SimulatorOptions o = Quick(52);
  o.preset = "mems";
  ExpectedMagnitudes mag = Preset("mems").magnitudes;
  mag.gyro_bias_radps = 2.0 * kDegToRad;
  o.magnitudes = mag;
  const Case mems = FerrarisSession(o);
  ExpectPlausibleGyros(Solve(mems, mems.campaign.config), mems, UnitGrade::kMems);
}

// ---------------------------------------------------------------------------
// Item 3: observability judged on the measurements.

// The thresholds of problems/jacobian_covariance.h on Jacobians built for
// them: an exact dependence among columns is null (share 1/2 each of two
// equal columns), a near one above 1e-9 is not; a column touching a null
// direction by a share above 1e-2 is deficient, below it its sigma stands.
TEST(JacobianCovarianceTest, ThresholdsSeparateNullFromWeakDirections) {
  NormalStream rng(3);
  Eigen::MatrixXd base(12, 4);
  for (int r = 0; r < base.rows(); ++r) {
    for (int c = 0; c < 4; ++c) base(r, c) = rng.Normal();
  }
  // Full rank: the inverse information, nothing deficient.
  {
    const JacobianCovariance jc = CovarianceOfJacobian(base);
    const Eigen::MatrixXd inv = (base.transpose() * base).inverse();
    EXPECT_LT((jc.covariance - inv).cwiseAbs().maxCoeff(), 1e-12 * inv.cwiseAbs().maxCoeff());
    for (bool d : jc.deficient) EXPECT_FALSE(d);
  }
  // Orthonormal q0..q3; the Jacobians are q0, q1, q2 and a fourth column
  // of known geometry.
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(base);
  const Eigen::MatrixXd q = qr.householderQ() * Eigen::MatrixXd::Identity(12, 4);
  auto with_third = [&](const Eigen::VectorXd& third) {
    Eigen::MatrixXd j(12, 4);
    j << q.leftCols(3), third;
    return CovarianceOfJacobian(j);
  };
  // Column 3 = q1 + 1e-14 q3, column 1 to rounding: a singular value 7e-15
  // of the largest, null; columns 1 and 3 deficient (share 1/2 each), the
  // others not.
  {
    const JacobianCovariance jc = with_third(q.col(1) + 1e-14 * q.col(3));
    EXPECT_EQ(jc.deficient, (std::vector<bool>{false, true, false, true}));
  }
  // 1e-6 apart: a determined direction (singular value 7e-7 of the
  // largest, above 1e-9) with the variance it implies: the information of
  // columns 1 and 3 is [[1, 1], [1, 1 + e^2]], var(column 3) = 1 / e^2 =
  // 1e12 (condition 1e12: good to ~1e-4).
  {
    const JacobianCovariance jc = with_third(q.col(1) + 1e-6 * q.col(3));
    for (bool d : jc.deficient) EXPECT_FALSE(d);
    EXPECT_NEAR(jc.covariance(3, 3), 1e12, 1e12 * 1e-2);
  }
  // Column 3 = q1 + eps q0 exactly: in unit columns the null vector is
  // (eps, 1, 0, -sqrt(1 + eps^2)), column 0's share eps^2 / (2 (1 + eps^2)).
  // At eps 0.1 (share 0.005 < 1e-2) column 0 keeps its sigma; at 0.2
  // (0.019) it is deficient.
  for (double eps : {0.1, 0.2}) {
    const JacobianCovariance jc = with_third(q.col(1) + eps * q.col(0));
    EXPECT_EQ(jc.deficient[0], eps > 0.15) << eps;
    EXPECT_TRUE(jc.deficient[1] && jc.deficient[3]) << eps;
    EXPECT_FALSE(jc.deficient[2]);
    if (!jc.deficient[0]) EXPECT_TRUE(std::isfinite(jc.covariance(0, 0)));
  }
}

// Six faces and no turns: the accelerometer angles are relations between
// the attitudes of the statics, which only the set-up priors state (each
// static's tilt takes up its angle): sigma null, not observable, and the
// reason says so. The scale factors come from the faces; the biases only
// to the tilts' second order, g (1 - cos 1.5 deg) ~ 3e-3 m/s^2, which the
// open angles leave open: whatever their flag, their sigmas hold. The
// paper's plan flags nothing.
TEST(ObservabilityTest, AnglesOnlyThePriorsGiveAreNotObservable) {
  SimulatorOptions o = Quick(61);
  Plan faces;
  for (int i = 0; i < 3; ++i) {
    faces.steps.push_back(StaticStep(std::string("F") + "xyz"[i] + "p", Axis(i), Axis((i + 1) % 3)));
    faces.steps.push_back(StaticStep(std::string("F") + "xyz"[i] + "m", -Axis(i), Axis((i + 1) % 3)));
  }
  o.plan = faces;
  const Case c = Make(o);
  const JointRun r = Solve(c, c.campaign.config);
  for (const char* name : {"acc_misalign_yx", "acc_misalign_zx", "acc_misalign_zy"}) {
    const int k = ParamIndex(name);
    EXPECT_FALSE(r.result.observable[k]) << name;
    EXPECT_FALSE(std::isfinite(r.result.sigma[k])) << name;
    EXPECT_THAT(r.result.reason[k], HasSubstr("determined only by the attitude priors (turntable_accuracy_deg)"));
  }
  for (const char* name : {"acc_bias_x", "acc_bias_y", "acc_bias_z", "acc_scale_x", "acc_scale_y", "acc_scale_z"}) {
    const int k = ParamIndex(name);
    if (std::string(name).find("scale") != std::string::npos) {
      EXPECT_TRUE(r.result.observable[k]) << name << ": " << r.result.reason[k];
    }
    EXPECT_LT(std::abs(Error(r, c, k)), 4.5 * r.result.sigma[k]) << name;
  }
  const Case paper = Make(Quick(62));
  const JointRun p = Solve(paper, paper.campaign.config);
  for (int i = 0; i < kNumParams; ++i) {
    EXPECT_TRUE(p.result.observable[i]) << ParamTable()[i].name << ": " << p.result.reason[i];
    EXPECT_FALSE(p.result.weakly_observed[i]) << ParamTable()[i].name << ": " << p.result.reason[i];
  }
}

// The paper's plan with every turn a full one (360 deg, the static after
// a turn the one before it): a turn then brings back the attitude it
// started from, and the gyro axis angles, which the series measure by the
// change of attitude across the turn, are left to the attitude priors. The
// closed-form methods still give a value for each, from the programmed
// attitudes, wrong by what the table's 1.5 deg make of them (tens of
// arcsec) and once reported as any other: now the closed-form report marks
// what the joint problem on the same measurements does not observe, and on
// the paper's plan marks nothing.
Plan FullTurns(const Plan& paper) {
  Plan p = paper;
  const Step* before = nullptr;
  bool after_turn = false;
  for (Step& s : p.steps) {
    if (!s.is_static()) {
      s.angle_rad = 2.0 * kPi;
      after_turn = true;
      continue;
    }
    if (after_turn && before) {
      s.up_b = before->up_b;
      s.north_b = before->north_b;
    }
    after_turn = false;
    before = &s;
  }
  return p;
}

TEST(ObservabilityTest, ClosedFormReportsMarkWhatTheDataCannotObserve) {
  SimulatorOptions o = Quick(64);
  o.plan = FullTurns(o.plan);
  ValidatePlan(o.plan, "full turns");
  const Case c = Make(o);
  const JointRun joint = Solve(c, c.campaign.config);
  for (CalibrationMethod method : {CalibrationMethod::kSequential, CalibrationMethod::kScalar}) {
    CampaignCalibrationOptions options;
    options.method = method;
    const CampaignCalibration calibration = CalibrateCampaign(InMemory(c.campaign), options);
    const RunReport& r = calibration.report.runs[0];
    int marked = 0;
    double worst_marked_arcsec = 0.0;
    for (int i = 0; i < kNumParams; ++i) {
      const ParamEstimate& e = r.parameters[i];
      const std::string name = ParamTable()[i].name;
      // Marked exactly where the joint problem is (the same measurements).
      EXPECT_EQ(e.observable, joint.result.observable[i]) << name;
      EXPECT_EQ(e.weakly_observed, joint.result.weakly_observed[i]) << name;
      EXPECT_FALSE(e.has_sigma) << name << ": a closed-form method gives no sigma";
      if (e.observable && !e.weakly_observed) continue;
      ++marked;
      EXPECT_THAT(e.reason, HasSubstr("programmed attitudes")) << name;
      EXPECT_THAT(r.verdict->reasons, Contains(HasSubstr("not observed: " + name))) << name;
      if (name.rfind("gyro_misalign", 0) == 0) {
        worst_marked_arcsec =
            std::max(worst_marked_arcsec, std::abs(ParamValue(r.Values(), i) - ParamValue(c.truth(), i)) * 3600.0 / kDegToRad);
      }
    }
    // Full turns leave the six gyro angles to the table (method.md 5.4: the
    // series measure them); each is one draw of a 1.5 deg table's effect,
    // tens of arcsec against about 1 arcsec for the paper's plan.
    EXPECT_GE(marked, 6) << CalibrationMethodName(method);
    EXPECT_GT(worst_marked_arcsec, 10.0) << CalibrationMethodName(method);
  }
  CampaignCalibrationOptions sequential;
  sequential.method = CalibrationMethod::kSequential;
  const CampaignCalibration on_paper = CalibrateCampaign(InMemory(Make(Quick(65)).campaign), sequential);
  const RunReport& paper = on_paper.report.runs[0];
  for (int i = 0; i < kNumParams; ++i) {
    EXPECT_TRUE(paper.parameters[i].observable && !paper.parameters[i].weakly_observed)
        << ParamTable()[i].name << ": " << paper.parameters[i].reason;
  }
}

// Stamps scattered about the regular sampling (receive-time stamps of a
// bag): a rate sample's increment is its rate times its interval, so the
// turn angles take an error the white noise does not hold, and +-2.2 ms at
// 50 Hz moved the gyro scale factors 8 sigma with verdict ok. Each turn's
// timing_sigma_rad is that error's 1-sigma (src/data/measurements.h); the
// joint problem adds it to the turn's white noise.
TEST(TimingTest, ScatteredStampsWidenTheTurnsAndTheScaleFactorsHoldToTheirSigmas) {
  constexpr double kHalfWidthS = 2.2e-3;  // uniform: 1.27 ms RMS, 6 % of the 20 ms interval
  double ratio2 = 0.0, worst_z = 0.0, worst_z_without = 0.0;
  int turns = 0;
  for (uint64_t seed : {71, 72, 73}) {
    SimulatorOptions o = Quick(seed);
    o.rate_hz = 50.0;
    o.turn_s = 20.0;
    o.output = OutputKind::kRate;
    const Case c = Make(o);
    const SimulatedRun& run = c.campaign.runs[0];
    ImuLog jittered = run.log;
    NormalStream rng(seed);
    for (double& t : jittered.t) t += kHalfWidthS * (2.0 * rng.Uniform() - 1.0);
    RunMeasurements m = ExtractMeasurements(jittered, run.segments, c.campaign.plan, "sim");
    ASSERT_EQ(m.turns.size(), c.measurements.turns.size());
    for (size_t t = 0; t < m.turns.size(); ++t) {
      EXPECT_EQ(c.measurements.turns[t].timing_sigma_rad, 0.0) << "regular stamps";
      Vec3<double> sum = Vec3<double>::Zero();
      for (const Vec3<double>& d : m.turns[t].dtheta) sum += d;
      for (const Vec3<double>& d : c.measurements.turns[t].dtheta) sum -= d;
      ASSERT_GT(m.turns[t].timing_sigma_rad, 0.0);
      ratio2 += sum.squaredNorm() / (m.turns[t].timing_sigma_rad * m.turns[t].timing_sigma_rad);
      ++turns;
    }
    auto worst_scale_z = [&](const RunMeasurements& data) {
      const JointRun r = CalibrateJoint(data, &c.campaign.plan, c.campaign.config, c.campaign.site, JointOptions{});
      double worst = 0.0;
      for (const char* name : {"gyro_scale_x", "gyro_scale_y", "gyro_scale_z"}) {
        const int k = ParamIndex(name);
        worst = std::max(worst, std::abs(Error(r, c, k)) / r.result.sigma[k]);
      }
      return worst;
    };
    worst_z = std::max(worst_z, worst_scale_z(m));
    for (TurnMeasurement& t : m.turns) t.timing_sigma_rad = 0.0;  // the white noise alone, as before
    worst_z_without = std::max(worst_z_without, worst_scale_z(m));
  }
  // The angle error's RMS against its predicted sigma, over 27 turns: 1
  // within the sampling error of an RMS of 27 draws (1/sqrt(54) = 0.14),
  // about 3 of it either side.
  const double rms_ratio = std::sqrt(ratio2 / turns);
  EXPECT_GT(rms_ratio, 0.6);
  EXPECT_LT(rms_ratio, 1.4);
  // Nine gyro scale factors: within 3.5 sigma with the timing term
  // (p = 0.004 for one of nine beyond it), and beyond 4 without it (p =
  // 6e-4 for nine honest ones).
  EXPECT_LT(worst_z, 3.5);
  EXPECT_GT(worst_z_without, 4.0);
  std::printf("timing: RMS angle error / sigma %.3f over %d turns; worst gyro scale |z| %.2f (%.2f without)\n",
              rms_ratio, turns, worst_z, worst_z_without);
}

// A perfect table stated to 0.36 arcsec (1e-4 deg): the accelerometer
// angles, measured by the pairs to about 1 arcsec, then take most of their
// information from the priors: weakly observed, with the reason.
TEST(ObservabilityTest, ParametersThePriorsMostlyGiveAreFlaggedWeaklyObserved) {
  SimulatorOptions o = Quick(63);
  o.roughness_deg = 0.0;
  o.turn_axis_roughness_deg = 0.0;
  const Case c = Make(o);
  CampaignConfig precise = c.campaign.config;
  precise.turntable_accuracy_deg = 1e-4;
  const JointRun r = Solve(c, precise);
  for (const char* name : {"acc_misalign_yx", "acc_misalign_zx", "acc_misalign_zy"}) {
    const int k = ParamIndex(name);
    EXPECT_TRUE(r.result.observable[k]) << name;
    EXPECT_TRUE(r.result.weakly_observed[k]) << name;
    EXPECT_LT(r.result.sigma[k], r.result.sigma_measurements[k] / std::sqrt(2.0)) << name;
    EXPECT_THAT(r.result.reason[k], HasSubstr("the attitude priors (turntable_accuracy_deg) give most of its"));
  }
}

// Issue 13 case 7: the real Xsens handheld log without the statics that
// have +x up (x the axis nearest up). acc_bias_x is then told from acc_scale_x only
// through the other statics' attitudes: flagged without imu.expected.
TEST(ObservabilityTest, XsensLogWithoutItsXUpStaticsFlagsAccBiasX) {
  std::optional<XsensLog> xsens = LoadXsensLog();
  if (!xsens) GTEST_SKIP() << "no " << SIMUCAL_DATASETS_DIR << "/xsens-imutk";
  const ImuLog& log = xsens->log;
  const CampaignConfig& config = xsens->config;
  const Site site = config.MakeSite();
  const Segments& found = xsens->found;
  const RunMeasurements all = ExtractHandheld(log, found, "xsens");
  Segments kept;
  for (size_t s = 0; s < all.statics.size(); ++s) {
    const Vec3<double>& f = all.statics[s].acc_mps2;
    const bool x_up = f[0] > std::abs(f[1]) && f[0] > std::abs(f[2]);  // +x the axis nearest up
    if (!x_up) kept.rows.push_back(found.rows[s]);
  }
  ASSERT_LT(kept.rows.size(), found.rows.size());
  const int k = ParamIndex("acc_bias_x");
  const JointRun full = CalibrateHandheld(all, config, site, JointOptions{});
  EXPECT_TRUE(full.result.observable[k] && !full.result.weakly_observed[k]) << full.result.reason[k];
  const JointRun r = CalibrateHandheld(ExtractHandheld(log, kept, "xsens"), config, site, JointOptions{});
  std::printf("acc_bias_x sigma %.3g m/s^2 with the +x-up statics, %.3g without: %s\n", full.result.sigma[k],
              r.result.sigma[k], r.result.reason[k].c_str());
  EXPECT_TRUE(!r.result.observable[k] || r.result.weakly_observed[k]);
  EXPECT_THAT(r.result.reason[k], HasSubstr("needs statics with this accelerometer up and down"));
}

// ---------------------------------------------------------------------------
// Item 4: sigmas under bias instability; noise from block means.

// e^T C^-1 e over the 21 parameters.
double Nees(const JointRun& r, const Case& c) {
  Eigen::Matrix<double, kNumParams, 1> e;
  for (int i = 0; i < kNumParams; ++i) e[i] = Error(r, c, i);
  return e.dot(r.result.covariance.ldlt().solve(e));
}

// Issue 13 case 6 in small: 30 seeded campaigns at 20 Hz with 10 s statics
// and a bias instability several times the white noise of a static mean
// (20 ug, 0.1 deg/h, 100 s against 6 ug and 0.09 deg/h). The sandwich's
// sigmas hold: mean NEES within 21 +- 3 sqrt(42 / N), and every
// parameter's RMS error over RMS sigma within 1 +- 3.5 / sqrt(2N) (3.5
// sigma: 21 parameters at 1 % for all together); the white-noise sigmas of
// the same fits do not (mean NEES 7 times 21). (200 campaigns of the same
// kind: ratios 0.86 to 1.05, mean NEES 19.9: the sandwich is at most 5 %
// conservative where the instability dominates.)
TEST(SandwichTest, SigmasHoldUnderBiasInstabilityAndWhiteOnesDoNot) {
  const int n = 30;
  SimulatorOptions o = Quick(0);
  o.static_s = 10.0;
  o.turn_s = 5.0;
  o.bias_instability_acc_mps2 = 20e-6 * kStandardGravityMps2;
  o.bias_instability_gyro_radps = 0.1 * kDegToRad / 3600.0;
  o.bias_tau_s = 100.0;
  double nees = 0.0, nees_white = 0.0;
  std::array<double, kNumParams> e2{}, s2{};
  // The misfit test (src/report/verdict.h): the chi-square of the fit, its
  // predicted mean and variance under the stated instability, and how often
  // each test calls a misfit (p < 0.001).
  double chi2 = 0.0, chi2_mean = 0.0, chi2_variance = 0.0;
  int misfits = 0, misfits_white = 0, dof = 0;
  for (int t = 0; t < n; ++t) {
    o.seed = 700 + t;
    const Case c = Make(o);
    ASSERT_TRUE(c.campaign.config.bias_instability.has_value());
    const JointRun r = Solve(c, c.campaign.config);
    EXPECT_EQ(r.result.sigma_model, kSigmaModelInstability);
    CampaignConfig white = c.campaign.config;
    white.bias_instability.reset();
    const JointRun w = Solve(c, white);
    EXPECT_EQ(w.result.sigma_model, kSigmaModelWhite);
    nees += Nees(r, c) / n;
    nees_white += Nees(w, c) / n;
    SolveEvidence s;
    s.chi_square = 2.0 * r.result.final_cost;
    s.degrees_of_freedom = dof = r.result.degrees_of_freedom;
    s.chi_square_mean = r.result.chi_square_mean;
    s.chi_square_variance = r.result.chi_square_variance;
    ASSERT_GT(s.chi_square_mean, s.degrees_of_freedom);
    EXPECT_EQ(w.result.chi_square_mean, 0.0) << "white noise: the degrees of freedom";
    chi2 += s.chi_square / n;
    chi2_mean += s.chi_square_mean / n;
    chi2_variance += s.chi_square_variance / n;
    misfits += TestChiSquare(s).p < 1e-3;
    s.chi_square_mean = s.chi_square_variance = 0.0;
    misfits_white += TestChiSquare(s).p < 1e-3;
    for (int i = 0; i < kNumParams; ++i) {
      e2[i] += Error(r, c, i) * Error(r, c, i) / n;
      s2[i] += r.result.sigma[i] * r.result.sigma[i] / n;
    }
  }
  const double band = 3.0 * std::sqrt(2.0 * kNumParams / n);
  std::printf("mean NEES %.2f with the instability, %.2f white only (band 21 +- %.2f)\n", nees, nees_white, band);
  EXPECT_NEAR(nees, kNumParams, band);
  EXPECT_GT(nees_white, kNumParams + 2.0 * band);
  // The chi-square's mean over the trials is its predicted mean within 3
  // standard errors (the campaigns differ only in seed, so the moments
  // barely vary), and a unit that drifts as stated is a misfit about as
  // often as the test's 0.001 (30 trials: none expected, 2 allowed), where
  // the white-noise test calls most of them one.
  std::printf("chi-square %.1f on average, %.1f +- %.1f predicted (dof %d); misfits %d of %d (%d white only)\n",
              chi2, chi2_mean, std::sqrt(chi2_variance), dof, misfits, n,
              misfits_white);
  EXPECT_NEAR(chi2, chi2_mean, 3.0 * std::sqrt(chi2_variance / n));
  EXPECT_LE(misfits, 2);
  EXPECT_GT(misfits_white, n / 2);
  for (int i = 0; i < kNumParams; ++i) {
    EXPECT_NEAR(std::sqrt(e2[i] / s2[i]), 1.0, 3.5 / std::sqrt(2.0 * n)) << ParamTable()[i].name;
  }
}

// An oversampled output (each sample the mean of the last 5 of a log of
// density N) has a single-sample scatter sqrt(5) below N / sqrt(dt), but
// 1 s block means keep N: the noise measured from the statics is N per axis
// (median of 21 statics with 19 degrees of freedom each: ~4 % in sigma;
// the 5-sample boxcar lowers the scatter of 20-sample block means by ~4 %;
// 15 % is 3 sigma beyond that), the single-sample figure is 55 % low.
TEST(NoiseTest, BlockMeansMeasureTheDensityOfAnOversampledOutput) {
  SimulatorOptions o = Quick(71);
  const Case c = Make(o);
  ImuLog log = c.campaign.runs[0].log;
  const int m = 5;
  const ImuLog raw = log;
  for (size_t i = m; i < log.size(); ++i) {
    for (int j = 0; j < 6; ++j) {
      double sum = 0.0;
      for (int k = 0; k < m; ++k) sum += raw.v[i - k][j];
      log.v[i][j] = sum / m;
    }
  }
  const RunMeasurements meas = ExtractMeasurements(log, c.campaign.runs[0].segments, c.campaign.plan, "sim");
  const NoiseLevels noise = ResolveNoise(std::nullopt, meas);
  ASSERT_TRUE(noise.arw_axes_rad_sqrt_s && noise.vrw_axes_mps_sqrt_s);
  const double arw = c.campaign.config.noise->arw_rad_sqrt_s(), vrw = c.campaign.config.noise->vrw_mps_sqrt_s();
  for (int j = 0; j < 3; ++j) {
    EXPECT_NEAR((*noise.arw_axes_rad_sqrt_s)[j] / arw, 1.0, 0.15) << j;
    EXPECT_NEAR((*noise.vrw_axes_mps_sqrt_s)[j] / vrw, 1.0, 0.15) << j;
    const StaticMeasurement& s = meas.statics[0];
    EXPECT_LT(s.gyro_sample_sigma_radps[j] * std::sqrt(s.mean_dt_s), 0.6 * arw) << j;
  }
}

}  // namespace
}  // namespace simucal
