// Temperature in the data (issue 17): the thermometer columns of imu.csv
// (contract "Extensions": temp_c, or temp_gyro_c and temp_acc_c, after the
// six sensor columns), through the text reader, the writer, the binary
// cache, and into the statics' and turns' mean temperatures.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "src/data/io/campaign_io.h"
#include "src/data/measurements.h"
#include "src/plan/plan.h"
#include "tests/input_error.h"

namespace simucal {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing_errors::ErrorOf;

class ThermalDataTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = "/tmp/simucal_thermal_data_test_" + std::to_string(::getpid()) + "/" + info->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(fs::path(dir_).parent_path()); }
  std::string Write(const std::string& name, const std::string& text) const {
    const std::string path = dir_ + "/" + name;
    std::ofstream(path, std::ios::binary) << text;
    return path;
  }
  std::string dir_;
};

TEST_F(ThermalDataTest, OneThermometerIsReadWrittenAndCached) {
  const std::string path = Write("imu.csv",
                                 "t,gx,gy,gz,ax,ay,az,temp_c\n"
                                 "0.00,0,0,0,0,9.8,0,24.5\n"
                                 "0.01,0,0,0,0,9.8,0,24.75\n"
                                 "0.02,0,0,0,0,9.8,0,-40.125\n");
  const ImuLog log = ReadImuCsv(path, OutputKind::kRate);
  ASSERT_TRUE(log.HasTemperature());
  EXPECT_EQ(log.temp_gyro_c, (std::vector<double>{24.5, 24.75, -40.125}));
  EXPECT_TRUE(log.temp_acc_c.empty());
  EXPECT_EQ(log.AccTempC(2), -40.125);  // one thermometer for both triads
  // Every reading path keeps them: the chunked parser on several threads
  // leaves a log with thermometers to the sequential one.
  EXPECT_EQ(ReadImuCsv(path, OutputKind::kRate, 2).temp_gyro_c, log.temp_gyro_c);

  const std::string copy = dir_ + "/copy.csv";
  WriteImuCsv(log, copy);
  const ImuLog back = ReadImuCsv(copy, OutputKind::kRate);
  EXPECT_EQ(back.temp_gyro_c, log.temp_gyro_c);
  EXPECT_TRUE(back.temp_acc_c.empty());

  std::string warning;
  const std::string cache_dir = dir_ + "/cache";
  ReadImuCsvCached(path, OutputKind::kRate, cache_dir, &warning);  // writes the cache
  EXPECT_EQ(warning, "");
  const ImuLog cached = ReadImuCsvCached(path, OutputKind::kRate, cache_dir, &warning);
  EXPECT_EQ(cached.temp_gyro_c, log.temp_gyro_c);
  EXPECT_EQ(cached.t, log.t);
  // Streaming from the cache reads the sensor columns only, and all of them.
  size_t streamed = 0;
  bool from_cache = false;
  StreamImuCsvCached(path, OutputKind::kRate, cache_dir,
                     [&](const ImuBlock& b) {
                       streamed += b.size;
                       EXPECT_EQ(b.v[1][4], 9.8);
                       return true;
                     },
                     &from_cache);
  EXPECT_TRUE(from_cache);
  EXPECT_EQ(streamed, 3u);
}

TEST_F(ThermalDataTest, TwoThermometersOneATriad) {
  const std::string path = Write("imu.csv",
                                 "t,dthx,dthy,dthz,dvx,dvy,dvz,temp_gyro_c,temp_acc_c\n"
                                 "0,0,0,0,0,0.098,0,30,31\n"
                                 "0.01,0,0,0,0,0.098,0,30.5,31.5\n");
  const ImuLog log = ReadImuCsv(path, OutputKind::kIncrement);
  EXPECT_EQ(log.temp_gyro_c, (std::vector<double>{30, 30.5}));
  EXPECT_EQ(log.temp_acc_c, (std::vector<double>{31, 31.5}));
  const std::string copy = dir_ + "/copy.csv.gz";
  WriteImuCsv(log, copy);
  const ImuLog back = ReadImuCsv(copy, OutputKind::kIncrement);
  EXPECT_EQ(back.temp_acc_c, log.temp_acc_c);
  std::string warning;
  ReadImuCsvCached(path, OutputKind::kIncrement, dir_ + "/cache", &warning);
  EXPECT_EQ(ReadImuCsvCached(path, OutputKind::kIncrement, dir_ + "/cache", &warning).temp_acc_c, log.temp_acc_c);
}

TEST_F(ThermalDataTest, NoThermometerNoTemperatures) {
  const ImuLog log = ReadImuCsv(Write("imu.csv", "t,gx,gy,gz,ax,ay,az,extra\n0,0,0,0,0,9.8,0,x\n1,0,0,0,0,9.8,0,y\n"),
                                OutputKind::kRate);
  EXPECT_FALSE(log.HasTemperature());
}

TEST_F(ThermalDataTest, BadTemperatureColumnsNameFileLineAndProblem) {
  std::string path = Write("a.csv", "t,gx,gy,gz,ax,ay,az,temp_c\n0,0,0,0,0,9.8,0,25\n0.01,0,0,0,0,9.8,0,warm\n");
  EXPECT_EQ(ErrorOf([&] { ReadImuCsv(path, OutputKind::kRate); }),
            path + ":3: column 'temp_c': 'warm' is not a number");
  path = Write("b.csv", "t,temp_c,gx,gy,gz,ax,ay,az\n0,25,0,0,0,0,9.8,0\n");
  EXPECT_EQ(ErrorOf([&] { ReadImuCsv(path, OutputKind::kRate); }),
            path + ":1: column 'temp_c' is column 2, before the sensor column 'az' (column 8): the temperature "
                   "columns come after the six sensor columns");
  path = Write("c.csv", "t,gx,gy,gz,ax,ay,az,temp_gyro_c\n0,0,0,0,0,9.8,0,25\n");
  EXPECT_THAT(ErrorOf([&] { ReadImuCsv(path, OutputKind::kRate); }),
              HasSubstr(path + ":1: column 'temp_gyro_c' without 'temp_acc_c'"));
  path = Write("d.csv", "t,gx,gy,gz,ax,ay,az,temp_c,temp_acc_c\n0,0,0,0,0,9.8,0,25,25\n");
  EXPECT_THAT(ErrorOf([&] { ReadImuCsv(path, OutputKind::kRate); }),
              HasSubstr(path + ":1: columns 'temp_c' and 'temp_acc_c' both"));
  path = Write("e.csv", "# comment\nt,gx,gy,gz,ax,ay,az,temp_c\n0,0,0,0,0,9.8,0,25\n0.01,0,0,0,0,9.8,0,-300\n");
  EXPECT_EQ(ErrorOf([&] { ReadImuCsv(path, OutputKind::kRate); }),
            path + ":4: column 'temp_c': -300 degC is below absolute zero (-273.15 degC): temperatures are in degC");
  // A kelvin column: 298.15 is no IMU's temperature in degC; 200 degC is
  // the last one read.
  path = Write("k.csv", "t,gx,gy,gz,ax,ay,az,temp_c\n0,0,0,0,0,9.8,0,200\n0.01,0,0,0,0,9.8,0,298.15\n");
  EXPECT_EQ(ErrorOf([&] { ReadImuCsv(path, OutputKind::kRate); }),
            path + ":3: column 'temp_c': 298.15 degC is beyond any IMU's operating temperature (200 degC at most): "
                   "kelvin? temperatures are in degC (subtract 273.15 from kelvin)");
  path = Write("f.csv", "t,gx,gy,gz,ax,ay,az,temp_c\n0,0,0,0,0,9.8,0,25\n0.01,0,0,0,0,9.8,0\n");
  EXPECT_THAT(ErrorOf([&] { ReadImuCsv(path, OutputKind::kRate); }), HasSubstr(path + ":3:"));
}

// A static's and a turn's temperature are the dt-weighted means of their
// samples' (exact arithmetic here: a ramp of 0.5 degC a sample).
TEST_F(ThermalDataTest, StaticsAndTurnsCarryTheirMeanTemperature) {
  std::string text = "t,gx,gy,gz,ax,ay,az,temp_c\n";
  for (int k = 0; k <= 30; ++k) {
    // A little noise on every channel (one constant over the log is a dead
    // one, one flat at its extreme a saturated one).
    const double noise = k % 2 == 0 ? 1e-6 : -1e-6;
    const double rate = (k > 10 && k <= 20 ? 0.3 : 0.0) + noise;
    const std::string n = k % 2 == 0 ? "0.000001" : "-0.000001";
    text += std::to_string(k * 0.1) + "," + std::to_string(rate) + "," + n + "," + n + "," + n + "," + (k % 2 == 0 ? "9.800001" : "9.799999") + "," + n + "," +
            std::to_string(20.0 + 0.5 * k) + "\n";
  }
  const ImuLog log = ReadImuCsv(Write("imu.csv", text), OutputKind::kRate);
  Plan plan;
  Step s0, r1, s1;
  s0.id = "S0";
  s0.kind = StepKind::kStatic;
  r1.id = "R1";
  r1.kind = StepKind::kRotation;
  s1.id = "S1";
  s1.kind = StepKind::kStatic;
  plan.steps = {s0, r1, s1};
  Segments seg;
  seg.rows = {{"S0", 0.05, 1.05, 0, ""}, {"R1", 1.05, 2.05, 0, ""}, {"S1", 2.05, 3.05, 0, ""}};
  const RunMeasurements m = ExtractMeasurements(log, seg, plan, "imu.csv");
  ASSERT_EQ(m.statics.size(), 2u);
  ASSERT_EQ(m.turns.size(), 1u);
  ASSERT_TRUE(m.statics[0].temp_gyro_c.has_value());
  EXPECT_NEAR(*m.statics[0].temp_gyro_c, 20.0 + 0.5 * 5.5, 1e-9);  // samples 1..10
  EXPECT_NEAR(*m.statics[0].temp_acc_c, 20.0 + 0.5 * 5.5, 1e-9);
  EXPECT_NEAR(*m.turns[0].temp_gyro_c, 20.0 + 0.5 * 15.5, 1e-9);   // samples 11..20
  EXPECT_NEAR(*m.statics[1].temp_gyro_c, 20.0 + 0.5 * 25.5, 1e-9);  // samples 21..30
}

}  // namespace
}  // namespace simucal
