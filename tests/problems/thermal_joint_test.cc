// The joint thermal problem (issue 17): temperature drifting inside a run
// (ramps), each static and turn at its own temperature in one problem over
// all runs; the degree per parameter group; the gyro biases' rate term; the
// simulator's temperature profiles.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "problems/campaign_calibration.h"
#include "problems/plan_evaluate.h"
#include "problems/plan_thermal.h"
#include "problems/thermal_calibration.h"
#include "src/model/thermal.h"
#include "src/sim/simulator.h"
#include "tests/in_memory_campaign.h"
#include "tests/input_error.h"
#include "tests/test_campaigns.h"

namespace simucal {
namespace {

using ::testing::HasSubstr;
using testing_errors::ErrorOf;

CampaignCalibrationOptions Thermal(const std::string& degree, ThermalRoute route = ThermalRoute::kAuto) {
  CampaignCalibrationOptions o;
  ParseThermalDegree(degree, "--thermal_degree", &o.thermal);
  o.thermal.route = route;
  return o;
}

struct ZStats {
  double max_z = 0.0, rms_z = 0.0;
  int n = 0;
};

// Every modelled coefficient against the truth's polynomials about the
// fit's T0: each within 4.5 sigma (for ~84 coefficients a 4.5-sigma
// excursion has probability 6e-4 if the sigmas are right).
ZStats ExpectWithinSigmas(const ThermalReport& th, const ThermalParams& truth_given, const std::string& label) {
  const ThermalParams truth = truth_given.About(th.reference_c);
  ZStats out;
  double sum = 0.0;
  for (int i = 0; i < kNumParams; ++i) {
    for (int k = 0; k <= th.degree; ++k) {
      const ParamEstimate& e = th.coefficients[th.Index(i, k)];
      if (!e.sigma) continue;
      const double t = ParamValue(k == 0 ? truth.p0 : truth.tc[k - 1], i);
      const double z = (e.value - t) / *e.sigma;
      EXPECT_LT(std::abs(z), 4.5) << label << " " << ThermalCoefficientName(i, k) << " " << e.value << " truth " << t
                                  << " sigma " << *e.sigma;
      out.max_z = std::max(out.max_z, std::abs(z));
      sum += z * z;
      ++out.n;
    }
  }
  out.rms_z = std::sqrt(sum / std::max(out.n, 1));
  return out;
}

// The drift inside a run: two runs ramping across -40 .. +60 degC
// (up at 20 degC/min from -40, down from +60), a cubic in every parameter
// from the two runs alone. The runs' route cannot (two run temperatures
// support a line); the joint problem takes each static and turn at its own
// temperature. Every one of the 84 coefficients within 4.5 sigma of the
// truth, the RMS of the z-scores that of 84 unit normals (within [0.6,
// 1.4] unless the sigmas are off), the chi-square of the whole problem
// within its degrees of freedom (the model is the truth's).
// A MEMS unit's gyro scale factors and axis angles as cubics from ramps
// are not trusted (ThermalCampaignVerdict): the campaign fails with the
// reason, whatever its estimates (seed 31 happens to hold them within
// their sigmas).
void ExpectRampCampaign(const std::string& preset, uint64_t seed) {
  const SimulatedCampaign sim = Simulate(Ramps({-40.0, 60.0}, {20.0, -20.0}, preset, seed));
  ASSERT_TRUE(sim.thermal);
  const CampaignCalibration c = CalibrateCampaign(InMemory(sim), Thermal("3"));
  ASSERT_TRUE(c.report.thermal);
  const ThermalReport& th = *c.report.thermal;
  EXPECT_EQ(th.route, "joint");
  ASSERT_EQ(th.degree, 3);
  const ZStats z = ExpectWithinSigmas(th, *sim.thermal, preset);
  EXPECT_EQ(z.n, 84);
  std::printf("%s ramps: %d coefficients, max |z| %.2f, RMS z %.2f, chi-square %.1f for %d dof\n", preset.c_str(), z.n,
              z.max_z, z.rms_z, th.chi_square, th.degrees_of_freedom);
  EXPECT_GT(z.rms_z, 0.6);
  EXPECT_LT(z.rms_z, 1.4);
  EXPECT_GT(th.p_value, 1e-3);
  // The runs misfit their own constant parameters; the campaign's verdict is the thermal problem's.
  ASSERT_TRUE(c.report.verdict);
  if (preset == "mems") {
    EXPECT_EQ(*c.report.verdict, Verdict::kFailed);
    std::string notes;
    for (const std::string& n : th.notes) notes += n + "\n";
    EXPECT_THAT(notes, HasSubstr("failed: the gyro scale factors and axis angles of a mems unit to degree 3")) << notes;
  } else {
    EXPECT_EQ(*c.report.verdict, Verdict::kOk);
  }
  const nlohmann::json j = nlohmann::json::parse(ReportJsonText(c.report));
  EXPECT_EQ(j["thermal"]["route"], "joint");
  const Report back = ParseReportJson(ReportJsonText(c.report), "REPORT.json");
  ASSERT_TRUE(back.thermal);
  EXPECT_EQ(back.thermal->route, "joint");
}

TEST(ThermalJointTest, MemsRampsWithinTheirSigmas) { ExpectRampCampaign("mems", 31); }

TEST(ThermalJointTest, NavRampsWithinTheirSigmas) { ExpectRampCampaign("nav", 31); }

// Never a confident wrong answer on the joint route either: the runs of a
// ramp campaign misfit their constant parameters by design, so the
// campaign's verdict is the thermal problem's, but a gross input error the
// runs' diagnosis finds (here gyro columns x and y swapped in one run's
// log) still fails the campaign, with the diagnosis among the thermal
// notes, however well the thermal problem then fits.
TEST(ThermalJointTest, ADiagnosedInputErrorFailsTheCampaign) {
  const SimulatedCampaign sim = Simulate(Ramps({-40.0, 60.0}, {20.0, -20.0}, "nav", 31));
  Campaign campaign = InMemory(sim);
  for (std::array<double, 6>& v : campaign.runs[1].log.v) std::swap(v[0], v[1]);  // gyro x, y
  const CampaignCalibration c = CalibrateCampaign(campaign, Thermal("3"));
  ASSERT_TRUE(c.report.thermal);
  ASSERT_TRUE(c.report.verdict);
  EXPECT_EQ(*c.report.verdict, Verdict::kFailed);
  std::string notes;
  for (const std::string& n : c.report.thermal->notes) notes += n + "\n";
  EXPECT_THAT(notes, HasSubstr("failed: run run02 diagnosis: ")) << notes;
  EXPECT_THAT(notes, HasSubstr("swapped")) << notes;
}

// One run alone, ramping -40 .. +60 degC at 20 degC/min: its statics at
// ~30 temperatures hold a cubic of every parameter (the runs' route refuses
// a single run as a constant temperature). Nav grade: a MEMS unit's
// accelerometer biases move by more than the statics' level check within
// one 10 s static at this rate (3.3 degC), which then refuses the static.
TEST(ThermalJointTest, OneRampingRunHoldsACubic) {
  const SimulatedCampaign sim = Simulate(Ramps({-40.0}, {20.0}, "nav", 8));
  const CampaignCalibration c = CalibrateCampaign(InMemory(sim), Thermal("3"));
  ASSERT_TRUE(c.report.thermal);
  const ZStats z = ExpectWithinSigmas(*c.report.thermal, *sim.thermal, "one run");
  EXPECT_EQ(z.n, 84);
  std::printf("one ramping run: max |z| %.2f, RMS z %.2f\n", z.max_z, z.rms_z);
  EXPECT_LT(z.rms_z, 1.4);
}

// Soaks (no drift): the runs' route and the joint route estimate the same
// coefficients from the same data. To first order they are the same
// estimator (eliminating each run's attitudes from the joint problem
// leaves the runs' route: problems/thermal_calibration.h), so they agree
// far inside their sigmas: the difference of each coefficient within 0.2
// of its sigma, and the sigmas within 10 % (what is left: the turns'
// linearisation at each run's own estimate against the polynomials').
TEST(ThermalJointTest, SoaksAgreeWithTheRunsRoute) {
  SimulatorOptions o = ShortRate(17, "mems");
  o.runs = 5;
  o.temperatures_c = {-40.0, -15.0, 10.0, 35.0, 60.0};
  o.spread_bias = o.spread_other = 0.0;
  const Campaign campaign = InMemory(Simulate(o));
  const CampaignCalibration runs = CalibrateCampaign(campaign, Thermal("3", ThermalRoute::kRuns));
  const CampaignCalibration joint = CalibrateCampaign(campaign, Thermal("3", ThermalRoute::kJoint));
  const ThermalReport& a = *runs.report.thermal;
  const ThermalReport& b = *joint.report.thermal;
  EXPECT_EQ(a.route, "runs");
  EXPECT_EQ(b.route, "joint");
  ASSERT_EQ(a.coefficients.size(), b.coefficients.size());
  EXPECT_EQ(a.reference_c, b.reference_c);
  double worst_d = 0.0, worst_ratio = 1.0;
  for (size_t k = 0; k < a.coefficients.size(); ++k) {
    ASSERT_TRUE(a.coefficients[k].sigma && b.coefficients[k].sigma);
    const double d = (b.coefficients[k].value - a.coefficients[k].value) / *a.coefficients[k].sigma;
    const double ratio = *b.coefficients[k].sigma / *a.coefficients[k].sigma;
    EXPECT_LT(std::abs(d), 0.2) << k;
    EXPECT_NEAR(ratio, 1.0, 0.1) << k;
    worst_d = std::max(worst_d, std::abs(d));
    worst_ratio = std::max(worst_ratio, std::max(ratio, 1.0 / ratio));
  }
  std::printf("soaks, runs vs joint route: max |difference| / sigma %.3f, sigma ratio within %.3f\n", worst_d,
              worst_ratio);
}

// A degree per group: the named groups at theirs, "other" the rest; the
// coefficients above a group's degree not modelled. auto per group on a
// unit whose polynomials are linear keeps degree 1 for every group.
TEST(ThermalGroupsTest, DegreePerGroupAndAutoPerGroup) {
  ThermalOptions o;
  ParseThermalDegree("acc_bias=3,gyro_bias=auto,other=1", "--thermal_degree", &o);
  ASSERT_TRUE(o.group_degree);
  EXPECT_EQ(o.degree, 3);
  EXPECT_TRUE(o.auto_degree);
  EXPECT_EQ((*o.group_degree)[static_cast<int>(ThermalGroup::kAccBias)], 3);
  EXPECT_EQ((*o.group_degree)[static_cast<int>(ThermalGroup::kGyroBias)], -1);
  EXPECT_EQ((*o.group_degree)[static_cast<int>(ThermalGroup::kGyroMisalign)], 1);
  EXPECT_THAT(ErrorOf([&] { ParseThermalDegree("acc_bais=3", "--thermal_degree", &o); }),
              HasSubstr("unknown group 'acc_bais'"));
  EXPECT_THAT(ErrorOf([&] { ParseThermalDegree("acc_bias=4", "--thermal_degree", &o); }),
              HasSubstr("must be 0, 1, 2, 3 or auto"));

  SimulatorOptions sim_o = ShortRate(5, "mems");
  sim_o.runs = 5;
  sim_o.temperatures_c = {-40.0, -15.0, 10.0, 35.0, 60.0};
  sim_o.spread_bias = sim_o.spread_other = 0.0;
  sim_o.thermal_degree = 1;
  const SimulatedCampaign sim = Simulate(sim_o);
  const CampaignCalibration fixed = CalibrateCampaign(InMemory(sim), Thermal("acc_bias=3,gyro_bias=3,other=1"));
  const ThermalReport& th = *fixed.report.thermal;
  ASSERT_EQ(th.group_degree.size(), 6u);
  EXPECT_EQ(th.degree, 3);
  EXPECT_TRUE(th.coefficients[th.Index(0, 3)].sigma);                  // acc_bias_x_tc3
  EXPECT_FALSE(th.coefficients[th.Index(3, 2)].sigma);                 // acc_scale_x_tc2: not modelled
  EXPECT_EQ(th.coefficients[th.Index(3, 2)].value, 0.0);
  EXPECT_THAT(th.coefficients[th.Index(3, 2)].reason, HasSubstr("not modelled: group acc_scale at degree 1"));
  const ZStats z = ExpectWithinSigmas(th, *sim.thermal, "groups");
  EXPECT_EQ(z.n, 6 * 4 + 15 * 2);
  const Report back = ParseReportJson(ReportJsonText(fixed.report), "REPORT.json");
  EXPECT_EQ(back.thermal->group_degree, th.group_degree);

  const CampaignCalibration chosen = CalibrateCampaign(InMemory(sim), Thermal("acc_bias=auto,gyro_bias=auto,other=auto"));
  const ThermalReport& ch = *chosen.report.thermal;
  ASSERT_EQ(ch.group_degree.size(), 6u);
  for (int g = 0; g < kNumThermalGroups; ++g) EXPECT_EQ(ch.group_degree[g], 1) << ThermalGroupName(kThermalGroups[g]);
  EXPECT_THAT(chosen.text, HasSubstr("gyro_bias=auto:"));
}

// The thermal-gradient term of a FOG: gyro biases moving by
// gyro_bias_i_tdot dT/dt. A nav-grade unit ramped up and down at 20
// degC/min (two rates, so the term is not the bias again), 0.05 deg/h per
// degC/min true 1-sigma: the three terms within 4.5 sigma of the truth,
// with the polynomials.
TEST(ThermalRateTest, GyroBiasRateTermFromRampsUpAndDown) {
  SimulatorOptions o = Ramps({-40.0, 60.0}, {20.0, -20.0}, "nav", 12);
  o.gyro_bias_tdot = 0.05 * kDegToRad / 3600.0 * 60.0;  // 0.05 deg/h per degC/min in rad/s per degC/s
  const SimulatedCampaign sim = Simulate(o);
  ASSERT_NE(sim.thermal->gyro_bias_tdot, Vec3<double>::Zero());
  CampaignCalibrationOptions opt = Thermal("3");
  opt.thermal.gyro_bias_tdot = true;
  const CampaignCalibration c = CalibrateCampaign(InMemory(sim), opt);
  const ThermalReport& th = *c.report.thermal;
  ASSERT_EQ(th.gyro_bias_tdot.size(), 3u);
  for (int a = 0; a < 3; ++a) {
    ASSERT_TRUE(th.gyro_bias_tdot[a].sigma);
    const double z = (th.gyro_bias_tdot[a].value - sim.thermal->gyro_bias_tdot[a]) / *th.gyro_bias_tdot[a].sigma;
    EXPECT_LT(std::abs(z), 4.5) << a;
    // Resolved: the truth is many sigmas from zero.
    EXPECT_GT(std::abs(sim.thermal->gyro_bias_tdot[a]) / *th.gyro_bias_tdot[a].sigma, 3.0) << a;
    std::printf("gyro_bias_%c_tdot: %.4g +- %.2g deg/h per degC/min, truth %.4g (z %.2f)\n", "xyz"[a],
                th.gyro_bias_tdot[a].value * 3600.0 / kDegToRad / 60.0,
                *th.gyro_bias_tdot[a].sigma * 3600.0 / kDegToRad / 60.0,
                sim.thermal->gyro_bias_tdot[a] * 3600.0 / kDegToRad / 60.0, z);
  }
  ExpectWithinSigmas(th, *sim.thermal, "with tdot");
  const nlohmann::json j = nlohmann::json::parse(ReportJsonText(c.report));
  EXPECT_TRUE(j["thermal"]["parameters"]["gyro_bias_z_tdot"]["sigma"].is_number());
  const Report back = ParseReportJson(ReportJsonText(c.report), "REPORT.json");
  ASSERT_EQ(back.thermal->gyro_bias_tdot.size(), 3u);
  EXPECT_EQ(back.thermal->Values().gyro_bias_tdot, th.Values().gyro_bias_tdot);
}

// Refusals of the rate term: soaks have no rate; one ramp has one rate,
// where the term is a constant bias.
TEST(ThermalRateTest, RefusedWithoutTemperatureRates) {
  SimulatorOptions soaks = ShortRate(3, "nav");
  soaks.runs = 3;
  soaks.temperatures_c = {-20.0, 10.0, 40.0};
  soaks.spread_bias = soaks.spread_other = 0.0;
  CampaignCalibrationOptions opt = Thermal("1");
  opt.thermal.gyro_bias_tdot = true;
  EXPECT_THAT(ErrorOf([&] { CalibrateCampaign(InMemory(Simulate(soaks)), opt); }),
              HasSubstr("the temperature does not change inside any run (soaks"));
  EXPECT_THAT(ErrorOf([&] { CalibrateCampaign(InMemory(Simulate(Ramps({-20.0}, {10.0}, "nav", 3))), opt); }),
              HasSubstr("every static changes temperature at the same rate"));
}

// The simulator's profiles: a second-order chamber's first swing past the
// target is the stated overshoot of the step (at w t = pi); a first-order
// thermometer on a ramp R lags by R tau once settled.
TEST(TemperatureProfileTest, OvershootAndThermometerLag) {
  SimulatorOptions o = ShortRate(1, "mems");
  o.temperatures_c = {25.0};
  o.settle_from_c = -15.0;  // a step of +40 degC
  o.settle_tau_s = 100.0;
  o.overshoot = 0.2;
  double peak = -1e300;
  for (double t = 0.0; t < 1000.0; t += 0.5) peak = std::max(peak, SensorTemperatureAt(o, 0, t).temp_c);
  EXPECT_NEAR(peak - 25.0, 0.2 * 40.0, 0.01);  // sampled every 0.5 s near a flat peak
  // The rate is the derivative of the temperature (central difference, error ~ h^2 T''' ).
  const double h = 1e-3;
  for (double t : {5.0, 50.0, 200.0}) {
    const double numeric = (SensorTemperatureAt(o, 0, t + h).temp_c - SensorTemperatureAt(o, 0, t - h).temp_c) / (2 * h);
    EXPECT_NEAR(SensorTemperatureAt(o, 0, t).rate_c_per_s, numeric, 1e-6);
  }

  SimulatorOptions r = Ramps({0.0}, {30.0}, "mems", 2);  // 0.5 degC/s
  r.thermometer_noise_c = 0.0;
  r.thermometer_lag_s = 20.0;
  const SimulatedCampaign sim = Simulate(r);
  const ImuLog& log = sim.runs[0].log;
  const size_t last = log.size() - 1;
  const double t_s = log.t[last] - log.t[0];  // 298 s: 15 lags, settled to e^-15
  EXPECT_NEAR(log.temp_gyro_c[last], 0.5 * t_s - 0.5 * 20.0, 1e-3);
}

// plan evaluate --temperatures_c: two soaks, a line: the slope is the
// difference of the two runs over their distance, so its sigma is exactly
// sqrt(2) sigma_run / dT for each parameter (sigma_run the plan's joint
// CRB); and on five soaks the prediction is the sigma calibrate reports on
// a simulated campaign of the same bench within 10 % (the covariance at
// the estimate against the truth's; the same noise levels).
TEST(ThermalPlanTest, PredictedCoefficientSigmas) {
  UnitSpec unit;
  unit.noise = Preset("nav").noise;
  unit.expected = Preset("nav").magnitudes;
  BenchSettings bench;
  bench.static_s = 10.0;
  bench.turn_s = 5.0;
  bench.move_s = 2.0;
  EvaluateOptions eo;
  eo.cf_trials = 4;
  const MethodPrediction crb = PredictJoint(bench, unit, eo);
  const RunReport soak = SoakCrb(bench, unit, eo);
  const ThermalReport line = PredictSoaks(soak, {-20.0, 40.0}, 1).thermal;
  for (int i = 0; i < kNumParams; ++i) {
    ASSERT_TRUE(line.coefficients[line.Index(i, 1)].sigma) << i;
    EXPECT_NEAR(*line.coefficients[line.Index(i, 1)].sigma, std::sqrt(2.0) * crb.params[i].noise / 60.0,
                1e-6 * crb.params[i].noise)
        << ParamTable()[i].name;
  }
  const std::vector<double> temps = {-40.0, -15.0, 10.0, 35.0, 60.0};
  const ThermalReport predicted = PredictSoaks(soak, temps, 3).thermal;
  SimulatorOptions o = ShortRate(17, "nav");
  o.runs = 5;
  o.temperatures_c = temps;
  o.spread_bias = o.spread_other = 0.0;
  const CampaignCalibration c = CalibrateCampaign(InMemory(Simulate(o)), Thermal("3", ThermalRoute::kRuns));
  const ThermalReport& got = *c.report.thermal;
  ASSERT_EQ(got.coefficients.size(), predicted.coefficients.size());
  double worst = 1.0;
  for (size_t k = 0; k < got.coefficients.size(); ++k) {
    ASSERT_TRUE(got.coefficients[k].sigma && predicted.coefficients[k].sigma) << k;
    const double ratio = *predicted.coefficients[k].sigma / *got.coefficients[k].sigma;
    EXPECT_NEAR(ratio, 1.0, 0.1) << k;
    worst = std::max(worst, std::max(ratio, 1.0 / ratio));
  }
  std::printf("plan evaluate --temperatures_c: predicted / reported sigma within a factor %.3f\n", worst);
}

}  // namespace
}  // namespace simucal
