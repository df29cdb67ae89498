// Handheld sessions: no plan, statics found in the samples, free attitudes,
// Earth rate left out for MEMS gyros; the imu_tk import and the real
// xsens log of the shared datasets (tests/xsens_log.h).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "problems/joint_calibration.h"
#include "src/base/error.h"
#include "src/data/io/campaign_io.h"
#include "src/data/io/imutk_import.h"
#include "src/data/segmentation.h"
#include "src/data/sensor_units.h"
#include "src/sim/simulator.h"
#include "tests/xsens_log.h"

namespace simucal {
namespace {

namespace fs = std::filesystem;

// A "hand" session: the paper's 21 attitudes, every one a set-up reached by
// a free move, no turntable turns; MEMS grade.
SimulatedCampaign HandSession(uint64_t seed, double arw_deg_sqrt_h) {
  SimulatorOptions o;
  o.seed = seed;
  o.preset = "mems";
  NoiseSpec noise = Preset("mems").noise;
  noise.arw_deg_sqrt_h = arw_deg_sqrt_h;
  o.noise = noise;
  o.rate_hz = 100.0;
  o.static_s = 10.0;
  o.move_s = 3.0;
  o.pad_s = 1.0;
  Plan statics;
  for (const Step& s : o.plan.steps) {
    if (s.is_static()) statics.steps.push_back(s);
  }
  o.plan = statics;
  o.roughness_deg = 10.0;  // by hand: attitudes far from any programme
  return Simulate(o);
}

TEST(HandheldTest, MemsSessionWithoutPlanRecoversTheTruthWithinItsSigmas) {
  // ARW 0.3 deg/sqrt(h) (the mems preset): a 9 s mean resolves Earth rate
  // (6 deg/h against 15), so it stays in the model; ARW 3 (an xsens-like
  // gyro, 60 deg/h) buries it, and it is left out.
  for (double arw : {0.3, 3.0}) {
    const SimulatedCampaign c = HandSession(61, arw);
    const SimulatedRun& run = c.runs[0];
    const Segments found = FindSegments(run.log, nullptr, SegmentationOptions{}, "sim");
    ASSERT_EQ(found.rows.size(), 21u);
    const RunMeasurements m = ExtractHandheld(run.log, found, "sim");
    EXPECT_EQ(m.turns.size(), 20u);
    EXPECT_NO_THROW(CheckPlausibleUnits(m, nullptr, c.site, "sim"));
    CampaignConfig config = c.config;
    config.noise.reset();  // measured, as for a real handheld log
    const JointRun r = CalibrateHandheld(m, config, c.site, JointOptions{});
    ASSERT_FALSE(r.notes.empty());
    EXPECT_THAT(r.notes[0], ::testing::HasSubstr(arw < 1.0 ? "Earth rate kept in" : "Earth rate left out"));
    for (int i = 0; i < kNumParams; ++i) {
      const double z = (ParamValue(r.result.params, i) - ParamValue(run.truth.params, i)) / r.result.sigma[i];
      // Leaving Earth rate out costs a bias of (Earth rate) against a MEMS
      // gyro-bias sigma of ~50 deg/h over 10 s statics: inside the noise.
      EXPECT_LT(std::abs(z), 4.5) << ParamTable()[i].name;
    }
    const double dof = r.result.degrees_of_freedom;
    EXPECT_NEAR(2.0 * r.result.final_cost, dof, 5.0 * std::sqrt(2.0 * dof));
  }
}

TEST(HandheldTest, ImuTkImportReadsBothFilesAndNamesBadLines) {
  const fs::path dir = fs::temp_directory_path() / ("simucal_imutk_" + std::to_string(getpid()));
  fs::create_directories(dir);
  {
    std::ofstream acc(dir / "acc.mat"), gyro(dir / "gyro.mat"), bad(dir / "bad.mat");
    acc << "   0.01  33108 33329 36429\n   0.02  33096 33336 36437\n   0.03  33104 33333 36429\n";
    gyro << "   0.01  32786 32429 32499\n   0.02  32797 32410 32531\n   0.03  32813 32445 32544\n";
    bad << "   0.01  32786 32429 32499\n   0.02  32797 x 32531\n";
  }
  const ImuLog log = ReadImuTk((dir / "acc.mat").string(), (dir / "gyro.mat").string());
  ASSERT_EQ(log.size(), 3u);
  EXPECT_EQ(log.v[1][0], 32797);  // gyro x
  EXPECT_EQ(log.v[1][5], 36437);  // acc z
  try {
    ReadImuTk((dir / "acc.mat").string(), (dir / "bad.mat").string());
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("bad.mat:2: 'x' is not a number"));
  }
  fs::remove_all(dir);
}

TEST(HandheldTest, WithoutLatitudeEarthRateIsLeftOutAndTheReportSaysSo) {
  // ARW 0.3 deg/sqrt(h) resolves Earth rate (above), but gravity_mps2
  // alone gives no latitude: the site's latitude 0 must not be used.
  const SimulatedCampaign c = HandSession(61, 0.3);
  const SimulatedRun& run = c.runs[0];
  const RunMeasurements m = ExtractHandheld(run.log, FindSegments(run.log, nullptr, SegmentationOptions{}, "sim"), "sim");
  CampaignConfig config = c.config;
  config.noise.reset();
  config.latitude_deg.reset();
  ASSERT_TRUE(config.gravity_mps2);
  const JointRun r = CalibrateHandheld(m, config, config.MakeSite(), JointOptions{});
  ASSERT_FALSE(r.notes.empty());
  EXPECT_THAT(r.notes[0], ::testing::HasSubstr("Earth rate left out of the gyro model: campaign.yaml gives no "
                                               "site.latitude_deg (give it to model Earth rate); the sigma of a "
                                               "static's mean rate"));
  EXPECT_THAT(r.notes[0], ::testing::HasSubstr("is below Earth rate"));
}

TEST(HandheldTest, RealXsensLogCalibratesToPlausibleValues) {
  std::optional<XsensLog> xsens = LoadXsensLog();
  if (!xsens) GTEST_SKIP() << "no " << SIMUCAL_DATASETS_DIR << "/xsens-imutk";
  const ImuLog& log = xsens->log;
  const CampaignConfig& config = xsens->config;
  const Site site = config.MakeSite();
  const Segments& found = xsens->found;
  EXPECT_GE(found.rows.size(), 30u);  // the README: about 38 can be found
  const RunMeasurements m = ExtractHandheld(log, found, "xsens");
  const JointRun r = CalibrateHandheld(m, config, site, JointOptions{});
  const Params& p = r.result.params;
  for (int j = 0; j < 3; ++j) {
    // README: offsets several hundred counts off (about 1 m/s^2, a few deg/s);
    // scales near 414 counts per m/s^2 and 4770 per rad/s.
    EXPECT_LT(std::abs(p.acc.bias[j]), 2.0);
    EXPECT_LT(std::abs(p.gyro.bias[j]), 10.0 * kDegToRad);
    EXPECT_LT(std::abs(p.acc.scale[j]), 0.02);
    EXPECT_LT(std::abs(p.gyro.scale[j]), 0.02);
  }
  for (int k = 0; k < 6; ++k) {
    EXPECT_LT(std::abs(p.gyro.misalign[k]), 3.0 * kDegToRad);  // a MEMS triad: angles of a degree or two
    EXPECT_LT(std::abs(p.acc.misalign[k]), 3.0 * kDegToRad);
  }
  for (int i = 0; i < kNumParams; ++i) EXPECT_TRUE(std::isfinite(r.result.sigma[i])) << ParamTable()[i].name;
}

}  // namespace
}  // namespace simucal
