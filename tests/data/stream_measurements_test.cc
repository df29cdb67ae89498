// Long logs (issue 17): ExtractMeasurementsStreamed, which reduces the
// statics and keeps only the turns' samples as the log streams past, gives
// the measurements, notes and errors of ExtractMeasurements on the whole
// log, bit for bit (the same sums in the same order, over several passes),
// and calibrate --stream_min_mb 0 the same REPORT numbers as the route
// that reads the log.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "src/base/error.h"
#include "src/data/io/campaign_io.h"
#include "src/data/log_temperature.h"
#include "src/data/measurements.h"
#include "src/sim/simulator.h"
#include "tests/cli_helpers.h"

namespace simucal {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

fs::path TempDir(const std::string& name) { return testing_cli::TempPath("simucal_stream_test", name); }

// A 50 Hz campaign of 20 s statics, nav noise; with a thermometer column
// when temperature_c is given, ramping at ramp_c_per_min when given.
SimulatedCampaign Campaign(OutputKind output = OutputKind::kRate, std::vector<double> temperatures_c = {},
                           std::vector<double> ramp_c_per_min = {}) {
  SimulatorOptions o;
  o.seed = 5;
  o.rate_hz = 50.0;
  o.static_s = 20.0;
  o.turn_s = 5.0;
  o.move_s = 2.0;
  o.output = output;
  o.temperatures_c = std::move(temperatures_c);
  o.ramp_c_per_min = std::move(ramp_c_per_min);
  return Simulate(o);
}

// The two routes on the log as written to imu.csv (so that both read the
// same printed values): the log read whole, and streamed as LoadCampaign
// streams a long log (read ahead on a second thread, through the SI
// conversion).
struct Routes {
  RunMeasurements read, streamed;
  ImuLog back;  // the log as read from imu.csv
};
SampleStream StreamOf(const std::string& path, OutputKind kind) {
  CampaignConfig config;
  config.output = kind;
  return [path, config](const ImuBlockSink& sink) {
    StreamReadAhead([&](const ImuBlockSink& s) { StreamImuSi(path, config, "", s, nullptr); }, sink);
  };
}
Routes BothRoutes(const ImuLog& log, const Segments& segments, const Plan& plan, const std::string& name,
                  const MeasurementOptions& options = {}) {
  const std::string path = TempDir(name).string();
  WriteImuCsv(log, path);
  const ImuLog back = ReadImuCsv(path, log.kind);
  Routes r;
  r.back = back;
  r.read = ExtractMeasurements(back, segments, plan, path, options);
  r.streamed = ExtractMeasurementsStreamed(StreamOf(path, log.kind), log.kind, segments, plan, path, options);
  return r;
}

// Every field equal: the same arithmetic in the same order gives the same bits.
void ExpectSame(const RunMeasurements& a, const RunMeasurements& b) {
  EXPECT_EQ(a.median_dt_s, b.median_dt_s);
  EXPECT_EQ(a.t_begin_s, b.t_begin_s);
  EXPECT_EQ(a.t_end_s, b.t_end_s);
  EXPECT_EQ(a.log_samples, b.log_samples);
  EXPECT_EQ(a.notes, b.notes);
  ASSERT_EQ(a.statics.size(), b.statics.size());
  for (size_t k = 0; k < a.statics.size(); ++k) {
    const StaticMeasurement &x = a.statics[k], &y = b.statics[k];
    SCOPED_TRACE(x.id);
    EXPECT_EQ(x.id, y.id);
    EXPECT_EQ(x.step, y.step);
    EXPECT_EQ(x.samples, y.samples);
    EXPECT_EQ(x.duration_s, y.duration_s);
    EXPECT_EQ(x.mean_dt_s, y.mean_dt_s);
    EXPECT_EQ(x.gyro_radps, y.gyro_radps);
    EXPECT_EQ(x.acc_mps2, y.acc_mps2);
    EXPECT_EQ(x.gyro_sample_sigma_radps, y.gyro_sample_sigma_radps);
    EXPECT_EQ(x.acc_sample_sigma_mps2, y.acc_sample_sigma_mps2);
    EXPECT_EQ(x.gyro_density_rad_sqrt_s, y.gyro_density_rad_sqrt_s);
    EXPECT_EQ(x.acc_density_mps_sqrt_s, y.acc_density_mps_sqrt_s);
    EXPECT_EQ(x.noise_blocks, y.noise_blocks);
    EXPECT_EQ(x.temp_gyro_c, y.temp_gyro_c);
    EXPECT_EQ(x.temp_acc_c, y.temp_acc_c);
  }
  ASSERT_EQ(a.turns.size(), b.turns.size());
  for (size_t k = 0; k < a.turns.size(); ++k) {
    const TurnMeasurement &x = a.turns[k], &y = b.turns[k];
    SCOPED_TRACE(x.id);
    EXPECT_EQ(x.id, y.id);
    EXPECT_EQ(x.step, y.step);
    EXPECT_EQ(x.static_before, y.static_before);
    EXPECT_EQ(x.static_after, y.static_after);
    EXPECT_EQ(x.dtheta, y.dtheta);
    EXPECT_EQ(x.dv, y.dv);
    EXPECT_EQ(x.dt_s, y.dt_s);
    EXPECT_EQ(x.duration_s, y.duration_s);
    EXPECT_EQ(x.t_start, y.t_start);
    EXPECT_EQ(x.t_end, y.t_end);
    EXPECT_EQ(x.temp_gyro_c, y.temp_gyro_c);
    EXPECT_EQ(x.temp_acc_c, y.temp_acc_c);
  }
}

TEST(StreamMeasurementsTest, RateAndIncrementLogsGiveTheSameMeasurements) {
  for (OutputKind kind : {OutputKind::kRate, OutputKind::kIncrement}) {
    const SimulatedCampaign c = Campaign(kind);
    const Routes r = BothRoutes(c.runs[0].log, c.runs[0].segments, c.plan, "plain.csv");
    ASSERT_FALSE(r.read.statics.empty());
    EXPECT_GT(r.read.statics[0].noise_blocks, 0);
    ExpectSame(r.read, r.streamed);
  }
}

TEST(StreamMeasurementsTest, ThermometersAreReducedPerStaticAndTurn) {
  const SimulatedCampaign c = Campaign(OutputKind::kRate, {35.0});
  ASSERT_TRUE(c.runs[0].log.HasTemperature());
  const Routes r = BothRoutes(c.runs[0].log, c.runs[0].segments, c.plan, "thermal.csv");
  ASSERT_TRUE(r.streamed.statics[0].temp_gyro_c.has_value());
  // The soak temperature within the thermometer's noise (0.05 degC a sample).
  EXPECT_NEAR(*r.streamed.statics[0].temp_gyro_c, 35.0, 0.05);
  ExpectSame(r.read, r.streamed);
}

// The thermal fit's inputs on a streamed log (issue 17): the passes give
// the mean temperature, thermometer noise and tenths of the log read
// whole, and each static's and turn's temperature slope, bit for bit, with
// one thermometer and with two.
TEST(StreamMeasurementsTest, ThermometerSummaryIsTheWholeLogsBitForBit) {
  const SimulatedCampaign c = Campaign(OutputKind::kRate, {-40.0}, {5.0});
  for (bool two : {false, true}) {
    SCOPED_TRACE(two ? "temp_gyro_c and temp_acc_c" : "temp_c");
    ImuLog log = c.runs[0].log;
    ASSERT_TRUE(log.HasTemperature());
    if (two) {  // an accelerometer thermometer 1.5 degC warmer, with noise of its own
      log.temp_acc_c = log.temp_gyro_c;
      for (size_t i = 0; i < log.size(); ++i) log.temp_acc_c[i] += 1.5 + 0.02 * std::sin(0.9 * static_cast<double>(i));
    }
    const Routes r = BothRoutes(log, c.runs[0].segments, c.plan, two ? "two.csv" : "one.csv");
    EXPECT_FALSE(r.read.temperature.has_value());  // a log in memory has its columns
    ASSERT_TRUE(r.streamed.temperature.has_value());
    const LogTemperature whole = LogTemperatureOf(r.back), &streamed = *r.streamed.temperature;
    EXPECT_EQ(streamed.two_thermometers, two);
    EXPECT_EQ(streamed.samples, r.back.size());
    EXPECT_EQ(streamed.mean_c, whole.mean_c);
    EXPECT_EQ(streamed.noise_c, whole.noise_c);
    EXPECT_EQ(streamed.tenths_c, whole.tenths_c);
    ASSERT_EQ(streamed.tenths_c.size(), 10u);
    // Each triad's own (a thermometer stuck in one triad shows there).
    EXPECT_EQ(streamed.triad_mean_c, whole.triad_mean_c);
    EXPECT_EQ(streamed.triad_tenths_c, whole.triad_tenths_c);
    EXPECT_NEAR(whole.triad_mean_c[1] - whole.triad_mean_c[0], two ? 1.5 : 0.0, 0.01);
    EXPECT_NEAR(0.5 * (whole.triad_mean_c[0] + whole.triad_mean_c[1]), whole.mean_c, 1e-9);
    ASSERT_EQ(whole.triad_tenths_c[1].size(), 10u);
    EXPECT_NEAR(whole.triad_tenths_c[1][3] - whole.triad_tenths_c[0][3], two ? 1.5 : 0.0, 0.01);
    // The simulated thermometer's white noise, 0.05 degC a sample, from
    // some 40 k differences (the median's relative sigma about 1 %; the
    // ramp adds 0.0017 degC a sample, the printed 4 decimals 3e-5 degC):
    // within 10 %. With two, the larger (the accelerometer's, with its
    // added sine) counts.
    if (!two) EXPECT_NEAR(streamed.noise_c, 0.05, 0.005);
    EXPECT_GT(streamed.tenths_c.back() - streamed.tenths_c.front(), 10.0);  // 5 degC/min over some 10 min
    ASSERT_EQ(streamed.static_slope.size(), r.read.statics.size());
    for (size_t k = 0; k < r.read.statics.size(); ++k) {
      const TemperatureSlope w = TemperatureSlopeOf(r.back, r.read.statics[k].t_start, r.read.statics[k].t_end);
      EXPECT_EQ(streamed.static_slope[k].rate_c_per_s, w.rate_c_per_s) << r.read.statics[k].id;
      EXPECT_EQ(streamed.static_slope[k].stt_s2, w.stt_s2) << r.read.statics[k].id;
      // The ramp, 5 degC/min, within 5 sigma of the slope (noise / sqrt(stt)).
      EXPECT_NEAR(w.rate_c_per_s, 5.0 / 60.0, 5.0 * 0.05 / std::sqrt(w.stt_s2)) << r.read.statics[k].id;
    }
    ASSERT_EQ(streamed.turn_slope.size(), r.read.turns.size());
    for (size_t k = 0; k < r.read.turns.size(); ++k) {
      const TemperatureSlope w = TemperatureSlopeOf(r.back, r.read.turns[k].t_start, r.read.turns[k].t_end);
      EXPECT_EQ(streamed.turn_slope[k].rate_c_per_s, w.rate_c_per_s) << r.read.turns[k].id;
      EXPECT_EQ(streamed.turn_slope[k].stt_s2, w.stt_s2) << r.read.turns[k].id;
    }
    ExpectSame(r.read, r.streamed);
  }
}

TEST(StreamMeasurementsTest, GapsKnocksAndJitterGiveTheSameMeasurementsAndNotes) {
  const SimulatedCampaign c = Campaign();
  ImuLog log = c.runs[0].log;
  const Segments& segments = c.runs[0].segments;
  // Times jittered by up to 0.1 ms: more than 256 distinct intervals, whose
  // median the streamed route selects over further passes.
  for (size_t i = 0; i < log.size(); ++i) log.t[i] += 1e-4 * std::sin(0.7 * static_cast<double>(i));
  // A gap of 3 samples inside the first static and 2 inside the first turn,
  // and the first sample of the second static after a gap.
  auto erase_at = [&](double t, int count) {
    size_t i = 0;
    while (log.t[i] < t) ++i;
    log.t.erase(log.t.begin() + static_cast<std::ptrdiff_t>(i), log.t.begin() + static_cast<std::ptrdiff_t>(i + count));
    log.v.erase(log.v.begin() + static_cast<std::ptrdiff_t>(i), log.v.begin() + static_cast<std::ptrdiff_t>(i + count));
  };
  size_t first_turn = 0;
  while (c.plan.steps[first_turn].is_static()) ++first_turn;
  const Segment& s0 = *segments.Find(c.plan.steps[0].id);
  const Segment& s1 = *segments.Find(c.plan.steps[1].id);
  ASSERT_TRUE(c.plan.steps[1].is_static());
  const Segment& turn = *segments.Find(c.plan.steps[first_turn].id);
  erase_at(0.5 * (s0.t_start + s0.t_end), 3);
  erase_at(0.5 * (turn.t_start + turn.t_end), 2);
  erase_at(s1.t_start - 0.05, 3);
  MeasurementOptions options;
  options.excluded = {{s1.t_start + 5.0, s1.t_start + 6.0}};  // a knock left out
  const Routes r = BothRoutes(log, segments, c.plan, "gaps.csv", options);
  EXPECT_EQ(r.read.notes.size(), 3u);  // the static's gap, the knock, the turn's bridge
  ExpectSame(r.read, r.streamed);
}

TEST(StreamMeasurementsTest, ErrorsAreTheSame) {
  const SimulatedCampaign c = Campaign();
  ImuLog log = c.runs[0].log;
  // A gap of 200 samples inside the second static: more than tolerated.
  const Segment& s1 = *c.runs[0].segments.Find(c.plan.steps[1].id);
  size_t i = 0;
  while (log.t[i] < s1.t_start + 5.0) ++i;
  log.t.erase(log.t.begin() + static_cast<std::ptrdiff_t>(i), log.t.begin() + static_cast<std::ptrdiff_t>(i + 200));
  log.v.erase(log.v.begin() + static_cast<std::ptrdiff_t>(i), log.v.begin() + static_cast<std::ptrdiff_t>(i + 200));
  const std::string path = TempDir("error.csv").string();
  WriteImuCsv(log, path);
  const ImuLog back = ReadImuCsv(path, log.kind);
  auto error_of = [](const std::function<void()>& f) -> std::string {
    try {
      f();
    } catch (const InputError& e) {
      return e.what();
    }
    return "no error";
  };
  const SampleStream stream = StreamOf(path, log.kind);
  const std::string read = error_of([&] { ExtractMeasurements(back, c.runs[0].segments, c.plan, path); });
  EXPECT_THAT(read, HasSubstr("200 missing samples) inside step '" + s1.step + "'"));
  EXPECT_EQ(read, error_of([&] { ExtractMeasurementsStreamed(stream, log.kind, c.runs[0].segments, c.plan, path); }));
  // A plan step without a row, in a log without gaps.
  const std::string clean = TempDir("clean.csv").string();
  WriteImuCsv(c.runs[0].log, clean);
  Segments missing = c.runs[0].segments;
  missing.rows.pop_back();
  const ImuLog clean_log = ReadImuCsv(clean, log.kind);
  const std::string no_row = error_of([&] { ExtractMeasurements(clean_log, missing, c.plan, clean); });
  EXPECT_THAT(no_row, HasSubstr("no segment for plan step"));
  EXPECT_EQ(no_row,
            error_of([&] {
              ExtractMeasurementsStreamed(StreamOf(clean, log.kind), log.kind, missing, c.plan, clean);
            }));
  // segments.csv on another time base (absolute times against times from
  // the log's start): the refusal LoadCampaign gives a log it reads, here
  // once the stream's first pass knows the log's span.
  Segments absolute = c.runs[0].segments;
  absolute.path = "run01/segments.csv";
  for (Segment& row : absolute.rows) {
    row.t_start += 1.7e9;
    row.t_end += 1.7e9;
  }
  const std::string other_base = error_of([&] {
    CheckSegmentsWithinSpan(absolute, clean_log.t.front(), clean_log.t.back(), clean);
  });
  EXPECT_THAT(other_base, HasSubstr("run01/segments.csv:"));
  EXPECT_THAT(other_base, HasSubstr("as every step does: the two files keep time on different bases"));
  EXPECT_EQ(other_base, error_of([&] {
              ExtractMeasurementsStreamed(StreamOf(clean, log.kind), log.kind, absolute, c.plan, clean);
            }));
  // A dead channel (gyro z 0 throughout): the same refusal streamed.
  ImuLog dead = c.runs[0].log;
  for (auto& v : dead.v) v[2] = 0.0;
  const std::string dead_path = TempDir("dead.csv").string();
  WriteImuCsv(dead, dead_path);
  const ImuLog dead_back = ReadImuCsv(dead_path, dead.kind);
  const std::string dead_read = error_of([&] { ExtractMeasurements(dead_back, c.runs[0].segments, c.plan, dead_path); });
  EXPECT_THAT(dead_read, HasSubstr("holds 0 in all"));
  EXPECT_THAT(dead_read, HasSubstr("a dead or unconnected gyro channel"));
  EXPECT_EQ(dead_read, error_of([&] {
              ExtractMeasurementsStreamed(StreamOf(dead_path, dead.kind), dead.kind, c.runs[0].segments, c.plan,
                                          dead_path);
            }));
}

// calibrate with every log streamed (--stream_min_mb 0) against the route
// that reads the logs: the same parameters and sigmas, bit for bit; the
// streamed run says so in a note.
TEST(StreamMeasurementsTest, CalibrateStreamedGivesTheSameReport) {
  const fs::path dir = TempDir("campaign");
  fs::remove_all(dir);
  ASSERT_EQ(testing_cli::RunSimucal("simulate --out " + dir.string() +
                                    " --seed 7 --rate_hz 50 --runs 1 --temperatures_c 30")
                .code,
            0);
  const fs::path read = TempDir("read.json"), streamed = TempDir("streamed.json");
  ASSERT_EQ(
      testing_cli::RunSimucal("calibrate --quiet --campaign " + dir.string() + " --out " + read.string()).code, 0);
  const testing_cli::Result r = testing_cli::RunSimucal("calibrate --quiet --stream_min_mb 0 --campaign " +
                                                        dir.string() + " --out " + streamed.string());
  ASSERT_EQ(r.code, 0) << r.out;
  nlohmann::json a = nlohmann::json::parse(std::ifstream(read)), b = nlohmann::json::parse(std::ifstream(streamed));
  ASSERT_EQ(a["runs"].size(), 1u);
  EXPECT_EQ(a["runs"][0]["parameters"], b["runs"][0]["parameters"]);
  EXPECT_EQ(a["runs"][0]["fit"]["sigma_scale"], b["runs"][0]["fit"]["sigma_scale"]);
  EXPECT_EQ(a["runs"][0]["sample_rate_hz"], b["runs"][0]["sample_rate_hz"]);
  EXPECT_THAT(b["runs"][0]["notes"].dump(), HasSubstr("log streamed"));
  EXPECT_THAT(a["runs"][0]["notes"].dump(), ::testing::Not(HasSubstr("log streamed")));
}

}  // namespace
}  // namespace simucal
