// Counts end to end (issue 15): REPORT.json records the units the
// calibration was made against, apply reads them (or refuses), the matrix
// export carries the nominal conversion, simulate writes raw units. The
// apply round trip on a counts campaign recovers the true SI signal to the
// white noise; on a deg/s log it equals the SI log's correction.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "src/data/io/campaign_io.h"
#include "src/data/sensor_units.h"
#include "src/model/earth.h"
#include "src/report/report.h"
#include "src/sim/simulator.h"
#include "tests/cli_helpers.h"
#include "tests/test_campaigns.h"

namespace simucal {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing_cli::Result;
using testing_cli::RunSimucal;

fs::path TempDir(const std::string& name) { return testing_cli::TempPath("simucal_counts_test", name); }

// A short rate campaign (tests/test_campaigns.h), one run, seed 41.
SimulatorOptions Short() { return ShortRate(41); }

NominalConversion Nominal() {
  NominalConversion n;
  n.gyro_offset = {32768, 32760, 32770};
  n.gyro_scale = {4770, 4700, 4800};
  n.acc_offset = {32768, 32000, 33000};
  n.acc_scale = {414, 410, 420};
  return n;
}

// Simulates o, writes it into dir and calibrates it (joint): dir/report.json.
void WriteAndCalibrate(const SimulatorOptions& o, const fs::path& dir) {
  WriteSimulatedCampaign(Simulate(o), dir.string(), false);
  const Result r = RunSimucal("calibrate --quiet --campaign " + dir.string() + " --out " + (dir / "report.json").string());
  ASSERT_EQ(r.code, 0) << r.out;
}

ImuLog Apply(const fs::path& dir, const std::string& in, const std::string& flags, const std::string& out_name) {
  const fs::path out = dir / out_name;
  const Result r = RunSimucal("apply --calibration " + (dir / "report.json").string() + " --in " + in + " --out " +
                              out.string() + " " + flags);
  EXPECT_EQ(r.code, 0) << r.out;
  return ReadImuCsv(out.string(), OutputKind::kRate);
}

// The campaign's counts, calibrated once for the tests below.
const fs::path& CountsCampaign() {
  static const fs::path dir = [] {
    const fs::path d = TempDir("counts");
    SimulatorOptions o = Short();
    o.gyro_unit = "counts";
    o.acc_unit = "counts";
    o.nominal = Nominal();
    WriteAndCalibrate(o, d);
    return d;
  }();
  return dir;
}

TEST(CountsTest, ReportRecordsTheUnitsItCalibratedAgainst) {
  std::ifstream in(CountsCampaign() / "report.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  ASSERT_TRUE(j.contains("units"));
  EXPECT_EQ(j["units"]["output"], "rate");
  EXPECT_EQ(j["units"]["gyro_unit"], "counts");
  EXPECT_EQ(j["units"]["acc_unit"], "counts");
  EXPECT_EQ(j["units"]["nominal"]["gyro_scale"][1].get<double>(), 4700.0);
  EXPECT_EQ(j["units"]["nominal"]["acc_offset"][2].get<double>(), 33000.0);
  const Report report = ReadReportJson((CountsCampaign() / "report.json").string());
  ASSERT_TRUE(report.units);
  EXPECT_EQ(report.units->nominal, Nominal());
}

TEST(CountsTest, ApplyOnCountsRecoversTheTrueSignalToTheNoise) {
  const fs::path dir = CountsCampaign();
  const ImuLog corrected = Apply(dir, (dir / "run01" / "imu.csv").string(), "", "si.csv");
  // The true signal: the same seed (the same table realisation) without
  // sensor errors and noise, in SI.
  SimulatorOptions o = Short();
  o.systematic = Params{};
  o.spread_bias = o.spread_other = 0.0;
  o.noise = NoiseSpec{};
  const ImuLog ideal = Simulate(o).runs[0].log;
  ASSERT_EQ(corrected.size(), ideal.size());
  // What is left is the white noise of a sample, sigma = random walk /
  // sqrt(dt), beside estimation errors far below it (a bias error ~1e-8
  // rad/s, 1e-5 m/s^2, against 6.5e-6 rad/s and 7.5e-4 m/s^2 a sample).
  // The RMS of N = 5960 samples scatters by 1/sqrt(2N) = 0.9 %: 5 %.
  const NoiseSpec noise = Preset("nav").noise;
  const double dt = 1.0 / o.rate_hz;
  const double sigma[2] = {noise.arw_rad_sqrt_s() / std::sqrt(dt), noise.vrw_mps_sqrt_s() / std::sqrt(dt)};
  for (int c = 0; c < 6; ++c) {
    double ss = 0.0;
    for (size_t i = 1; i < ideal.size(); ++i) ss += std::pow(corrected.v[i][c] - ideal.v[i][c], 2);
    const double rms = std::sqrt(ss / static_cast<double>(ideal.size() - 1));
    EXPECT_NEAR(rms / sigma[c / 3], 1.0, 0.05) << "channel " << c;
  }
}

TEST(CountsTest, OutputInTheInputUnitsRoundTrips) {
  const fs::path dir = CountsCampaign();
  const std::string in = (dir / "run01" / "imu.csv").string();
  const ImuLog si = Apply(dir, in, "--out_units si", "si.csv");
  ImuLog raw = Apply(dir, in, "--out_units input", "raw.csv");
  EXPECT_GT(raw.v[10][0], 30000.0);  // counts
  SensorUnits units{OutputKind::kRate, "counts", "counts", Nominal()};
  ConvertLogToSi(units, &raw);
  // Written with 12 significant digits: 32768.xxxxxxx counts, 1e-7 counts
  // of a 4700 counts per rad/s scale.
  for (size_t i = 0; i < si.size(); ++i) {
    for (int c = 0; c < 6; ++c) EXPECT_NEAR(raw.v[i][c], si.v[i][c], c < 3 ? 1e-10 : 1e-9);
  }
}

TEST(CountsTest, ApplyOnDegreesEqualsTheSiLogsCorrection) {
  // One campaign in deg/s and g, calibrated; the same samples in SI.
  const fs::path dir = TempDir("degrees");
  SimulatorOptions o = Short();
  o.gyro_unit = "deg/s";
  o.acc_unit = "g";
  WriteAndCalibrate(o, dir);
  const fs::path si_log = dir / "si.csv";
  o.gyro_unit = "rad/s";
  o.acc_unit = "m/s^2";
  WriteImuCsv(Simulate(o).runs[0].log, si_log.string());

  const ImuLog from_degrees = Apply(dir, (dir / "run01" / "imu.csv").string(), "", "a.csv");
  const ImuLog from_si = Apply(dir, si_log.string(), "--in_units si", "b.csv");
  ImuLog in_degrees = Apply(dir, (dir / "run01" / "imu.csv").string(), "--out_units input", "c.csv");
  ASSERT_EQ(from_degrees.size(), from_si.size());
  EXPECT_GT(std::abs(in_degrees.v[5][3] + in_degrees.v[5][4] + in_degrees.v[5][5]), 0.5);  // g, not m/s^2
  ConvertLogToSi(SensorUnits{OutputKind::kRate, "deg/s", "g", std::nullopt}, &in_degrees);
  // Equal but for the 12 significant digits of the written logs (1e-12
  // relative), far below the noise (6.5e-6 rad/s, 7.5e-4 m/s^2).
  for (size_t i = 0; i < from_si.size(); ++i) {
    for (int c = 0; c < 6; ++c) {
      const double tol = 2e-11 * (1.0 + std::abs(from_si.v[i][c]));
      EXPECT_NEAR(from_degrees.v[i][c], from_si.v[i][c], tol) << i << " " << c;
      EXPECT_NEAR(in_degrees.v[i][c], from_si.v[i][c], tol) << i << " " << c;
    }
  }
  // Treated as SI (what apply did before), the deg/s log is off by degrees.
  EXPECT_GT(std::abs(from_degrees.v[100][3] - ReadImuCsv((dir / "run01" / "imu.csv").string(), OutputKind::kRate).v[100][3]),
            1.0);
}

TEST(CountsTest, ApplyRefusesAReportWithoutUnits) {
  const fs::path dir = CountsCampaign();
  std::ifstream in(dir / "report.json");
  nlohmann::ordered_json j = nlohmann::ordered_json::parse(in);
  j.erase("units");
  const fs::path old = TempDir("old_report.json");
  std::ofstream(old) << j.dump(2);
  const fs::path out = TempDir("out.csv");
  const std::string imu = (dir / "run01" / "imu.csv").string();
  Result r = RunSimucal("apply --calibration " + old.string() + " --in " + imu + " --out " + out.string());
  EXPECT_NE(r.code, 0);
  EXPECT_THAT(r.out, HasSubstr(old.string() + ": records no units"));
  EXPECT_THAT(r.out, HasSubstr("--campaign DIR"));
  EXPECT_THAT(r.out, HasSubstr("--in_units si"));
  EXPECT_FALSE(fs::exists(out));
  // --campaign gives them: the same result as with the report's units.
  r = RunSimucal("apply --calibration " + old.string() + " --campaign " + dir.string() + " --in " + imu + " --out " +
                 out.string());
  ASSERT_EQ(r.code, 0) << r.out;
  const ImuLog a = ReadImuCsv(out.string(), OutputKind::kRate);
  const ImuLog b = Apply(dir, imu, "", "si.csv");
  EXPECT_EQ(a.v, b.v);
}

TEST(CountsTest, MatrixExportCarriesTheNominalConversion) {
  const fs::path dir = CountsCampaign();
  const fs::path file = TempDir("matrix.txt");
  const Result r = RunSimucal("export --format matrix --calibration " + (dir / "report.json").string() + " --out " +
                              file.string());
  ASSERT_EQ(r.code, 0) << r.out;
  std::ifstream in(file);
  std::map<std::string, std::vector<double>> rows;
  std::string line, current;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (std::isalpha(static_cast<unsigned char>(line[0]))) {
      current = line;
      continue;
    }
    std::istringstream s(line);
    for (double v; s >> v;) rows[current].push_back(v);
  }
  EXPECT_EQ(rows["gyro_nominal_offset"], (std::vector<double>{32768, 32760, 32770}));
  EXPECT_EQ(rows["gyro_nominal_scale"], (std::vector<double>{4770, 4700, 4800}));
  EXPECT_EQ(rows["acc_nominal_offset"], (std::vector<double>{32768, 32000, 33000}));
  EXPECT_EQ(rows["acc_nominal_scale"], (std::vector<double>{414, 410, 420}));
  EXPECT_EQ(rows["gyro_A"].size(), 9u);
}

TEST(CountsTest, SimulateWritesCountsWithTheNominalConversion) {
  const fs::path dir = TempDir("sim");
  const Result r = RunSimucal("simulate --out " + dir.string() +
                              " --rate_hz 10 --static_s 2 --turn_s 3 --move_s 1 --output increment "
                              "--gyro_unit counts --acc_unit counts --nominal_gyro_scale 1000,1000,2000");
  ASSERT_EQ(r.code, 0) << r.out;
  const CampaignConfig c = ReadCampaignYaml((dir / "campaign.yaml").string());
  EXPECT_EQ(c.gyro_unit, "counts");
  EXPECT_EQ(c.acc_unit, "counts");
  ASSERT_TRUE(c.nominal);
  EXPECT_EQ(c.nominal->gyro_scale, (std::array<double, 3>{1000, 1000, 2000}));
  EXPECT_EQ(c.nominal->acc_scale, (std::array<double, 3>{414, 414, 414}));  // the default
  const Result bad = RunSimucal("simulate --out " + (dir / "x").string() + " --gyro_unit rpm");
  EXPECT_NE(bad.code, 0);
  EXPECT_THAT(bad.out, HasSubstr("--gyro_unit must be rad/s, deg/s, deg/h or counts"));
}

}  // namespace
}  // namespace simucal
