// The extended terms end to end below the solver: the simulator's statics
// read the extended model of the truth, truth.json and REPORT.json carry
// the extended names additively, and apply with the true parameters gives
// back the ideal sensor (static means, turn angles, the velocity link).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cost_functions/motion_preintegration.h"
#include "src/base/error.h"
#include "src/data/io/campaign_io.h"
#include "src/data/measurements.h"
#include "src/data/sensor_units.h"
#include "src/model/extended_model.h"
#include "src/model/frames.h"
#include "src/model/strapdown.h"
#include "src/report/report.h"
#include "src/sim/random.h"
#include "src/sim/simulator.h"
#include "tests/cli_helpers.h"

namespace simucal {
namespace {

namespace fs = std::filesystem;
using testing_cli::RunSimucal;
using testing_cli::TempPath;

// MEMS-like sizes of every extended term (tests/cost_functions/velocity_link_test.cc).
ExtendedTermMagnitudes AllTerms() {
  ExtendedTermMagnitudes m;
  m.gsens_radps_per_mps2 = 1e-5;
  m.acc_k2_per_mps2 = 1e-5;
  m.acc_lever_m = 0.02;
  m.time_offset_s = 2e-3;
  return m;
}

SimulatorOptions ShortNav(uint64_t seed) {
  SimulatorOptions o;
  o.seed = seed;
  o.static_s = 20.0;
  o.turn_s = 10.0;
  o.move_s = 4.0;
  o.rate_hz = 100.0;
  o.extended_magnitudes = AllTerms();
  return o;
}

std::string ReadText(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(ExtendedSimulatorTest, StaticMeansReadTheExtendedModelOfTheTruth) {
  const SimulatedCampaign c = Simulate(ShortNav(31));
  const SimulatedRun& run = c.runs[0];
  const Extended& e = run.truth.extended;
  ASSERT_EQ(e.modelled, kAllExtGroups);
  const RunMeasurements m = ExtractMeasurements(run.log, run.segments, c.plan, "sim");
  double worst_z = 0.0, worst_paper_gyro_z = 0.0;
  for (const StaticMeasurement& s : m.statics) {
    const Mat3<double>& l = run.truth.attitudes.at(s.id);
    Kinematics<double> x;
    x.omega_b = l.transpose() * c.site.EarthRate();
    x.f_b = l.transpose() * c.site.SpecificForce();
    const Vec3<double> gyro = MeasureGyroExtended(run.truth.params.gyro, e, x.omega_b, x.f_b);
    const Vec3<double> acc = MeasureAccExtended(run.truth.params.acc, e, x);
    const Vec3<double> sg = s.gyro_sample_sigma_radps / std::sqrt(s.samples);
    const Vec3<double> sa = s.acc_sample_sigma_mps2 / std::sqrt(s.samples);
    for (int i = 0; i < 3; ++i) {
      worst_z = std::max({worst_z, std::abs(s.gyro_radps[i] - gyro[i]) / sg[i], std::abs(s.acc_mps2[i] - acc[i]) / sa[i]});
      worst_paper_gyro_z = std::max(
          worst_paper_gyro_z, std::abs(s.gyro_radps[i] - Measure(run.truth.params.gyro, x.omega_b)[i]) / sg[i]);
    }
  }
  // 21 statics x 6 components: 4.5 sigma; the g-sensitivity (1e-5 rad/s per
  // m/s^2 times g) is hundreds of sigmas of a 20 s nav gyro mean.
  EXPECT_LT(worst_z, 4.5);
  EXPECT_GT(worst_paper_gyro_z, 100.0);
}

TEST(ExtendedSimulatorTest, WithoutTermsTheCampaignIsTheSameAndTruthHasNoExtendedNames) {
  SimulatorOptions o = ShortNav(32);
  o.static_s = 2.0;
  o.turn_s = 2.0;
  o.move_s = 1.0;
  o.rate_hz = 20.0;
  SimulatorOptions plain = o;
  plain.extended_magnitudes = ExtendedTermMagnitudes{};
  const SimulatedCampaign with = Simulate(o), without = Simulate(plain);
  // The 21 parameters, the table and the noise do not depend on the terms.
  for (int i = 0; i < kNumParams; ++i) {
    EXPECT_EQ(ParamValue(with.runs[0].truth.params, i), ParamValue(without.runs[0].truth.params, i));
  }
  EXPECT_FALSE(without.runs[0].truth.extended.Any());
  const fs::path dir = TempPath("simucal_ext_apply", "truth");
  fs::create_directories(dir);
  WriteTruthJson(without.MakeTruth(), (dir / "plain.json").string());
  WriteTruthJson(with.MakeTruth(), (dir / "ext.json").string());
  const std::string plain_text = ReadText(dir / "plain.json"), ext_text = ReadText(dir / "ext.json");
  EXPECT_EQ(plain_text.find("gsens"), std::string::npos);
  EXPECT_EQ(plain_text.find("time_offset_s"), std::string::npos);
  for (const ExtParamInfo& info : ExtendedParamTable()) EXPECT_NE(ext_text.find(info.name), std::string::npos);
  const Truth back = ReadTruthJson((dir / "ext.json").string());
  const Extended& e = back.runs.at("run01").extended;
  EXPECT_EQ(e.modelled, kAllExtGroups);
  for (int i = 0; i < kNumExtParams; ++i) EXPECT_EQ(e.At(i), with.runs[0].truth.extended.At(i));
  EXPECT_FALSE(ReadTruthJson((dir / "plain.json").string()).runs.at("run01").extended.Any());
  // A group given in part is refused, naming what is missing.
  std::string partial = ext_text;
  const size_t at = partial.find("\"acc_k2_y\"");
  partial.replace(at, 10, "\"acc_k2_q\"");
  std::ofstream(dir / "partial.json") << partial;
  try {
    ReadTruthJson((dir / "partial.json").string());
    ADD_FAILURE() << "a partial group was accepted";
  } catch (const InputError& err) {
    EXPECT_THAT(err.what(), ::testing::HasSubstr("missing parameter 'acc_k2_y'"));
  }
  fs::remove_all(dir.parent_path());
}

TEST(ExtendedReportTest, ExtendedEstimatesAreWrittenAfterTheTwentyOneAndReadBack) {
  Report report;
  report.method = "joint";
  RunReport run;
  run.name = "run01";
  Extended e;
  e.time_offset_s = 1.5e-3;
  e.acc_lever_m(1, 2) = 0.04;
  e.modelled = ExtGroupBit(ExtGroup::kTimeOffset) | ExtGroupBit(ExtGroup::kAccLever);
  run.SetExtendedValues(e);
  run.extended_parameters[21].has_sigma = true;
  run.extended_parameters[21].sigma = 2e-5;
  run.extended_parameters[12].has_sigma = true;  // acc_lever_x_m_x: rank-deficient
  run.extended_parameters[12].observable = false;
  run.extended_parameters[12].reason = "a displacement common to the lever arms";
  report.runs.push_back(run);
  const fs::path dir = TempPath("simucal_ext_apply", "report");
  fs::create_directories(dir);
  const std::string path = (dir / "REPORT.json").string();
  WriteReportJson(report, path);
  const std::string text = ReadText(path);
  EXPECT_LT(text.find("gyro_misalign_zy"), text.find("acc_lever_x_m_x"));
  EXPECT_LT(text.find("acc_lever_z_m_z"), text.find("time_offset_s"));
  EXPECT_EQ(text.find("acc_k2_x"), std::string::npos);
  const Report back = ReadReportJson(path);
  const RunReport& r = back.runs[0];
  EXPECT_EQ(r.extended_modelled, e.modelled);
  EXPECT_EQ(r.ExtendedValues().time_offset_s, 1.5e-3);
  EXPECT_EQ(r.ExtendedValues().acc_lever_m(1, 2), 0.04);
  EXPECT_EQ(*r.extended_parameters[21].sigma, 2e-5);
  EXPECT_FALSE(r.extended_parameters[12].sigma.has_value());
  EXPECT_FALSE(r.extended_parameters[12].observable);
  EXPECT_EQ(r.extended_parameters[12].reason, "a displacement common to the lever arms");
  fs::remove_all(dir.parent_path());
}

// The truth of a simulated run as a REPORT.json run.
RunReport TruthAsReport(const RunTruth& truth) {
  RunReport r;
  r.name = "run01";
  r.SetValues(truth.params);
  r.SetExtendedValues(truth.extended);
  return r;
}

struct IdealMismatch {
  double static_z = 0.0;  // worst |static mean - ideal| / its sigma
  double turn_z = 0.0;    // worst turn attitude error component / ARW sqrt(T)
  double link_z = 0.0;    // worst velocity link component / its sigma
};

// The corrected log against the ideal sensor: static means against L^T
// Omega_n and L^T f_n, turns integrated from the true attitude before
// against the one after, the velocity link of each turn at zero parameters.
IdealMismatch CompareWithIdeal(const SimulatedCampaign& c, const ImuLog& corrected) {
  const SimulatedRun& run = c.runs[0];
  const RunMeasurements m = ExtractMeasurements(corrected, run.segments, c.plan, "corrected");
  const double arw = c.config.noise->arw_rad_sqrt_s(), vrw = c.config.noise->vrw_mps_sqrt_s();
  IdealMismatch out;
  for (const StaticMeasurement& s : m.statics) {
    const Mat3<double>& l = run.truth.attitudes.at(s.id);
    const Vec3<double> gyro = l.transpose() * c.site.EarthRate(), acc = l.transpose() * c.site.SpecificForce();
    for (int i = 0; i < 3; ++i) {
      out.static_z = std::max(out.static_z, std::abs(s.gyro_radps[i] - gyro[i]) / (arw / std::sqrt(s.duration_s)));
      out.static_z = std::max(out.static_z, std::abs(s.acc_mps2[i] - acc[i]) / (vrw / std::sqrt(s.duration_s)));
    }
  }
  for (const TurnMeasurement& t : m.turns) {
    const Mat3<double>& before = run.truth.attitudes.at(m.statics[t.static_before].id);
    const Mat3<double>& after = run.truth.attitudes.at(m.statics[t.static_after].id);
    StrapdownIntegrator<double> integrator;
    for (size_t k = 0; k < t.dtheta.size(); ++k) integrator.Add(t.dtheta[k], t.dt_s[k]);
    const Vec3<double> err = LogSO3(integrator.Attitude(before, c.site.EarthRate()) * after.transpose());
    out.turn_z = std::max(out.turn_z, err.cwiseAbs().maxCoeff() / (arw * std::sqrt(t.duration_s)));
    const PreintegratedMotion pm = PreintegrateMotion(t, Params{}, Extended{}, c.site.EarthRate());
    const Vec3<double> link = VelocityChange<double>(pm, before, MotionVector::Zero(), c.site.SpecificForce());
    const Vec3<double> sigma = VelocityLinkSigma(vrw, arw, pm.duration_s, c.site.gravity_mps2);
    out.link_z = std::max(out.link_z, link.cwiseQuotient(sigma).cwiseAbs().maxCoeff());
  }
  return out;
}

// Simulate with every term on, write the campaign, turn its truth.json
// into a REPORT.json, apply it (the library and the command line), and the
// corrected samples are the ideal sensor's to the noise. The 21 alone leave
// the g-sensitivity in every static and the lever arms and time offset in
// every link, far beyond the noise.
TEST(ExtendedApplyTest, TheTrueParametersGiveBackTheIdealSensor) {
  const SimulatedCampaign c = Simulate(ShortNav(33));
  const fs::path dir = TempPath("simucal_ext_apply", "apply");
  WriteSimulatedCampaign(c, (dir / "campaign").string(), false);
  const Truth truth = ReadTruthJson((dir / "campaign" / "truth.json").string());
  Report report;
  report.method = "truth";
  report.runs.push_back(TruthAsReport(truth.runs.at("run01")));
  const std::string report_path = (dir / "REPORT.json").string();
  WriteReportJson(report, report_path);
  const RunReport& calibration = ReadReportJson(report_path).runs[0];
  ASSERT_EQ(calibration.extended_modelled, kAllExtGroups);

  const std::string imu = (dir / "campaign" / "run01" / "imu.csv").string();
  ImuLog log = ReadImuCsv(imu, ImuCsvKind(imu));
  ImuLog paper = log;
  CorrectLog(calibration.Values(), calibration.ExtendedValues(), log.kind, &log, report_path);
  CorrectLog(calibration.Values(), log.kind, &paper);
  const IdealMismatch full = CompareWithIdeal(c, log), only21 = CompareWithIdeal(c, paper);
  std::printf("worst mismatch in sigmas: statics %.2f turns %.2f links %.2f; with the 21 only: %.1f %.1f %.1f\n",
              full.static_z, full.turn_z, full.link_z, only21.static_z, only21.turn_z, only21.link_z);
  // 21 statics x 6, 9 turns x 3 and 9 links x 3 components: 4.5 sigma.
  EXPECT_LT(full.static_z, 4.5);
  EXPECT_LT(full.turn_z, 4.5);
  EXPECT_LT(full.link_z, 4.5);
  EXPECT_GT(only21.static_z, 100.0);
  EXPECT_GT(only21.link_z, 20.0);

  // simucal apply does the same.
  const fs::path out = dir / "corrected.csv";
  const auto r = RunSimucal("apply --calibration " + report_path + " --campaign " + (dir / "campaign").string() +
                            " --in " + imu + " --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_THAT(r.out, ::testing::HasSubstr("gyro g-sensitivity, accelerometer second-order scale"));
  const ImuLog cli = ReadImuCsv(out.string(), log.kind);
  ASSERT_EQ(cli.size(), log.size());
  double worst = 0.0;
  for (size_t i = 0; i < log.size(); ++i) {
    for (int j = 0; j < 6; ++j) worst = std::max(worst, std::abs(cli.v[i][j] - log.v[i][j]) / (std::abs(log.v[i][j]) + 1e-300));
  }
  EXPECT_LT(worst, 1e-11);  // imu.csv keeps 12 significant digits: 5e-12 relative
  fs::remove_all(dir.parent_path());
}

// Rate output, no noise: apply leaves only the inverse's approximations.
TEST(ExtendedApplyTest, RateOutputNoiseFreeIsIdealToTheInversesAccuracy) {
  SimulatorOptions o = ShortNav(34);
  o.output = OutputKind::kRate;
  o.noise = NoiseSpec{};
  o.static_s = 2.0;
  o.turn_s = 5.0;
  o.move_s = 1.0;
  const SimulatedCampaign c = Simulate(o);
  ImuLog log = c.runs[0].log;
  CorrectLog(c.runs[0].truth.params, c.runs[0].truth.extended, log.kind, &log, "truth");
  const RunMeasurements m = ExtractMeasurements(log, c.runs[0].segments, c.plan, "corrected");
  double worst_static = 0.0, worst_turn = 0.0;
  for (const StaticMeasurement& s : m.statics) {
    const Mat3<double>& l = c.runs[0].truth.attitudes.at(s.id);
    worst_static = std::max(worst_static, (s.acc_mps2 - l.transpose() * c.site.SpecificForce()).norm());
  }
  for (const TurnMeasurement& t : m.turns) {
    StrapdownIntegrator<double> integrator;
    for (size_t k = 0; k < t.dtheta.size(); ++k) integrator.Add(t.dtheta[k], t.dt_s[k]);
    const Mat3<double>& before = c.runs[0].truth.attitudes.at(m.statics[t.static_before].id);
    const Mat3<double>& after = c.runs[0].truth.attitudes.at(m.statics[t.static_after].id);
    worst_turn = std::max(worst_turn, AngleBetween(integrator.Attitude(before, c.site.EarthRate()), after));
  }
  std::printf("noise-free rate log corrected: statics within %.2e m/s^2, turns within %.2e rad\n", worst_static,
              worst_turn);
  EXPECT_LT(worst_static, 1e-12);
  EXPECT_LT(worst_turn, 1e-8);  // the two-sample coning at 100 Hz, as without the terms
}

// CorrectLog takes a long log in overlapping chunks: the same numbers as one
// stretch over the whole log.
TEST(ExtendedApplyTest, ChunksGiveTheSameSamplesAsOneStretch) {
  NormalStream rng(35);
  ImuLog log;
  log.kind = OutputKind::kRate;
  const int n = 70000;  // more than one chunk of 65536
  for (int i = 0; i < n; ++i) {
    log.t.push_back(i * 0.01);
    log.v.push_back({rng.Normal(), rng.Normal(), rng.Normal(), 9.8 * rng.Normal(), 9.8 * rng.Normal(), 9.8 * rng.Normal()});
    log.line.push_back(i + 2);
  }
  Params p;
  p.gyro.scale = Vec3<double>(1e-3, -2e-3, 5e-4);
  Extended e;
  e.gyro_gsens(0, 2) = 1e-5;
  e.acc_k2[1] = 1e-5;
  e.acc_lever_m(2, 0) = 0.03;
  e.time_offset_s = 0.0123;
  e.modelled = kAllExtGroups;
  std::vector<double> dt(n);
  std::vector<Vec3<double>> dth(n), dv(n), c(n), d(n);
  for (int i = 0; i < n; ++i) {
    dt[i] = i > 0 ? log.t[i] - log.t[i - 1] : log.t[1] - log.t[0];  // CorrectLog's dt
    dth[i] = Vec3<double>(log.v[i][0], log.v[i][1], log.v[i][2]) * dt[i];
    dv[i] = Vec3<double>(log.v[i][3], log.v[i][4], log.v[i][5]) * dt[i];
  }
  CorrectStretch(p, e, n, dt.data(), dth.data(), dv.data(), c.data(), d.data());
  CorrectLog(p, e, log.kind, &log, "test");
  int differ = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < 3; ++j) {
      differ += log.v[i][j] != c[i][j] / dt[i];
      differ += log.v[i][3 + j] != d[i][j] / dt[i];
    }
  }
  EXPECT_EQ(differ, 0);
}

}  // namespace
}  // namespace simucal
