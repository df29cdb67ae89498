// Raw sensor units: conversion to SI, the hints for a wrong unit, and the
// run-to-run statistics' chi-square tail.
#include <cmath>
#include <filesystem>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "src/base/error.h"
#include "src/data/io/campaign_io.h"
#include "src/base/statistics.h"
#include "src/report/run_stats.h"
#include "src/data/sensor_units.h"
#include "src/sim/simulator.h"

namespace simucal {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;

SimulatedCampaign Small(OutputKind kind) {
  SimulatorOptions o;
  o.seed = 8;
  o.rate_hz = 20.0;
  o.static_s = 3.0;
  o.turn_s = 4.0;
  o.move_s = 1.0;
  o.output = kind;
  return Simulate(o);
}

// Rewrites a log in other units: raw = si * per_si (+ offset, times dt for increments).
ImuLog ToRaw(const ImuLog& si, double gyro_per_si, double acc_per_si, double offset) {
  ImuLog raw = si;
  for (size_t i = 0; i < raw.size(); ++i) {
    const double dt = i > 0 ? raw.t[i] - raw.t[i - 1] : raw.t[1] - raw.t[0];
    const double per = raw.kind == OutputKind::kIncrement ? dt : 1.0;
    for (int j = 0; j < 3; ++j) {
      raw.v[i][j] = si.v[i][j] * gyro_per_si + offset * per;
      raw.v[i][3 + j] = si.v[i][3 + j] * acc_per_si + offset * per;
    }
  }
  return raw;
}

TEST(UnitsTest, CountsDegreesAndGConvertBackToSi) {
  for (OutputKind kind : {OutputKind::kRate, OutputKind::kIncrement}) {
    const SimulatedCampaign c = Small(kind);
    const ImuLog& si = c.runs[0].log;
    CampaignConfig counts = c.config;
    counts.gyro_unit = counts.acc_unit = "counts";
    NominalConversion n;
    n.gyro_offset = {32768, 32768, 32768};
    n.acc_offset = {32768, 32768, 32768};
    n.gyro_scale = {4770, 4770, 4770};
    n.acc_scale = {414, 414, 414};
    counts.nominal = n;
    ImuLog raw = ToRaw(si, 4770.0, 414.0, 32768.0);
    ConvertLogToSi(counts, &raw);
    CampaignConfig degrees = c.config;
    degrees.gyro_unit = "deg/s";
    degrees.acc_unit = "g";
    ImuLog deg = ToRaw(si, 180.0 / kPi, 1.0 / kStandardGravityMps2, 0.0);
    ConvertLogToSi(degrees, &deg);
    for (size_t i = 1; i < si.size(); ++i) {
      for (int j = 0; j < 6; ++j) {
        // Rounding only: the offset of 32768 counts costs about 1e-16 * 32768 / 414.
        EXPECT_NEAR(raw.v[i][j], si.v[i][j], 1e-11) << i << " " << j;
        EXPECT_NEAR(deg.v[i][j], si.v[i][j], 1e-14 * (1.0 + std::abs(si.v[i][j]))) << i << " " << j;
      }
    }
  }
}

TEST(UnitsTest, AWrongUnitIsCaughtWithAHint) {
  const SimulatedCampaign c = Small(OutputKind::kRate);
  const SimulatedRun& run = c.runs[0];
  // Degrees and g declared as SI.
  const ImuLog deg = ToRaw(run.log, 180.0 / kPi, 1.0, 0.0);
  const RunMeasurements md = ExtractMeasurements(deg, run.segments, c.plan, "imu.csv");
  try {
    CheckPlausibleUnits(md, &c.plan, c.site, "imu.csv");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("rotation 'S1R1' integrates to"));
    EXPECT_THAT(e.what(), HasSubstr("look like degrees"));
  }
  const ImuLog g = ToRaw(run.log, 1.0, 1.0 / kStandardGravityMps2, 0.0);
  const RunMeasurements mg = ExtractMeasurements(g, run.segments, c.plan, "imu.csv");
  try {
    CheckPlausibleUnits(mg, &c.plan, c.site, "imu.csv");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("static 'A1'"));
    EXPECT_THAT(e.what(), HasSubstr("look like g units"));
  }
  const ImuLog counts = ToRaw(run.log, 1.0, 414.0, 32768.0);
  const RunMeasurements mc = ExtractMeasurements(counts, run.segments, c.plan, "imu.csv");
  EXPECT_THROW(
      {
        try {
          CheckPlausibleUnits(mc, &c.plan, c.site, "imu.csv");
        } catch (const InputError& e) {
          EXPECT_THAT(e.what(), HasSubstr("raw counts"));
          throw;
        }
      },
      InputError);
  // The SI log passes.
  const RunMeasurements ok = ExtractMeasurements(run.log, run.segments, c.plan, "imu.csv");
  EXPECT_NO_THROW(CheckPlausibleUnits(ok, &c.plan, c.site, "imu.csv"));
}

// The same hints from the whole log, before any segmentation (whose
// thresholds are in SI: a log in degrees finds no statics at all), so they
// fire without segments.csv too.
TEST(UnitsTest, AWrongUnitIsCaughtOnTheLogBeforeSegmentation) {
  for (OutputKind kind : {OutputKind::kRate, OutputKind::kIncrement}) {
    const SimulatedCampaign c = Small(kind);
    const ImuLog& si = c.runs[0].log;
    auto error = [&](const ImuLog& log, const Plan* plan) {
      try {
        CheckPlausibleLogUnits(log, plan, c.site, "imu.csv");
      } catch (const InputError& e) {
        return std::string(e.what());
      }
      return std::string();
    };
    EXPECT_EQ(error(si, &c.plan), "");
    EXPECT_EQ(error(si, nullptr), "");
    // Degrees read as radians: the log turns 180/pi times the plan's turns
    // (and its moves between set-ups).
    EXPECT_THAT(error(ToRaw(si, 180.0 / kPi, 1.0, 0.0), &c.plan),
                AllOf(HasSubstr("imu.csv: the gyros integrate to"), HasSubstr("the gyros look like degrees")));
    EXPECT_THAT(error(ToRaw(si, kPi / 180.0, 1.0, 0.0), &c.plan), HasSubstr("the gyros look like radians"));
    EXPECT_THAT(error(ToRaw(si, 4770.0, 1.0, 0.0), &c.plan), HasSubstr("the gyros look like raw counts"));
    // Without a plan only rates beyond any gyro's range tell (a table turn
    // in degrees, 9 deg/s, would read as a plausible 9 rad/s).
    EXPECT_THAT(error(ToRaw(si, 4770.0, 1.0, 0.0), nullptr), HasSubstr("beyond the 35 rad/s"));
    EXPECT_THAT(error(ToRaw(si, 1.0, 1.0 / kStandardGravityMps2, 0.0), nullptr),
                AllOf(HasSubstr("imu.csv: the specific force over the log"), HasSubstr("look like g units")));
    EXPECT_THAT(error(ToRaw(si, 1.0, 414.0, 32768.0), &c.plan), HasSubstr("look like raw counts"));
  }
}

// Raw counts as the Xsens log's nominal conversion has them, with offsets.
NominalConversion XsensLikeNominal() {
  NominalConversion n;
  n.gyro_offset = n.acc_offset = {100, 200, 300};
  n.gyro_scale = {4770, 4770, 4770};
  n.acc_scale = {414, 414, 414};
  return n;
}

// The accelerometer and gyro data swapped, or one sensor's data given for
// both (import-imutk's --acc and --gyro): once "the accelerometers look
// like g units" or "no static found". The gyro columns read back to raw and
// through the accelerometers' conversion give g at a rest level no gyro
// has; identical columns are named as such. In SI and in counts.
TEST(UnitsTest, SwappedOrRepeatedSensorDataIsNamed) {
  SensorUnits counts;
  counts.gyro_unit = counts.acc_unit = "counts";
  const NominalConversion n = XsensLikeNominal();
  counts.nominal = n;
  for (OutputKind kind : {OutputKind::kRate, OutputKind::kIncrement}) {
    const SimulatedCampaign c = Small(kind);
    for (SensorUnits units : {SensorUnits{}, counts}) {
      units.output = kind;
      // The log as its files hold it (raw), rearranged, then read as the
      // loader reads it (to SI through units).
      auto read = [&](int gyro_from, int acc_from) {
        ImuLog log = c.runs[0].log;
        ConvertLogFromSi(units, &log);
        for (std::array<double, 6>& v : log.v) {
          const std::array<double, 6> raw = v;
          for (int j = 0; j < 3; ++j) {
            v[j] = raw[gyro_from + j];
            v[3 + j] = raw[acc_from + j];
          }
        }
        ConvertLogToSi(units, &log);
        return log;
      };
      auto error = [&](const ImuLog& log) {
        try {
          CheckPlausibleLogUnits(log, &c.plan, c.site, "imu.csv", units);
        } catch (const InputError& e) {
          return std::string(e.what());
        }
        return std::string();
      };
      const std::string where = units.gyro_unit + (kind == OutputKind::kRate ? " rate" : " increment");
      EXPECT_EQ(error(read(0, 3)), "") << where;
      EXPECT_THAT(error(read(3, 0)), HasSubstr("the accelerometer and gyro data look swapped")) << where;
      EXPECT_THAT(error(read(3, 3)), HasSubstr("hold the same numbers")) << where;
      EXPECT_THAT(error(read(0, 0)), HasSubstr("hold the same numbers")) << where;
      // With segments.csv the statics' means tell the same (the whole-log
      // check runs only where the statics are to be found).
      auto statics_error = [&](const ImuLog& log) {
        try {
          const RunMeasurements m = ExtractMeasurements(log, c.runs[0].segments, c.plan, "imu.csv");
          CheckPlausibleUnits(m, &c.plan, c.site, "imu.csv", units);
        } catch (const InputError& e) {
          return std::string(e.what());
        }
        return std::string();
      };
      EXPECT_EQ(statics_error(read(0, 3)), "") << where;
      EXPECT_THAT(statics_error(read(3, 0)),
                  AllOf(HasSubstr("look swapped"), HasSubstr("the statics' means"))) << where;
      EXPECT_THAT(statics_error(read(3, 3)), HasSubstr("hold the same numbers")) << where;
    }
  }
}

TEST(UnitsTest, CampaignInCountsLoadsAsSi) {
  const SimulatedCampaign c = Small(OutputKind::kIncrement);
  const fs::path dir = fs::temp_directory_path() / ("simucal_units_" + std::to_string(getpid()));
  fs::remove_all(dir);
  WriteSimulatedCampaign(c, dir.string(), false);
  CampaignConfig counts = c.config;
  counts.gyro_unit = counts.acc_unit = "counts";
  const NominalConversion n = XsensLikeNominal();
  counts.nominal = n;
  fs::remove(dir / "campaign.yaml");
  WriteCampaignYaml(counts, (dir / "campaign.yaml").string());
  ImuLog raw = c.runs[0].log;
  for (size_t i = 0; i < raw.size(); ++i) {
    const double dt = i > 0 ? raw.t[i] - raw.t[i - 1] : raw.t[1] - raw.t[0];
    for (int j = 0; j < 3; ++j) {
      raw.v[i][j] = raw.v[i][j] * 4770.0 + n.gyro_offset[j] * dt;
      raw.v[i][3 + j] = raw.v[i][3 + j] * 414.0 + n.acc_offset[j] * dt;
    }
  }
  fs::remove(dir / "run01" / "imu.csv");
  WriteImuCsv(raw, (dir / "run01" / "imu.csv").string());
  const Campaign loaded = LoadCampaign(dir.string());
  const ImuLog& back = loaded.runs[0].log;
  for (size_t i = 1; i < back.size(); i += 7) {
    for (int j = 0; j < 6; ++j) {
      // 12 significant digits in the file, on values ~4770 or ~414 times SI.
      EXPECT_NEAR(back.v[i][j], c.runs[0].log.v[i][j], 1e-11 * (1.0 + std::abs(raw.v[i][j]))) << i;
    }
  }
  fs::remove_all(dir);
}

TEST(StatisticsTest, MedianIsTheUpperMiddleAndQuantileTheLower) {
  // An even count: Median takes v[n/2] (the noise and sample-interval
  // estimates have always done so), Quantile(0.5) the rank floor((n-1)/2).
  std::vector<double> even = {4.0, 1.0, 3.0, 2.0};
  EXPECT_EQ(Median(even), 3.0);
  EXPECT_EQ(Quantile(&even, 0.5), 2.0);
  std::vector<double> odd = {5.0, 1.0, 3.0};
  EXPECT_EQ(Median(odd), 3.0);
  EXPECT_EQ(Quantile(&odd, 0.5), 3.0);
  EXPECT_EQ(Quantile(&odd, 1.0), 5.0);
  EXPECT_EQ(Median({}), 0.0);
  EXPECT_NEAR(Rms({3.0, -4.0}), std::sqrt(12.5), 1e-15);
}

TEST(StatisticsTest, ChiSquareUpperTailMatchesTables) {
  // 95 % points of the chi-square distribution.
  EXPECT_NEAR(ChiSquareUpperTail(3.841459, 1), 0.05, 1e-6);
  EXPECT_NEAR(ChiSquareUpperTail(5.991465, 2), 0.05, 1e-6);
  EXPECT_NEAR(ChiSquareUpperTail(18.307038, 10), 0.05, 1e-6);
  EXPECT_NEAR(ChiSquareUpperTail(2.0, 2), std::exp(-1.0), 1e-12);
  EXPECT_NEAR(ChiSquareUpperTail(0.0, 3), 1.0, 0.0);
}

TEST(RunStatsTest, RunsDifferOnlyBeyondTheirErrorBars) {
  std::vector<RunReport> runs(7);
  for (int r = 0; r < 7; ++r) {
    runs[r].name = "run" + std::to_string(r);
    for (int i = 0; i < kNumParams; ++i) {
      runs[r].parameters[i].has_sigma = true;
      runs[r].parameters[i].sigma = 1.0;
      // Parameter 0: spread 10 sigma; the others: within +-1 sigma.
      runs[r].parameters[i].value = (i == 0 ? 10.0 : 0.5) * ((r % 3) - 1);
    }
  }
  const auto stats = RunToRunStats(runs);
  EXPECT_TRUE(stats[0].differs);
  for (int i = 1; i < kNumParams; ++i) EXPECT_FALSE(stats[i].differs) << i;
  EXPECT_EQ(stats[1].degrees_of_freedom, 6);
  EXPECT_NEAR(stats[1].min, -0.5, 0.0);
  EXPECT_NEAR(stats[1].max, 0.5, 0.0);
}

}  // namespace
}  // namespace simucal
