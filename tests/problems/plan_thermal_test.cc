// Designing a thermal campaign (issue 17, "Plans"): plan evaluate's
// prediction of the thermal coefficients' sigmas for ramps against what
// calibrate --thermal_route joint reports, its refusal of a swing too small
// for the degree, and plan require's number of soak temperatures.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "problems/campaign_calibration.h"
#include "problems/plan_evaluate.h"
#include "problems/plan_thermal.h"
#include "problems/thermal_calibration.h"
#include "src/sim/simulator.h"
#include "tests/in_memory_campaign.h"
#include "tests/input_error.h"
#include "tests/test_campaigns.h"

namespace simucal {
namespace {

using ::testing::HasSubstr;
using testing_errors::ErrorOf;

UnitSpec NavUnit() {
  UnitSpec unit;
  unit.noise = Preset("nav").noise;
  unit.expected = Preset("nav").magnitudes;
  return unit;
}

// The tests' short bench: 10 s statics, 5 s turns, 2 s moves (298 s a run).
BenchSettings ShortBench() {
  return {DefaultPlan(), /*roughness_deg=*/1.5, /*static_s=*/10.0, /*turn_s=*/5.0, /*move_s=*/2.0};
}

// The ramps' prediction against calibrate --thermal_route joint on the
// campaign simulate writes with the same flags and --seed (the same table
// draw: the same set-up attitudes). Every one of the 84 coefficient sigmas;
// returns the worst ratio either way.
double WorstAgainstCalibrate(const ThermalPrediction& predicted, const Campaign& campaign) {
  CampaignCalibrationOptions co;
  ParseThermalDegree(std::to_string(predicted.thermal.degree), "--thermal_degree", &co.thermal);
  co.thermal.route = ThermalRoute::kJoint;
  const CampaignCalibration c = CalibrateCampaign(campaign, co);
  EXPECT_TRUE(c.report.thermal);
  if (!c.report.thermal) return 0.0;
  const ThermalReport& got = *c.report.thermal;
  EXPECT_EQ(got.route, "joint");
  EXPECT_DOUBLE_EQ(got.reference_c, predicted.thermal.reference_c);
  EXPECT_EQ(got.coefficients.size(), predicted.thermal.coefficients.size());
  double worst = 1.0;
  for (size_t k = 0; k < got.coefficients.size() && k < predicted.thermal.coefficients.size(); ++k) {
    EXPECT_TRUE(got.coefficients[k].sigma && predicted.thermal.coefficients[k].sigma) << k;
    if (!got.coefficients[k].sigma || !predicted.thermal.coefficients[k].sigma) continue;
    const double ratio = *predicted.thermal.coefficients[k].sigma / *got.coefficients[k].sigma;
    worst = std::max(worst, std::max(ratio, 1.0 / ratio));
  }
  return worst;
}

// The mechanism: two runs ramping across -40 .. +60 degC at 20 degC/min
// (--temperatures_c -40,60 --ramp_c_per_min 20,-20), a cubic. calibrate on
// the all but noise-free campaign of the same draw (campaign.yaml stating
// the unit's noise) linearises at the truth as the prediction does: the same
// joint thermal problem, so the sigmas agree to the solver's convergence
// at the truth (1e-3 is ten times the largest difference seen).
TEST(ThermalPlanRampTest, PredictionIsCalibratesCovarianceOfTheSameRamps) {
  const UnitSpec unit = NavUnit();
  EvaluateOptions eo;
  eo.seed = 31;
  const ThermalPrediction predicted = PredictRamps(ShortBench(), unit, eo, {-40.0, 60.0}, {20.0, -20.0}, 3);
  EXPECT_EQ(predicted.thermal.route, "joint");
  ASSERT_EQ(predicted.thermal.degree, 3);
  // The statics' temperatures: the ramps' first static ends 12.5 s in,
  // 4 degC along; they swing 96 degC.
  EXPECT_NEAR(predicted.low_c, -38.2, 0.1);
  EXPECT_NEAR(predicted.high_c, 58.2, 0.1);
  SimulatorOptions o = Ramps({-40.0, 60.0}, {20.0, -20.0}, "nav", 31);
  // Noise 1e-4 of the unit's (exactly none reads as saturated samples),
  // the parameters constant as the prediction's (noise-free statics with
  // moving parameters would read as motion).
  o.noise = NoiseSpec{};
  o.noise->arw_deg_sqrt_h = 1e-4 * unit.noise.arw_deg_sqrt_h;
  o.noise->vrw_mps_sqrt_h = 1e-4 * unit.noise.vrw_mps_sqrt_h;
  o.thermal_magnitude = 0.0;
  Campaign campaign = InMemory(Simulate(o));
  campaign.config.noise = unit.noise;
  const double worst = WorstAgainstCalibrate(predicted, campaign);
  EXPECT_LT(worst, 1.001);
  double spread = 1.0;
  for (double d : predicted.draw_spread) spread = std::max(spread, d);
  std::printf("two ramps, noise-free: predicted / reported sigma within a factor %.5f; over %d table draws a "
              "coefficient's sigma moves by up to a factor %.3g\n",
              worst, predicted.table_draws, spread);
  EXPECT_EQ(predicted.table_draws, kThermalTableDraws);
  // This design is marginal (84 coefficients from two ramps): the sigmas
  // depend on the realised set-up attitudes by factors (4 to 10 seen).
  EXPECT_GT(spread, 2.0);
}

// A campaign with noise: five runs from -40, -15, 10, 35, 60 degC ramping
// at 2 degC/min (each run's statics span 10 degC). calibrate's covariance
// is taken at the noisy estimate, which moves the Jacobian by ~1e-4
// relative here (scale factors and angles off by 1e-6 .. 1e-5, attitudes by
// arcseconds; seen: 7e-4 at most); 2 % tolerates that 20 times over. Its
// sigmas hardly depend on the table draw (spread within 5 %).
TEST(ThermalPlanRampTest, PredictedSigmasMatchCalibrateOnNoisyRamps) {
  const UnitSpec unit = NavUnit();
  EvaluateOptions eo;
  eo.seed = 31;
  const std::vector<double> start = {-40.0, -15.0, 10.0, 35.0, 60.0};
  const ThermalPrediction predicted = PredictRamps(ShortBench(), unit, eo, start, {2.0}, 3);
  const double worst = WorstAgainstCalibrate(predicted, InMemory(Simulate(Ramps(start, {2.0}, "nav", 31))));
  EXPECT_LT(worst, 1.02);
  double spread = 1.0;
  for (double d : predicted.draw_spread) spread = std::max(spread, d);
  EXPECT_LT(spread, 1.05);
  std::printf("five ramps at 2 degC/min: plan evaluate within a factor %.5f of calibrate's sigmas; table draws "
              "move them by up to %.3g\n", worst, spread);
}

// A ramp whose swing cannot support the degree is refused with calibrate's
// reason: one run at 25 degC ramping at 0.01 degC/min swings 0.05 degC in
// its 298 s, within the 0.25 degC resolution of the simulator's 0.05 degC
// thermometer (5 sigma): a constant temperature. Two runs soaked (ramp 0)
// hold a line, not a cubic.
TEST(ThermalPlanRampTest, SwingTooSmallForTheDegreeIsRefused) {
  const UnitSpec unit = NavUnit();
  const std::string flat = ErrorOf([&] { PredictRamps(ShortBench(), unit, EvaluateOptions{}, {25.0}, {0.01}, 1); });
  EXPECT_THAT(flat, HasSubstr("the temperature is constant over the runs")) << flat;
  EXPECT_THAT(flat, HasSubstr("supports degree 0 only")) << flat;
  const std::string two =
      ErrorOf([&] { PredictRamps(ShortBench(), unit, EvaluateOptions{}, {-40.0, 60.0}, {0.0}, 3); });
  EXPECT_THAT(two, HasSubstr("a polynomial of degree 3 needs 4 distinct temperatures, the runs have 2")) << two;
  EXPECT_THAT(two, HasSubstr("supports degree 1 at most")) << two;
}

// plan require --temperatures_c LOW,HIGH --thermal_degree 1: every soak
// measures the 21 with the same covariance C (the plan's CRB), so the
// weighted fit of a line is per parameter the ordinary one, and the sigma
// of p(T) is largest at the range's ends: sigma_run^2 (1/N + (R/2)^2 / Sxx),
// Sxx = R^2 N (N + 1) / (12 (N - 1)) for N soaks evenly over R, i.e.
// sigma_run sqrt((4N - 2) / (N (N + 1))). With targets f sigma_run the
// answer is the smallest N with (4N - 2) / (N (N + 1)) <= f^2, exactly.
TEST(ThermalPlanRequireTest, SmallestNumberOfSoaksForALine) {
  const RunReport crb = SoakCrb(ShortBench(), NavUnit(), EvaluateOptions{});
  const int acc_bias_x = 0, gyro_scale_z = 14;
  const double sigma_acc = *crb.parameters[acc_bias_x].sigma, sigma_gyro = *crb.parameters[gyro_scale_z].sigma;
  for (const double f : {0.9, 0.6, 0.45}) {
    TargetSpec target;
    target.sigma[acc_bias_x] = f * sigma_acc;
    target.sigma[gyro_scale_z] = 1.2 * f * sigma_gyro;  // looser: acc_bias_x binds
    int expected = 2;
    while ((4.0 * expected - 2.0) / (expected * (expected + 1.0)) > f * f) ++expected;
    const TemperatureRequirement r = RequireTemperatures(crb, target, -40.0, 60.0, 1);
    ASSERT_TRUE(r.feasible) << f << " " << r.why_not;
    EXPECT_EQ(r.soaks, expected) << f;
    EXPECT_LE(r.check.ratio, 1.0);
    EXPECT_EQ(r.check.param, acc_bias_x);
    EXPECT_TRUE(r.check.at_c == -40.0 || r.check.at_c == 60.0) << r.check.at_c;
    const double n = r.soaks;
    EXPECT_NEAR(r.check.ratio, std::sqrt((4.0 * n - 2.0) / (n * (n + 1.0))) / f, 1e-6);
    if (r.soaks > 2) EXPECT_GT(r.fewer.ratio, 1.0) << f;
    const std::string text = FormatTemperatureRequirement(r, target);
    EXPECT_THAT(text, HasSubstr("soaks: at least " + std::to_string(expected))) << text;
    EXPECT_THAT(text, HasSubstr("meets the targets")) << text;
    if (r.soaks > 2) EXPECT_THAT(text, HasSubstr("misses them")) << text;
    std::printf("target %.2f sigma_run: %d soaks (worst sigma/target %.4f; %d soaks %.4f)\n", f, r.soaks,
                r.check.ratio, r.soaks - 1, r.fewer.ratio);
  }
}

// A cubic needs four temperatures: with a loose target the answer is 4 and
// one fewer is refused with the reason; with a target no number of soaks
// up to the cap meets, the answer says so and names the parameter.
TEST(ThermalPlanRequireTest, FewestForTheDegreeAndTheCap) {
  const RunReport crb = SoakCrb(ShortBench(), NavUnit(), EvaluateOptions{});
  TargetSpec loose;
  loose.sigma[9] = 100.0 * *crb.parameters[9].sigma;  // gyro_bias_x
  const TemperatureRequirement r = RequireTemperatures(crb, loose, -40.0, 60.0, 3);
  ASSERT_TRUE(r.feasible);
  EXPECT_EQ(r.soaks, 4);
  EXPECT_THAT(FormatTemperatureRequirement(r, loose),
              HasSubstr("3 soaks: refused, a polynomial of degree 3 needs 4 distinct temperatures"));
  TargetSpec tight;
  tight.sigma[9] = 0.1 * *crb.parameters[9].sigma;  // needs ~100 soaks (sigma of a mean ~ sigma_run / sqrt(N))
  const TemperatureRequirement no = RequireTemperatures(crb, tight, -40.0, 60.0, 3);
  EXPECT_FALSE(no.feasible);
  EXPECT_THAT(no.why_not, HasSubstr("gyro_bias_x")) << no.why_not;
  EXPECT_THAT(FormatTemperatureRequirement(no, tight), HasSubstr("cannot meet the targets with up to 50 soaks"));
}

}  // namespace
}  // namespace simucal
