// The one verdict rule (src/report/verdict.h) on evidence built by hand:
// each rule alone, its thresholds at their edges, and what the reasons say.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "src/base/statistics.h"
#include "src/model/earth.h"
#include "src/report/verdict.h"

namespace simucal {
namespace {

using ::testing::AllOf;
using ::testing::Contains;
using ::testing::HasSubstr;

// A converged joint solve whose chi-square is its degrees of freedom, a
// nav unit's estimate at its typical magnitudes.
VerdictEvidence Good() {
  VerdictEvidence e;
  SolveEvidence s;
  s.termination = "CONVERGENCE";
  s.converged = true;
  s.iterations = 35;
  s.chi_square = 105.0;
  s.degrees_of_freedom = 105;
  e.solve = s;
  const ExpectedMagnitudes typical = GradeDefaults(UnitGrade::kNavigation).magnitudes;
  for (int i = 0; i < kNumParams; ++i) ParamRef(e.estimate, i) = typical.ForParam(i);
  e.grade = UnitGrade::kNavigation;
  e.grade_source = "from imu.grade";
  return e;
}

std::string All(const VerdictResult& r) {
  std::string s;
  for (const std::string& x : r.reasons) s += x + "\n";
  return s;
}

TEST(VerdictTest, NamesOrderAndWorst) {
  EXPECT_STREQ(VerdictName(Verdict::kOk), "ok");
  EXPECT_STREQ(VerdictName(Verdict::kMisfit), "misfit");
  EXPECT_STREQ(VerdictName(Verdict::kFailed), "failed");
  for (Verdict v : {Verdict::kOk, Verdict::kMisfit, Verdict::kFailed}) EXPECT_EQ(VerdictFromName(VerdictName(v)), v);
  EXPECT_FALSE(VerdictFromName("fine"));
  EXPECT_EQ(Worst(Verdict::kOk, Verdict::kMisfit), Verdict::kMisfit);
  EXPECT_EQ(Worst(Verdict::kFailed, Verdict::kMisfit), Verdict::kFailed);
  EXPECT_EQ(Worst(Verdict::kOk, Verdict::kOk), Verdict::kOk);
}

TEST(VerdictTest, AConvergedPlausibleFitConsistentWithItsNoiseIsOk) {
  const VerdictResult r = DecideVerdict(Good());
  EXPECT_EQ(r.verdict, Verdict::kOk);
  EXPECT_EQ(r.sigma_scale, 1.0);
  EXPECT_THAT(All(r), HasSubstr("the solve converged (CONVERGENCE, 35 iterations"));
  EXPECT_THAT(All(r), HasSubstr("consistent with the white noise"));
  EXPECT_THAT(All(r), HasSubstr("every estimate is plausible for a nav unit (grade from imu.grade)"));
  EXPECT_THAT(FormatVerdict(r), HasSubstr("verdict: ok\n  - "));
}

TEST(VerdictTest, OnlyAConvergedSolveIsOk) {
  VerdictEvidence e = Good();
  e.solve->converged = false;
  e.solve->termination = "NO_CONVERGENCE";
  e.solve->iterations = 201;
  VerdictResult r = DecideVerdict(e);
  EXPECT_EQ(r.verdict, Verdict::kFailed);
  EXPECT_THAT(r.reasons[0], HasSubstr("the solve did not converge: the solver ended with NO_CONVERGENCE after 201 "
                                      "iterations, its iteration limit"));
  e = Good();
  e.solve->relinearization_cap_hit = true;
  e.solve->relinearizations = 5;
  r = DecideVerdict(e);
  EXPECT_EQ(r.verdict, Verdict::kFailed);
  EXPECT_THAT(r.reasons[0], HasSubstr("re-integrated 5 times (the cap)"));
}

// The misfit test is the chi-square's upper tail at 1e-3, the gross
// mismatch an RMS whitened residual of 10 (chi2/dof 100).
TEST(VerdictTest, MisfitAtPOneInAThousandGrossMismatchAtTenTimesTheNoise) {
  VerdictEvidence e = Good();
  const int dof = 105;
  // The chi-square where the tail is 1e-3, by bisection on the library's tail.
  double lo = dof, hi = 3.0 * dof;
  for (int k = 0; k < 100; ++k) {
    const double mid = 0.5 * (lo + hi);
    (ChiSquareUpperTail(mid, dof) > kMisfitPValue ? lo : hi) = mid;
  }
  e.solve->chi_square = lo * (1.0 - 1e-9);
  EXPECT_EQ(DecideVerdict(e).verdict, Verdict::kOk);
  e.solve->chi_square = hi * (1.0 + 1e-9);
  VerdictResult r = DecideVerdict(e);
  EXPECT_EQ(r.verdict, Verdict::kMisfit);
  EXPECT_NEAR(r.sigma_scale, std::sqrt(e.solve->chi_square / dof), 1e-12);

  // The Xsens log: chi-square 5743.4 for 205 dof, sigmas scaled by 5.29.
  e.solve->chi_square = 5743.4;
  e.solve->degrees_of_freedom = 205;
  r = DecideVerdict(e);
  EXPECT_EQ(r.verdict, Verdict::kMisfit);
  EXPECT_NEAR(r.sigma_scale, 5.293, 1e-3);
  EXPECT_THAT(All(r), HasSubstr("the sigmas are scaled by 5.29 (fit.sigma_scale)"));
  EXPECT_THAT(FormatVerdict(r), HasSubstr("verdict: misfit (sigmas scaled by 5.29)"));

  e.solve->degrees_of_freedom = 100;
  e.solve->chi_square = 100.0 * 99.9;
  EXPECT_EQ(DecideVerdict(e).verdict, Verdict::kMisfit);
  e.solve->chi_square = 100.0 * 100.1;
  r = DecideVerdict(e);
  EXPECT_EQ(r.verdict, Verdict::kFailed);
  EXPECT_THAT(r.reasons[0], HasSubstr("gross mismatch: the residuals are 10 times the white noise (RMS), beyond 10"));
}

// The lower tail at 1e-3: residuals well inside the noise in use (a noise
// figure too pessimistic, campaign.yaml's ARW ten times the unit's gave
// chi-square 47.3 for 105 dof) stay ok, not scaled, and the reason says so
// instead of "consistent with the white noise".
TEST(VerdictTest, AChiSquareFarBelowItsDegreesOfFreedomSaysTheNoiseInUseIsTooLarge) {
  VerdictEvidence e = Good();
  const int dof = 105;
  // The chi-square where the lower tail is 1e-3, by bisection on the library's tail.
  double lo = 0.0, hi = dof;
  for (int k = 0; k < 100; ++k) {
    const double mid = 0.5 * (lo + hi);
    (1.0 - ChiSquareUpperTail(mid, dof) < kMisfitPValue ? lo : hi) = mid;
  }
  e.solve->chi_square = hi * (1.0 + 1e-9);
  VerdictResult r = DecideVerdict(e);
  EXPECT_EQ(r.verdict, Verdict::kOk);
  EXPECT_THAT(All(r), HasSubstr("consistent with the white noise"));
  e.solve->chi_square = lo * (1.0 - 1e-9);
  r = DecideVerdict(e);
  EXPECT_EQ(r.verdict, Verdict::kOk);
  EXPECT_EQ(r.sigma_scale, 1.0);
  EXPECT_THAT(All(r), ::testing::Not(HasSubstr("consistent with the white noise")));
  e.solve->chi_square = 47.3;
  r = DecideVerdict(e);
  EXPECT_EQ(r.verdict, Verdict::kOk);
  EXPECT_EQ(r.sigma_scale, 1.0);
  EXPECT_THAT(All(r), HasSubstr("chi-square 47.3 for 105 degrees of freedom (a value this small has p = "));
  EXPECT_THAT(All(r), HasSubstr("the residuals are 0.67 times the white noise in use (RMS), so that noise is larger "
                                "than the data's"));
}

TEST(VerdictTest, AnEstimateBeyondTheGradesLimitFails) {
  VerdictEvidence e = Good();
  e.estimate.gyro.scale[0] = 1.086;  // the 360-degree session of issue 13: 2.086 read as 1 + k
  VerdictResult r = DecideVerdict(e);
  EXPECT_EQ(r.verdict, Verdict::kFailed);
  EXPECT_THAT(r.reasons[0], AllOf(HasSubstr("implausible for a nav unit"),
                                  HasSubstr("gyro_scale_x = 1.086e+06 ppm (limit 3000)")));
  // A parameter the campaign does not observe is marked so: its value is
  // whatever the solve drifted to, and the plan is what to fix.
  e.not_observed.push_back("gyro_scale_x: needs turns of the rotation series");
  EXPECT_THAT(DecideVerdict(e).reasons[0], HasSubstr("gyro_scale_x = 1.086e+06 ppm (limit 3000; not observed)"));
  e.not_observed.clear();
  // The same value is beyond any unit (the cap, 0.2); 0.15 is a consumer unit's.
  e.grade = UnitGrade::kConsumer;
  EXPECT_EQ(DecideVerdict(e).verdict, Verdict::kFailed);
  e.estimate.gyro.scale[0] = 0.15;
  EXPECT_EQ(DecideVerdict(e).verdict, Verdict::kOk);
  e.estimate.acc.bias[1] = std::nan("");
  EXPECT_EQ(DecideVerdict(e).verdict, Verdict::kFailed);
}

TEST(VerdictTest, AClosedFormMethodIsJudgedByPlausibilityAndTheDiagnosisOnly) {
  VerdictEvidence e = Good();
  e.solve.reset();
  VerdictResult r = DecideVerdict(e);
  EXPECT_EQ(r.verdict, Verdict::kOk);
  EXPECT_THAT(r.reasons, Contains(HasSubstr("closed-form method: no chi-square")));
  e.diagnosis.push_back("A5: measured heading 180 deg from plan.yaml:18 (up agrees within 1.2 deg)");
  r = DecideVerdict(e);
  EXPECT_EQ(r.verdict, Verdict::kFailed);
  EXPECT_EQ(r.reasons[0], "diagnosis: A5: measured heading 180 deg from plan.yaml:18 (up agrees within 1.2 deg)");
}

TEST(VerdictTest, ADiagnosisFindingFailsAndComesFirst) {
  VerdictEvidence e = Good();
  e.solve->chi_square = 13762.4;  // the heading typo: misfit by the chi-square alone
  e.diagnosis.push_back("A5: measured heading 178 deg from plan.yaml:18 (up agrees within 1.8 deg)");
  const VerdictResult r = DecideVerdict(e);
  EXPECT_EQ(r.verdict, Verdict::kFailed);
  EXPECT_THAT(r.reasons[0], HasSubstr("diagnosis: A5: measured heading"));
}

TEST(VerdictTest, WhatTheCampaignDoesNotObserveIsNamedNotJudged) {
  VerdictEvidence e = Good();
  e.not_observed.push_back("gyro_scale_x: needs turns of the rotation series");
  const VerdictResult r = DecideVerdict(e);
  EXPECT_EQ(r.verdict, Verdict::kOk);
  EXPECT_EQ(r.reasons.back(), "not observed: gyro_scale_x: needs turns of the rotation series");
}

// The extended terms a fit models (issue 16) are judged with the 21: an
// estimate beyond its grade's limit (PlausibleExtLimit, e.g. 0.1 m of
// lever arm for any grade) fails the run; one within passes; a group not
// modelled is not looked at, whatever its value.
TEST(VerdictTest, AnExtendedTermBeyondAnyUnitIsImplausible) {
  VerdictEvidence e = Good();
  e.extended_estimate.modelled = ExtGroupBit(ExtGroup::kAccLever) | ExtGroupBit(ExtGroup::kGyroGSens);
  e.extended_estimate.acc_lever_m(1, 0) = 0.02;
  e.extended_estimate.gyro_gsens(0, 1) = 1e-5;
  e.extended_estimate.time_offset_s = 5.0;  // not modelled
  EXPECT_EQ(DecideVerdict(e).verdict, Verdict::kOk);
  e.extended_estimate.acc_lever_m(2, 1) = 0.15;
  const VerdictResult r = DecideVerdict(e);
  EXPECT_EQ(r.verdict, Verdict::kFailed);
  EXPECT_THAT(r.reasons.front(), HasSubstr("acc_lever_z_m_y = 150 mm (limit 100)"));
}

// The g-sensitivity's limit follows the grade: the real Xsens log's
// largest, 560 deg/h/g (2.77e-4 rad/s per m/s^2, README "Beyond the 21
// parameters"), is ordinary for a consumer gyro (datasheets: up to about
// 0.1-0.2 (deg/s)/g = 360-720 deg/h/g; limit 30 x 0.1 capped at
// 1 (deg/s)/g = 3600 deg/h/g) and impossible for a navigation unit
// (limit 30 x 3 = 90 deg/h/g); a tactical MEMS's limit is 1080 deg/h/g.
TEST(VerdictTest, TheGSensitivityLimitFollowsTheGrade) {
  constexpr double kDegPerHourPerG = kDegToRad / 3600.0 / kStandardGravityMps2;
  VerdictEvidence e = Good();
  e.extended_estimate.modelled = ExtGroupBit(ExtGroup::kGyroGSens);
  e.extended_estimate.gyro_gsens(1, 0) = -560.0 * kDegPerHourPerG;
  e.grade = UnitGrade::kConsumer;
  const ExpectedMagnitudes consumer = GradeDefaults(UnitGrade::kConsumer).magnitudes;
  for (int i = 0; i < kNumParams; ++i) ParamRef(e.estimate, i) = consumer.ForParam(i);
  EXPECT_EQ(DecideVerdict(e).verdict, Verdict::kOk) << All(DecideVerdict(e));
  e.extended_estimate.gyro_gsens(1, 0) = -4000.0 * kDegPerHourPerG;  // beyond any gyro's 3600
  EXPECT_THAT(All(DecideVerdict(e)), HasSubstr("gyro_gsens_yx = -4000 dph/g (limit 3600)"));

  VerdictEvidence nav = Good();
  nav.extended_estimate.modelled = ExtGroupBit(ExtGroup::kGyroGSens);
  nav.extended_estimate.gyro_gsens(1, 0) = 80.0 * kDegPerHourPerG;
  EXPECT_EQ(DecideVerdict(nav).verdict, Verdict::kOk);
  nav.extended_estimate.gyro_gsens(1, 0) = -560.0 * kDegPerHourPerG;
  const VerdictResult r = DecideVerdict(nav);
  EXPECT_EQ(r.verdict, Verdict::kFailed);
  EXPECT_THAT(r.reasons.front(), HasSubstr("gyro_gsens_yx = -560 dph/g (limit 90)"));
  EXPECT_NEAR(PlausibleExtLimit(UnitGrade::kMems, ExtGroup::kGyroGSens) / kDegPerHourPerG, 1080.0, 1e-9);
}

// The pooled refit (calibrate --pooled) against the runs' own fits: the
// increase of the chi-square tested as a run's chi-square is, p below 1e-3
// a misfit, beyond 10 times the runs' own residuals (RMS) failed; the
// runs' own misfit divides the increase. Two runs, 105 dof each, 15 shared
// parameters: the pooled problem has 225 dof.
TEST(VerdictTest, PooledRunsThatDoNotShareScaleFactorsAreMisfitOrFailed) {
  const std::vector<VerdictEvidence> runs = {Good(), Good()};
  for (VerdictEvidence e : runs) ASSERT_EQ(DecideVerdict(e).verdict, Verdict::kOk);
  const auto pooled = [&](double runs_chi2, double increase) {
    std::vector<VerdictEvidence> pooled_runs = runs;
    for (VerdictEvidence& e : pooled_runs) {
      e.solve->chi_square = runs_chi2 + increase;
      e.solve->degrees_of_freedom = 225;
    }
    const SharingEvidence s = SharingTest(runs_chi2 + increase, 225, runs_chi2, 210);
    EXPECT_TRUE(s.tested);
    EXPECT_EQ(s.delta_degrees_of_freedom, 15);
    return DecidePooledVerdict(pooled_runs, s);
  };
  // Consistent: an increase of its 15 dof.
  VerdictResult r = pooled(210.0, 15.0);
  EXPECT_EQ(r.verdict, Verdict::kOk);
  EXPECT_EQ(r.sigma_scale, 1.0);
  EXPECT_THAT(r.reasons[0], HasSubstr("the runs share their scale factors and angles: pooling them raised the "
                                      "chi-square by 15.0 for 15 degrees of freedom (p = 0.45)"));
  // 60 for 15 (p = 2.5e-7): a misfit although the pooled chi-square, 270
  // for 225 (p = 0.02), alone would pass; sigmas scaled by sqrt(60 / 15).
  r = pooled(210.0, 60.0);
  EXPECT_EQ(r.verdict, Verdict::kMisfit);
  EXPECT_NEAR(r.sigma_scale, 2.0, 1e-12);
  EXPECT_THAT(r.reasons[0], HasSubstr("the runs do not share their scale factors and angles"));
  EXPECT_THAT(r.reasons[0], HasSubstr("different units, or the unit changed between the runs"));
  EXPECT_THAT(r.reasons[0], HasSubstr("use the per-run values"));
  EXPECT_THAT(FormatVerdict(r), HasSubstr("verdict: misfit (sigmas scaled by 2.00)\n  - the runs do not share"));
  // The same increase over runs whose own fits misfit by 4 in chi-square
  // per dof (840 for 210, itself a misfit): 15 over that scale, consistent.
  r = pooled(840.0, 60.0);
  EXPECT_THAT(r.reasons[0], HasSubstr("(15.0 over the runs' own misfit scale 4.00, p = 0.45)"));
  EXPECT_THAT(r.reasons[0], HasSubstr("the runs share"));
  // Two units (the break-it probe): 49685 for 15, 57.6 times: failed.
  r = pooled(240.0, 49685.0);
  EXPECT_EQ(r.verdict, Verdict::kFailed);
  EXPECT_THAT(r.reasons[0], HasSubstr("beyond 10"));
  EXPECT_THAT(r.reasons[0], HasSubstr("the pooled values are not to be trusted, use the per-run values"));
  // Just beyond 10 times (RMS) fails, just below is a misfit.
  EXPECT_EQ(pooled(210.0, 15.0 * 100.0 * 1.001).verdict, Verdict::kFailed);
  EXPECT_EQ(pooled(210.0, 15.0 * 100.0 * 0.999).verdict, Verdict::kMisfit);
}

// The pooled verdict is the worst of its runs' estimates judged as a run's
// is: an implausible bias of the second run fails it.
TEST(VerdictTest, PooledVerdictJudgesEveryRunsPooledEstimate) {
  std::vector<VerdictEvidence> runs = {Good(), Good()};
  runs[1].estimate.acc.bias.x() = 1.0;  // 1 m/s^2: beyond any nav unit
  const VerdictResult r = DecidePooledVerdict(runs, SharingTest(230.0, 225, 210.0, 210));
  EXPECT_EQ(r.verdict, Verdict::kFailed);
  EXPECT_THAT(All(r), HasSubstr("implausible for a nav unit"));
  EXPECT_THAT(r.reasons[0], HasSubstr("the runs share"));
}

}  // namespace
}  // namespace simucal
