// The thermal calibration (issue 17): the model's polynomials, the fit over
// a campaign's runs against simulated truth, and its refusals.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "problems/campaign_calibration.h"
#include "problems/plan_thermal.h"
#include "problems/thermal_calibration.h"
#include "src/data/sensor_units.h"
#include "src/report/export.h"
#include "src/model/thermal.h"
#include "src/sim/simulator.h"
#include "tests/in_memory_campaign.h"
#include "tests/input_error.h"
#include "tests/test_campaigns.h"

namespace simucal {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using testing_errors::ErrorOf;

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  size_t start = 0;
  for (size_t end; (end = text.find('\n', start)) != std::string::npos; start = end + 1) {
    out.push_back(text.substr(start, end - start));
  }
  return out;
}

std::vector<double> Numbers(const std::string& csv_line) {
  std::vector<double> out;
  size_t start = 0;
  while (start <= csv_line.size()) {
    const size_t end = std::min(csv_line.find(',', start), csv_line.size());
    out.push_back(std::stod(csv_line.substr(start, end - start)));
    start = end + 1;
  }
  return out;
}

// Short soaks (tests/test_campaigns.h ShortRate: 20 Hz, 10 s statics, 5 s
// turns), one run a temperature, no run-to-run spread: each run's truth is
// then the unit's polynomials at its temperature.
SimulatorOptions Soaks(const std::vector<double>& temps_c, const std::string& preset, uint64_t seed) {
  SimulatorOptions o = ShortRate(seed, preset);
  o.runs = static_cast<int>(temps_c.size());
  o.temperatures_c = temps_c;
  o.spread_bias = 0.0;
  o.spread_other = 0.0;
  return o;
}

CampaignCalibrationOptions Thermal(int degree, bool auto_degree = false) {
  CampaignCalibrationOptions o;
  o.thermal.degree = degree;
  o.thermal.auto_degree = auto_degree;
  return o;
}

TEST(ThermalModelTest, PolynomialAndItsReExpansion) {
  ThermalParams th;
  th.reference_c = 20.0;
  th.degree = 3;
  th.p0.acc.bias[0] = 1e-3;
  th.tc[0].acc.bias[0] = 2e-5;
  th.tc[1].acc.bias[0] = -3e-7;
  th.tc[2].acc.bias[0] = 4e-9;
  th.tc[0].gyro.scale[2] = 1e-6;
  const double dt = -45.0;  // at -25 degC
  EXPECT_DOUBLE_EQ(th.At(-25.0).acc.bias[0], 1e-3 + 2e-5 * dt - 3e-7 * dt * dt + 4e-9 * dt * dt * dt);
  EXPECT_DOUBLE_EQ(th.At(-25.0).gyro.scale[2], 1e-6 * dt);
  // About another T0 the same polynomials: equal values everywhere (to rounding).
  const ThermalParams moved = th.About(-7.0);
  EXPECT_EQ(moved.reference_c, -7.0);
  for (double t : {-40.0, -7.0, 0.0, 33.0, 60.0}) {
    EXPECT_NEAR(moved.At(t).acc.bias[0], th.At(t).acc.bias[0], 1e-17);
    EXPECT_NEAR(moved.At(t).gyro.scale[2], th.At(t).gyro.scale[2], 1e-19);
  }
  EXPECT_EQ(ThermalCoefficientName(0, 0), "acc_bias_x");
  EXPECT_EQ(ThermalCoefficientName(20, 3), "gyro_misalign_zy_tc3");
  EXPECT_EQ(ThermalReferenceC({-40, -15, 10, 35, 61}), 10.0);  // the mean 10.2, rounded
}

// Reports whose estimates lie on known lines: the fit gives the lines
// exactly and a chi-square of zero; the sigma of a slope from n runs of
// sigma s at dT_r is s / sqrt(sum dT_r^2) (about the mean temperature T0).
TEST(ThermalFitTest, RecoversExactPolynomialsWithTheirSigmas) {
  std::vector<RunReport> runs;
  std::vector<ThermalRunTemperature> temps;
  const std::vector<double> t_c = {-20.0, 0.0, 20.0, 40.0};  // T0 = 10
  for (size_t r = 0; r < t_c.size(); ++r) {
    RunReport rr;
    rr.name = "run" + std::to_string(r);
    rr.correlation.assign(kNumParams * kNumParams, 0.0);
    for (int i = 0; i < kNumParams; ++i) {
      rr.correlation[i * kNumParams + i] = 1.0;
      rr.parameters[i].value = 1e-4 * (i + 1) + 1e-6 * (i - 10) * (t_c[r] - 10.0);
      rr.parameters[i].has_sigma = true;
      rr.parameters[i].sigma = 1e-5;
    }
    runs.push_back(rr);
    temps.push_back({rr.name, t_c[r], t_c[r], "test", 0.0});
  }
  const ThermalReport th = FitThermal(runs, temps, 1);
  EXPECT_EQ(th.reference_c, 10.0);
  EXPECT_NEAR(th.chi_square, 0.0, 1e-12);
  EXPECT_EQ(th.degrees_of_freedom, kNumParams * (4 - 2));
  const double sum_dt2 = 30.0 * 30.0 + 10.0 * 10.0 + 10.0 * 10.0 + 30.0 * 30.0;
  for (int i = 0; i < kNumParams; ++i) {
    EXPECT_NEAR(th.coefficients[th.Index(i, 0)].value, 1e-4 * (i + 1), 1e-15);
    EXPECT_NEAR(th.coefficients[th.Index(i, 1)].value, 1e-6 * (i - 10), 1e-16);
    EXPECT_NEAR(*th.coefficients[th.Index(i, 0)].sigma, 1e-5 / 2.0, 1e-15);
    EXPECT_NEAR(*th.coefficients[th.Index(i, 1)].sigma, 1e-5 / std::sqrt(sum_dt2), 1e-16);
  }
}

// The claim: a five-temperature campaign, -40 to +60 degC, every
// coefficient of a cubic in every parameter within 4.5 sigma of the truth.
// With 84 coefficients a 4.5-sigma excursion has probability 6e-4 for the
// whole set if the sigmas are right; the RMS of the z-scores is that of 84
// (correlated) unit normals, within [0.6, 1.4] unless the sigmas are off.
void ExpectCoefficientsWithinTheirSigmas(const std::string& preset, uint64_t seed) {
  const SimulatedCampaign sim = Simulate(Soaks({-40.0, -15.0, 10.0, 35.0, 60.0}, preset, seed));
  ASSERT_TRUE(sim.thermal);
  const CampaignCalibration c = CalibrateCampaign(InMemory(sim), Thermal(3));
  ASSERT_TRUE(c.report.thermal);
  const ThermalReport& th = *c.report.thermal;
  EXPECT_EQ(th.reference_c, 10.0);
  ASSERT_EQ(th.degree, 3);
  const ThermalParams truth = sim.thermal->About(th.reference_c);
  double max_z = 0.0, sum_z2 = 0.0;
  int n = 0;
  for (int i = 0; i < kNumParams; ++i) {
    for (int k = 0; k <= 3; ++k) {
      const ParamEstimate& e = th.coefficients[th.Index(i, k)];
      ASSERT_TRUE(e.sigma) << ThermalCoefficientName(i, k);
      const double t = ParamValue(k == 0 ? truth.p0 : truth.tc[k - 1], i);
      const double z = (e.value - t) / *e.sigma;
      EXPECT_LT(std::abs(z), 4.5) << preset << " " << ThermalCoefficientName(i, k) << " " << e.value << " truth " << t
                                  << " sigma " << *e.sigma;
      max_z = std::max(max_z, std::abs(z));
      sum_z2 += z * z;
      ++n;
    }
  }
  const double rms_z = std::sqrt(sum_z2 / n);
  std::printf("%s: %d coefficients, max |z| %.2f, RMS z %.2f, chi-square %.1f for %d dof\n", preset.c_str(), n, max_z,
              rms_z, th.chi_square, th.degrees_of_freedom);
  EXPECT_GT(rms_z, 0.6);
  EXPECT_LT(rms_z, 1.4);
  EXPECT_GT(th.p_value, 1e-3);  // no structure left over: the model is the truth's
}

TEST(ThermalCampaignTest, NavFiveTemperaturesWithinTheirSigmas) { ExpectCoefficientsWithinTheirSigmas("nav", 17); }

TEST(ThermalCampaignTest, MemsFiveTemperaturesWithinTheirSigmas) { ExpectCoefficientsWithinTheirSigmas("mems", 17); }

// A held-out run of the same unit at an intermediate temperature (22
// degC, between the soaks), corrected sample by sample with the fitted
// polynomials at its thermometer's reading (CorrectLogThermal, what apply
// --thermal does), then calibrated: what is left of each parameter is the
// fit's error at 22 degC plus the run's own noise, so within 4.5 times
// sqrt(sigma_fit(22)^2 + sigma_run^2) (first order: the residual
// parameters of a corrected log are the truth minus the correction).
TEST(ThermalCampaignTest, HeldOutRunCorrectedAtItsTemperature) {
  const SimulatedCampaign sim = Simulate(Soaks({-40.0, -15.0, 10.0, 35.0, 60.0}, "mems", 23));
  const CampaignCalibration c = CalibrateCampaign(InMemory(sim), Thermal(3));
  const ThermalReport& th = *c.report.thermal;
  const double held_c = 22.0;
  SimulatorOptions o = ShortRate(24, "mems");
  o.spread_bias = o.spread_other = 0.0;
  o.systematic = sim.thermal->At(held_c);
  SimulatedCampaign held = Simulate(o);
  ImuLog& log = held.runs[0].log;
  log.temp_gyro_c.assign(log.size(), held_c);  // a perfect thermometer: the fit's error alone
  CorrectLogThermal(th.Values(), log.kind, &log);
  held.runs[0].truth.params = Params{};  // after the correction the truth is zero
  CampaignCalibrationOptions plain;
  const CampaignCalibration after = CalibrateCampaign(InMemory(held), plain);
  const std::string csv = ThermalCompensationCsv(th, {held_c}, "fit");
  const std::vector<double> at = Numbers(Lines(csv)[2]);
  double max_z = 0.0;
  for (int i = 0; i < kNumParams; ++i) {
    const ParamEstimate& e = after.report.runs[0].parameters[i];
    ASSERT_TRUE(e.sigma);
    const double sigma = std::hypot(at[2 + 2 * i], *e.sigma);
    EXPECT_LT(std::abs(e.value), 4.5 * sigma) << ParamTable()[i].name;
    max_z = std::max(max_z, std::abs(e.value) / sigma);
  }
  std::printf("held-out run at %.0f degC corrected: max |residual| / sigma %.2f over the 21 parameters\n", held_c, max_z);
}

// A calibration with the rate term (--thermal_tdot) is refused by apply
// rather than applied without it, which would leave the gyro biases'
// rate term in the corrected log with no word said.
TEST(ThermalCampaignTest, ApplyRefusesTheRateTermItCannotApply) {
  ThermalParams th;
  th.reference_c = 10.0;
  th.degree = 1;
  th.gyro_bias_tdot = Vec3<double>(1e-6, 0.0, 0.0);
  ImuLog log;
  log.kind = OutputKind::kRate;
  for (int i = 0; i < 3; ++i) {
    log.t.push_back(0.01 * i);
    log.v.push_back({0.0, 0.0, 0.0, 0.0, 0.0, 9.8});
    log.temp_gyro_c.push_back(20.0 + 0.01 * i);
  }
  EXPECT_THAT(ErrorOf([&] { ApplyThermalCalibration(th, SensorUnits{}, false, &log, "REPORT.json"); }),
              HasSubstr("REPORT.json: the thermal calibration holds the rate term gyro_bias_x_tdot"));
}

// --thermal_degree auto on a unit whose polynomials are linear: the
// likelihood-ratio tests keep degree 1 (the quadratic and cubic add
// nothing beyond the noise); REPORT.json carries the block of the contract.
TEST(ThermalCampaignTest, AutoDegreeFindsTheTrueDegreeAndReportsIt) {
  SimulatorOptions o = Soaks({-40.0, -15.0, 10.0, 35.0, 60.0}, "mems", 5);
  o.thermal_degree = 1;
  const CampaignCalibration c = CalibrateCampaign(InMemory(Simulate(o)), Thermal(0, true));
  ASSERT_TRUE(c.report.thermal);
  EXPECT_EQ(c.report.thermal->degree, 1);
  ASSERT_EQ(c.report.thermal->degree_tests.size(), 4u);
  EXPECT_LT(c.report.thermal->degree_tests[1].p_value, 1e-10);  // the slopes, many sigmas each
  const nlohmann::json j = nlohmann::json::parse(ReportJsonText(c.report));
  ASSERT_TRUE(j.contains("thermal"));
  EXPECT_EQ(j["thermal"]["reference_c"].get<double>(), 10.0);
  EXPECT_TRUE(j["thermal"]["parameters"]["acc_bias_x"]["sigma"].is_number());
  EXPECT_TRUE(j["thermal"]["parameters"]["gyro_scale_z_tc1"]["value"].is_number());
  EXPECT_FALSE(j["thermal"]["parameters"].contains("acc_bias_x_tc2"));
  ASSERT_EQ(j["thermal"]["correlation"]["matrix"].size(), 42u);
  EXPECT_EQ(j["thermal"]["correlation"]["matrix"][0].size(), 42u);
  EXPECT_THAT(c.text, HasSubstr("thermal model over 5 runs"));
  // Read back as written (export reads it so).
  const Report back = ParseReportJson(ReportJsonText(c.report), "REPORT.json");
  ASSERT_TRUE(back.thermal);
  EXPECT_EQ(back.thermal->degree, 1);
  for (size_t k = 0; k < back.thermal->coefficients.size(); ++k) {
    EXPECT_EQ(back.thermal->coefficients[k].value, c.report.thermal->coefficients[k].value);
    EXPECT_EQ(*back.thermal->coefficients[k].sigma, *c.report.thermal->coefficients[k].sigma);
  }
  EXPECT_EQ(back.thermal->correlation, c.report.thermal->correlation);

  // The compensation table: at T0 the values and sigmas of the c_0; at any
  // T the polynomial, its sigma sqrt(g^T C g) of the two coefficients.
  const ThermalReport& th = *c.report.thermal;
  const std::string csv = ThermalCompensationCsv(th, {10.0, 35.0}, "REPORT.json");
  const std::vector<std::string> lines = Lines(csv);
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_THAT(lines[1], HasSubstr("temperature_c,acc_bias_x,acc_bias_x_sigma,acc_bias_y"));
  const std::vector<double> at_t0 = Numbers(lines[2]), at_35 = Numbers(lines[3]);
  ASSERT_EQ(at_t0.size(), 1u + 2u * kNumParams);
  for (int i = 0; i < kNumParams; ++i) {
    const ParamEstimate& c0 = th.coefficients[th.Index(i, 0)];
    const ParamEstimate& c1 = th.coefficients[th.Index(i, 1)];
    EXPECT_DOUBLE_EQ(at_t0[1 + 2 * i], c0.value);
    EXPECT_DOUBLE_EQ(at_t0[2 + 2 * i], *c0.sigma);
    EXPECT_DOUBLE_EQ(at_35[1 + 2 * i], c0.value + 25.0 * c1.value);
    const double rho = th.correlation[th.Index(i, 0) * 42 + th.Index(i, 1)];
    const double var = *c0.sigma * *c0.sigma + 625.0 * *c1.sigma * *c1.sigma + 50.0 * rho * *c0.sigma * *c1.sigma;
    EXPECT_NEAR(at_35[2 + 2 * i], std::sqrt(var), 1e-12 * std::sqrt(var));
  }
}

// As many temperatures as the polynomial has coefficients (2 soaks at
// degree 1, auto; 3 at degree 2) determine it exactly: the fit has nothing
// left to test the degree with, and the sigmas assume it. The console and
// REPORT.json's thermal notes say so, with what would test it; the verdict
// stays the runs' (ok): the data do not contradict the model, they cannot.
// One temperature more and the note goes; a degree per group names the
// groups left untested.
TEST(ThermalCampaignTest, NotesADegreeItsTemperaturesCannotTest) {
  struct Case {
    std::vector<double> temps;
    CampaignCalibrationOptions options;
    std::string untested;  // empty: no note
  };
  CampaignCalibrationOptions groups;
  ParseThermalDegree("acc_bias=3,other=1", "--thermal_degree", &groups.thermal);
  const std::vector<Case> cases = {
      {{-20.0, 40.0}, Thermal(0, true), "degree 1 through 2 temperatures"},
      {{-40.0, 10.0, 60.0}, Thermal(2), "degree 2 through 3 temperatures"},
      {{-40.0, 10.0, 60.0}, Thermal(1), ""},
      {{-40.0, -10.0, 30.0, 60.0}, groups, "acc_bias degree 3 through 4 temperatures"},
  };
  for (const Case& k : cases) {
    SCOPED_TRACE(k.options.thermal.text + " " + std::to_string(k.temps.size()) + " soaks");
    const CampaignCalibration c = CalibrateCampaign(InMemory(Simulate(Soaks(k.temps, "mems", 31))), k.options);
    ASSERT_TRUE(c.report.thermal);
    EXPECT_EQ(*c.report.verdict, Verdict::kOk);
    const nlohmann::json j = nlohmann::json::parse(ReportJsonText(c.report));
    const std::string notes = j["thermal"].contains("notes") ? j["thermal"]["notes"].dump() : "";
    if (k.untested.empty()) {
      EXPECT_THAT(notes, ::testing::Not(HasSubstr("untested")));
      EXPECT_THAT(c.text, ::testing::Not(HasSubstr("untested")));
      continue;
    }
    const std::string note = "the degree is untested (" + k.untested + "): N temperatures determine a polynomial";
    EXPECT_THAT(notes, HasSubstr(note));
    EXPECT_THAT(notes, HasSubstr("One more soak temperature would test it"));
    EXPECT_THAT(c.text, HasSubstr("note: " + note));
    // The runs' route with every group untested: the chi-square has no
    // degrees of freedom, and the note says what that means.
    EXPECT_EQ(c.report.thermal->degrees_of_freedom == 0,
              notes.find("0 for 0 degrees of freedom, tests nothing") != std::string::npos);
  }
}

// The refusals come before any run is calibrated, each naming what is
// missing and the degree the campaign supports.
// Soaks at 20, 22, 25, 29 and 85 degC: their spacing is 3.5 degC but for
// the last 56, where the polynomials are only the fit's continuation (a
// cubic unit was once fitted degree 2 there, 25 sigma off at 50 degC).
// Inside that gap, the margin in from either soak, a temperature is refused
// as one beyond the range is; evenly spaced soaks leave no gap.
TEST(ThermalRangeTest, TemperaturesBetweenFarSoaksAreUntested) {
  auto report = [](const std::vector<double>& soaks_c) {
    ThermalReport th;
    for (double t : soaks_c) th.runs.push_back({"run", t, t, "temp_c", 0.0});
    return th;
  };
  const ThermalReport far = report({20, 22, 25, 29, 85});
  const std::vector<std::array<double, 2>> gaps = UntestedThermalGapsC(far);
  ASSERT_EQ(gaps.size(), 1u);
  const double margin = ThermalMarginC({20, 85});  // 6.5: a tenth of the range
  EXPECT_DOUBLE_EQ(gaps[0][0], 29 + margin);
  EXPECT_DOUBLE_EQ(gaps[0][1], 85 - margin);
  EXPECT_THAT(OutsideThermalRange(far, 50, "R.json"), HasSubstr("50 degC lies between two soaks"));
  EXPECT_EQ(OutsideThermalRange(far, 24, "R.json"), "");
  EXPECT_EQ(OutsideThermalRange(far, 29 + 0.9 * margin, "R.json"), "") << "within the margin of a soak";
  EXPECT_THAT(OutsideThermalRange(far, 100, "R.json"), HasSubstr("is outside the temperatures"));
  for (const std::vector<double>& even : std::vector<std::vector<double>>{{-40, -15, 10, 35, 60}, {20, 85}}) {
    const ThermalReport th = report(even);
    EXPECT_TRUE(UntestedThermalGapsC(th).empty());
    EXPECT_EQ(OutsideThermalRange(th, 0.5 * (even[0] + even[1]), "R.json"), "");
  }
  ImuLog log;
  for (int i = 0; i < 10; ++i) {
    log.t.push_back(0.01 * i);
    log.v.push_back({0, 0, 0, 0, 0, 9.8});
    log.temp_gyro_c.push_back(i < 5 ? 24.0 : 50.0);
  }
  EXPECT_THAT(ErrorOf([&] { RequireWithinThermalRange(far, log, "imu.csv", "R.json", false, "--allow_extrapolation"); }),
              AllOf(HasSubstr("50 degC lies between two soaks"), HasSubstr("5 of the 10 samples are outside or in an "
                                                                           "untested gap")));
  EXPECT_NO_THROW(RequireWithinThermalRange(far, log, "imu.csv", "R.json", true, "--allow_extrapolation"));
}

TEST(ThermalRefusalTest, CubicFromTwoTemperatures) {
  const Campaign c = InMemory(Simulate(Soaks({20.0, 40.0}, "nav", 3)));
  const std::string msg = ErrorOf([&] { CalibrateCampaign(c, Thermal(3)); });
  std::printf("%s\n", msg.c_str());
  EXPECT_THAT(msg, HasSubstr("sim: --thermal_degree 3: a polynomial of degree 3 needs 4 distinct temperatures, the "
                             "runs have 2 (run01 20.00, run02 40.00 degC; runs within "));
  EXPECT_THAT(msg, HasSubstr("): the campaign supports degree 1 at most"));
  EXPECT_EQ(CheckThermalSupport(c, {&c.runs[0], &c.runs[1]}, Thermal(1).thermal), 1);
}

// The plans count distinct temperatures as calibrate does: soaks closer
// than the resolution of the simulator's thermometer (5 times 0.05 degC) are
// one temperature to both, so that plan evaluate and plan require propose
// no campaign calibrate refuses.
TEST(ThermalRefusalTest, PlansCountTemperaturesAsCalibrateDoes) {
  const double resolution_c = PlanThermalResolutionC();
  EXPECT_DOUBLE_EQ(resolution_c, 0.25);
  for (const auto& [temps, distinct] : std::vector<std::pair<std::vector<double>, int>>{
           {{20.0, 20.1, 40.0}, 2}, {{20.0, 20.5, 40.0}, 3}}) {
    const Campaign c = InMemory(Simulate(Soaks(temps, "nav", 5)));
    // calibrate's count, from the logs' thermometers (their noise measured).
    EXPECT_EQ(CheckThermalSupport(c, {&c.runs[0], &c.runs[1], &c.runs[2]}, Thermal(0, true).thermal), distinct - 1)
        << temps[1];
    EXPECT_EQ(DistinctTemperatures(temps, resolution_c), distinct) << temps[1];
  }
  // Even soaks over 0.8 degC: four are four temperatures, five only three
  // (20, 20.2 | 20.4, 20.6 | 20.8): plan require skips five for a cubic.
  EXPECT_EQ(DistinctTemperatures(EvenTemperatures(20.0, 20.8, 4), resolution_c), 4);
  EXPECT_EQ(DistinctTemperatures(EvenTemperatures(20.0, 20.8, 5), resolution_c), 3);
}

TEST(ThermalRefusalTest, ConstantTemperatureColumn) {
  SimulatorOptions o = Soaks({25.0, 25.0, 25.0}, "nav", 4);
  o.thermometer_noise_c = 0.1;
  const Campaign c = InMemory(Simulate(o));
  const std::string msg = ErrorOf([&] { CalibrateCampaign(c, Thermal(1)); });
  std::printf("%s\n", msg.c_str());
  EXPECT_THAT(msg, HasSubstr("sim: --thermal_degree 1: the temperature is constant over the runs (run"));
  EXPECT_THAT(msg, HasSubstr("): no thermal coefficient can be estimated; the campaign supports degree 0 only"));
  // auto asks for a thermal fit too.
  EXPECT_THAT(ErrorOf([&] { CalibrateCampaign(c, Thermal(0, true)); }), HasSubstr("--thermal_degree auto: the temperature is constant"));
}

// Two thermometers, one stuck (25.0 in every sample of every run) while the
// other follows the soaks: both triads' mean still moves, but the stuck
// triad's coefficients cannot be estimated; refused by the column's name
// (before: verdict ok, its coefficients not determined, and its values at
// T0 exported at every temperature).
TEST(ThermalRefusalTest, ThermometerConstantInOneTriad) {
  const SimulatedCampaign sim = Simulate(Soaks({-40.0, 10.0, 60.0}, "mems", 8));
  for (int stuck = 0; stuck < 2; ++stuck) {
    Campaign c = InMemory(sim);
    for (RunData& r : c.runs) {
      r.log.temp_acc_c = r.log.temp_gyro_c;
      (stuck == 0 ? r.log.temp_gyro_c : r.log.temp_acc_c).assign(r.log.size(), 25.0);
    }
    const std::string column = stuck == 0 ? "temp_gyro_c" : "temp_acc_c";
    const std::string other = stuck == 0 ? "temp_acc_c" : "temp_gyro_c";
    for (const CampaignCalibrationOptions& o : {Thermal(1), Thermal(0, true)}) {
      const std::string msg = ErrorOf([&] { CalibrateCampaign(c, o); });
      std::printf("%s\n", msg.c_str());
      EXPECT_THAT(msg, HasSubstr(": " + column + " is constant over the runs (run01 25.00, run02 25.00, run03 25.00 "
                                 "degC; runs within "));
      EXPECT_THAT(msg, HasSubstr(") while " + other + " varies (run01 -40."));
      EXPECT_THAT(msg, HasSubstr("a thermometer stuck or unconnected"));
    }
  }
  // Both varying, the accelerometers' at two temperatures only (a thermometer
  // that reads one of two values): its triad supports degree 1.
  Campaign c = InMemory(sim);
  for (size_t r = 0; r < c.runs.size(); ++r) c.runs[r].log.temp_acc_c.assign(c.runs[r].log.size(), r == 0 ? 0.0 : 30.0);
  const std::vector<const RunData*> runs = {&c.runs[0], &c.runs[1], &c.runs[2]};
  ThermalSupport support;
  EXPECT_EQ(CheckThermalSupport(c, runs, Thermal(1).thermal, {}, &support), 1);
  EXPECT_EQ(support.distinct_gyro, 3);
  EXPECT_EQ(support.distinct_acc, 2);
  EXPECT_THAT(ErrorOf([&] { CheckThermalSupport(c, runs, Thermal(2).thermal); }),
              HasSubstr("sim: --thermal_degree 2: a polynomial of degree 2 needs 3 distinct temperatures, temp_acc_c "
                        "has 2 over the runs (run01 0.00, run02 30.00, run03 30.00 degC; "));
  // Both following the soaks: accepted, as with one thermometer.
  for (RunData& r : c.runs) r.log.temp_acc_c = r.log.temp_gyro_c;
  EXPECT_EQ(CheckThermalSupport(c, runs, Thermal(2).thermal), 2);
}

TEST(ThermalRefusalTest, MissingTemperatureAndCampaignYamlTemperatures) {
  SimulatorOptions o = ShortRate(6);
  o.runs = 2;
  Campaign c = InMemory(Simulate(o));  // no thermometer column
  EXPECT_EQ(ErrorOf([&] { CalibrateCampaign(c, Thermal(1)); }),
            "sim/run01/imu.csv: --thermal_degree 1: run 'run01' has no temperature: its log has no temp_c column (nor "
            "temp_gyro_c and temp_acc_c) and campaign.yaml gives it no temperature_c (runs: - {name: run01, "
            "temperature_c: 25.0})");
  c.config.run_temperature_c = {{"run01", 0.0}, {"run02", 30.0}};
  const ThermalOptions linear = Thermal(1).thermal;
  EXPECT_EQ(CheckThermalSupport(c, {&c.runs[0], &c.runs[1]}, linear), 1);
  EXPECT_THAT(ErrorOf([&] { CheckThermalSupport(c, {&c.runs[0], &c.runs[1]}, Thermal(2).thermal); }),
              HasSubstr("needs 3 distinct temperatures, the runs have 2"));
  CampaignCalibrationOptions closed = Thermal(1);
  closed.method = CalibrationMethod::kSequential;
  EXPECT_THAT(ErrorOf([&] { CalibrateCampaign(c, closed); }), HasSubstr("--thermal_degree needs --method joint"));
}

// The thermal fit has no polynomials of the extended terms (issue 16): the
// two together are refused, not one of them dropped.
TEST(ThermalRefusalTest, ExtendedModel) {
  const Campaign c = InMemory(Simulate(Soaks({-40.0, 10.0, 60.0}, "mems", 5)));
  for (ModelChoice model : {ModelChoice::kExtended, ModelChoice::kAuto}) {
    CampaignCalibrationOptions o = Thermal(1);
    o.joint.model = model;
    EXPECT_THAT(ErrorOf([&] { CalibrateCampaign(c, o); }),
                HasSubstr("sim: --thermal_degree with the extended model (--model "));
  }
}

}  // namespace
}  // namespace simucal
