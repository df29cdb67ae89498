// Imperfect logs (issue 15): gaps inside statics and turns, knocks inside
// statics, a log that disagrees with its plan, and the hints for files in
// another layout (delimiters, millisecond time stamps, a truncated .gz).
// Every case checks its message: the file, the line and the hint.
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "src/base/error.h"
#include "src/data/io/campaign_io.h"
#include "src/data/io/file_util.h"
#include "src/data/measurements.h"
#include "src/data/segmentation.h"
#include "src/sim/simulator.h"
#include "tests/cli_helpers.h"

namespace simucal {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;
using testing_cli::Result;
using testing_cli::RunSimucal;

fs::path TempDir(const std::string& name) { return testing_cli::TempPath("simucal_imperfect_test", name); }

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError thrown";
  return "";
}

// ------------------------------------------------------------------ hints

TEST(LayoutHintTest, SemicolonsAndTabsAreNamed) {
  const fs::path semi = TempDir("semi.csv"), tab = TempDir("tab.csv");
  std::ofstream(semi) << "t;gx;gy;gz;ax;ay;az\n0;0;0;0;0;0;9,8\n0,01;0;0;0;0;0;9,8\n";
  std::ofstream(tab) << "t\tgx\tgy\tgz\tax\tay\taz\n0\t0\t0\t0\t0\t0\t9.8\n";
  EXPECT_THAT(ErrorOf([&] { ReadImuCsv(semi.string(), OutputKind::kRate); }),
              HasSubstr(semi.string() + ":1: no column 't' in the header (expected t,gx,gy,gz,ax,ay,az); the header "
                                        "is separated by semicolons, not commas: simucal reads comma-separated files "
                                        "with a decimal point"));
  EXPECT_THAT(ErrorOf([&] { ReadImuCsv(tab.string(), OutputKind::kRate); }),
              HasSubstr(tab.string() + ":1: no column 't' in the header (expected t,gx,gy,gz,ax,ay,az); the header "
                                       "is separated by tabs, not commas"));
  EXPECT_THAT(ErrorOf([&] { ImuCsvKind(semi.string()); }),
              HasSubstr("nor a rate log (t,gx,gy,gz,ax,ay,az); the header is separated by semicolons"));
}

TEST(LayoutHintTest, MillisecondTimeStamps) {
  // 100 Hz written in ms: dt = 10. An IMU's dt in seconds is below 0.5 s.
  ImuLog log;
  for (int i = 0; i < 300; ++i) {
    log.t.push_back(10.0 * i);
    log.v.push_back({0, 0, 0, 0, 0, 9.8});
  }
  const fs::path ms = TempDir("ms.csv"), us = TempDir("us.csv");
  WriteImuCsv(log, ms.string());
  for (double& t : log.t) t *= 1000.0;
  WriteImuCsv(log, us.string());
  EXPECT_EQ(ErrorOf([&] { ReadImuCsv(ms.string(), OutputKind::kRate); }),
            ms.string() + ":3: time stamps look like milliseconds: the median interval of the first 300 samples is "
                          "10, no IMU's sample interval in seconds; column 't' must be in seconds (divide it by 1000)");
  EXPECT_THAT(ErrorOf([&] { ReadImuCsv(us.string(), OutputKind::kRate); }),
              HasSubstr("time stamps look like microseconds"));
  // A slow but plausible log (5 Hz) and a short one of 1 s intervals pass.
  log.t.clear();
  log.v.clear();
  for (int i = 0; i < 300; ++i) log.t.push_back(0.2 * i), log.v.push_back({0, 0, 0, 0, 0, 9.8});
  WriteImuCsv(log, ms.string());
  EXPECT_NO_THROW(ReadImuCsv(ms.string(), OutputKind::kRate));
}

TEST(LayoutHintTest, TruncatedGzipNamesTheFileAndTheLastCompleteLine) {
  ImuLog log;
  for (int i = 0; i < 20000; ++i) {
    log.t.push_back(0.01 * i);
    log.v.push_back({1e-5 * std::sin(i), 2e-5 * std::cos(i), 0, 0.1 * std::sin(0.1 * i), 0, 9.8});
  }
  const fs::path gz = TempDir("imu.csv.gz"), cut = TempDir("cut.csv.gz");
  WriteImuCsv(log, gz.string());
  std::ifstream in(gz, std::ios::binary);
  std::stringstream bytes;
  bytes << in.rdbuf();
  std::ofstream(cut, std::ios::binary) << bytes.str().substr(0, bytes.str().size() / 2);
  const std::string msg = ErrorOf([&] { ReadImuCsv(cut.string(), OutputKind::kRate); });
  EXPECT_THAT(msg, HasSubstr(cut.string() + ": truncated gzip file: the compressed data ends unexpectedly after "
                                            "line "));
  EXPECT_THAT(msg, HasSubstr(", the last complete line read (the file was cut short"));
  EXPECT_THAT(msg, Not(HasSubstr("<fd:")));
  // The line it names is complete in the original and the next one is not
  // wholly in the cut file: what zcat gives of the cut file is that many lines.
  const long named = std::stol(msg.substr(msg.find("after line ") + 11));
  const Result zcat = testing_cli::RunShell("zcat " + cut.string() + " 2>/dev/null | wc -l");
  EXPECT_EQ(named, std::stol(zcat.out));
  EXPECT_GT(named, 1000);
}

// ----------------------------------------------------------------- gaps

// A rate campaign at 50 Hz, 20 s statics, nav noise (or none), seed 3.
SimulatedCampaign Campaign(bool noise, OutputKind output = OutputKind::kRate) {
  SimulatorOptions o;
  o.seed = 3;
  o.rate_hz = 50.0;
  o.static_s = 20.0;
  o.turn_s = 5.0;
  o.move_s = 2.0;
  o.output = output;
  if (!noise) o.noise = NoiseSpec{};
  return Simulate(o);
}

// The log with the file lines of its samples as imu.csv has them (header
// on line 1).
ImuLog WithLines(ImuLog log) {
  log.line.clear();
  for (size_t i = 0; i < log.size(); ++i) log.line.push_back(static_cast<int>(i) + 2);
  return log;
}

// The log without samples [k, k + n).
ImuLog Drop(ImuLog log, size_t k, size_t n) {
  log.t.erase(log.t.begin() + k, log.t.begin() + k + n);
  log.v.erase(log.v.begin() + k, log.v.begin() + k + n);
  log.line.erase(log.line.begin() + k, log.line.begin() + k + n);
  return log;
}

// Index of the first sample after time t.
size_t After(const ImuLog& log, double t) {
  return static_cast<size_t>(std::upper_bound(log.t.begin(), log.t.end(), t) - log.t.begin());
}

TEST(GapTest, AShortGapInsideAStaticIsToleratedAndCounted) {
  const SimulatedCampaign c = Campaign(true);
  const SimulatedRun& run = c.runs[0];
  const Segment* a3 = run.segments.Find("A3");
  const ImuLog gap = Drop(WithLines(run.log), After(run.log, a3->t_start + 7.0), 3);
  const RunMeasurements clean = ExtractMeasurements(run.log, run.segments, c.plan, "imu.csv");
  const RunMeasurements m = ExtractMeasurements(gap, run.segments, c.plan, "imu.csv");
  const int s = m.StaticOfStep(2);
  ASSERT_EQ(m.statics[s].id, "A3");
  // The mean uses the samples there: 3 dropped, and the one after the gap
  // (its interval spans the gap) not used.
  EXPECT_EQ(m.statics[s].samples, clean.statics[s].samples - 4);
  // It is still the static's mean: the clean mean within the noise of the
  // 4 samples left out, sigma sqrt(k / (N (N - k))) of a sample's.
  const double n = clean.statics[s].samples, k = 4;
  for (int j = 0; j < 3; ++j) {
    EXPECT_NEAR(m.statics[s].acc_mps2[j], clean.statics[s].acc_mps2[j],
                5.0 * clean.statics[s].acc_sample_sigma_mps2[j] * std::sqrt(k / (n * (n - k))));
  }
  ASSERT_EQ(m.notes.size(), 1u);
  EXPECT_THAT(m.notes[0], HasSubstr("static 'A3': 3 samples missing in 1 gap (the first at t = "));
  EXPECT_THAT(m.notes[0], HasSubstr("its mean uses the " + std::to_string(m.statics[s].samples) + " samples there"));
  // The segmentation does not cut the static at the gap either.
  const Segments found = FindSegments(gap, &c.plan, SegmentationOptions{}, "imu.csv");
  const Segment* f3 = found.Find("A3");
  ASSERT_NE(f3, nullptr);
  EXPECT_LT(f3->t_start, a3->t_start + 7.0);
  EXPECT_GT(f3->t_end, a3->t_start + 7.1);
  // Longer than --max_static_gap_samples: an error naming the line and the flag.
  MeasurementOptions strict;
  strict.max_static_gap_samples = 2;
  const size_t after = After(gap, a3->t_start + 7.0);
  EXPECT_THAT(ErrorOf([&] { ExtractMeasurements(gap, run.segments, c.plan, "imu.csv", strict); }),
              HasSubstr("imu.csv:" + std::to_string(gap.line[after]) + ": time gap of 0.080000 s (median dt "
                        "0.020000 s, 3 missing samples) inside step 'A3' between t = "));
  EXPECT_THAT(ErrorOf([&] { ExtractMeasurements(gap, run.segments, c.plan, "imu.csv", strict); }),
              HasSubstr("up to 2 missing samples are tolerated inside a static (--max_static_gap_samples)"));
}

TEST(GapTest, AGapInsideATurnOfRatesIsBridgedWithinItsStatedBound) {
  const SimulatedCampaign c = Campaign(false);
  const SimulatedRun& run = c.runs[0];
  const Segment* r1 = run.segments.Find("S1R1");
  const size_t k = After(run.log, 0.5 * (r1->t_start + r1->t_end));  // mid-turn: the rate changes fastest
  const ImuLog gap = Drop(WithLines(run.log), k, 2);
  const RunMeasurements clean = ExtractMeasurements(run.log, run.segments, c.plan, "imu.csv");
  const RunMeasurements m = ExtractMeasurements(gap, run.segments, c.plan, "imu.csv");
  ASSERT_EQ(m.notes.size(), 1u);
  EXPECT_THAT(m.notes[0], HasSubstr("rotation 'S1R1': 2 missing rate samples bridged (2 at t = "));
  EXPECT_THAT(m.notes[0], HasSubstr("the turn angle's error from it is at most "));
  // The bound: half the rate change across the gap times its length.
  const Vec3<double> w0(gap.v[k - 1][0], gap.v[k - 1][1], gap.v[k - 1][2]), w1(gap.v[k][0], gap.v[k][1], gap.v[k][2]);
  const double bound = 0.5 * (w1 - w0).norm() * 2.0 / 50.0;
  EXPECT_GT(bound, 1e-6);  // a gap where the rate changes: the bound is not trivial
  // The integrated rate over the turn, bridged against the true one.
  Vec3<double> sum_clean = Vec3<double>::Zero(), sum = Vec3<double>::Zero();
  const int t = 0;
  ASSERT_EQ(m.turns[t].id, "S1R1");
  for (const Vec3<double>& d : clean.turns[t].dtheta) sum_clean += d;
  for (const Vec3<double>& d : m.turns[t].dtheta) sum += d;
  EXPECT_EQ(m.turns[t].dtheta.size(), clean.turns[t].dtheta.size());  // the samples are back
  EXPECT_NEAR(m.turns[t].duration_s, clean.turns[t].duration_s, 1e-9);
  EXPECT_LE((sum - sum_clean).norm(), bound);
  EXPECT_GT((sum - sum_clean).norm(), 1e-3 * bound);  // and it is an estimate, not the truth
  // More than --max_turn_gap_samples: an error with the flag.
  MeasurementOptions strict;
  strict.max_turn_gap_samples = 1;
  EXPECT_THAT(ErrorOf([&] { ExtractMeasurements(gap, run.segments, c.plan, "imu.csv", strict); }),
              HasSubstr("inside rotation 'S1R1' between t = "));
  EXPECT_THAT(ErrorOf([&] { ExtractMeasurements(gap, run.segments, c.plan, "imu.csv", strict); }),
              HasSubstr("up to 1 missing rate samples are bridged inside a turn (--max_turn_gap_samples)"));
}

TEST(GapTest, AGapInsideATurnOfIncrementsIsRefused) {
  const SimulatedCampaign c = Campaign(false, OutputKind::kIncrement);
  const SimulatedRun& run = c.runs[0];
  const Segment* r1 = run.segments.Find("S1R1");
  const ImuLog log = WithLines(run.log);
  const size_t k = After(log, r1->t_start + 2.0);
  const ImuLog gap = Drop(log, k, 1);
  EXPECT_THAT(ErrorOf([&] { ExtractMeasurements(gap, run.segments, c.plan, "imu.csv"); }),
              HasSubstr("imu.csv:" + std::to_string(gap.line[k]) + ": time gap of 0.040000 s (median dt 0.020000 s, "
                        "1 missing samples) inside rotation 'S1R1' between t = "));
  EXPECT_THAT(ErrorOf([&] { ExtractMeasurements(gap, run.segments, c.plan, "imu.csv"); }),
              HasSubstr("an increment log that lost samples inside a turn lost the angle they held, which nothing "
                        "can recover"));
}

// ----------------------------------------------------------------- knocks

// A knock: the gyros swing out and back within 3 samples (no net turn),
// the accelerometers jolt, around t.
ImuLog Knock(ImuLog log, double t) {
  const size_t k = After(log, t);
  const double swing[3] = {0.05, 0.05, -0.1};
  for (int i = 0; i < 3; ++i) {
    log.v[k + i][0] += swing[i];
    log.v[k + i][4] += 1.0;
  }
  return log;
}

TEST(KnockTest, GivenSegmentsRefuseAKnockUnlessDownweighted) {
  const SimulatedCampaign c = Campaign(true);
  const SimulatedRun& run = c.runs[0];
  const Segment* a3 = run.segments.Find("A3");
  const ImuLog knocked = Knock(run.log, a3->t_start + 8.0);
  SegmentationOptions split;
  EXPECT_THAT(ErrorOf([&] { CheckGivenSegments(knocked, run.segments, &c.plan, split, "segments.csv"); }),
              HasSubstr("static 'A3' (t = "));
  EXPECT_THAT(ErrorOf([&] { CheckGivenSegments(knocked, run.segments, &c.plan, split, "segments.csv"); }),
              HasSubstr("(a knock, rest again at the same level within --seg_max_knock_s? --knock downweight "
                        "leaves it out of the mean)"));
  SegmentationOptions down;
  down.knock = SegmentationOptions::Knock::kDownweight;
  EXPECT_NO_THROW(CheckGivenSegments(knocked, run.segments, &c.plan, down, "segments.csv"));
  const std::vector<KnockFound> knocks = FindKnocks(knocked, run.segments, &c.plan, down, "imu.csv");
  ASSERT_EQ(knocks.size(), 1u);
  EXPECT_EQ(knocks[0].step, "A3");
  EXPECT_LT(knocks[0].t0, a3->t_start + 8.0);
  EXPECT_GT(knocks[0].t1, a3->t_start + 8.06);
  EXPECT_LT(knocks[0].t1 - knocks[0].t0, down.max_knock_s + 2.0 * down.settle_trim_s);
  EXPECT_THAT(knocks[0].note, HasSubstr("static 'A3': a knock at t = "));
  // Left out, the mean is the clean one within the noise of what was left
  // out; kept in, the knock biases it far beyond that.
  MeasurementOptions mo;
  mo.excluded = {{knocks[0].t0, knocks[0].t1}};
  const RunMeasurements clean = ExtractMeasurements(run.log, run.segments, c.plan, "imu.csv");
  const RunMeasurements m = ExtractMeasurements(knocked, run.segments, c.plan, "imu.csv", mo);
  const RunMeasurements biased = ExtractMeasurements(knocked, run.segments, c.plan, "imu.csv");
  const int s = clean.StaticOfStep(2);
  const double n = clean.statics[s].samples, k = n - m.statics[s].samples;
  EXPECT_GT(k, 3);
  const double sigma = clean.statics[s].acc_sample_sigma_mps2[1] * std::sqrt(k / (n * (n - k)));
  EXPECT_NEAR(m.statics[s].acc_mps2[1], clean.statics[s].acc_mps2[1], 5.0 * sigma);
  EXPECT_GT(std::abs(biased.statics[s].acc_mps2[1] - clean.statics[s].acc_mps2[1]), 20.0 * sigma);
  ASSERT_EQ(m.notes.size(), 1u);
  EXPECT_THAT(m.notes[0], HasSubstr("static 'A3': " + std::to_string(static_cast<int>(k)) +
                                    " samples of a knock left out of its mean (--knock downweight)"));
}

TEST(KnockTest, FoundSegmentsSplitOrKeepTheStaticWhole) {
  const SimulatedCampaign c = Campaign(true);
  const SimulatedRun& run = c.runs[0];
  const Segment* a3 = run.segments.Find("A3");
  const double t_knock = a3->t_start + 8.0;
  const ImuLog knocked = Knock(run.log, t_knock);
  // Split: the plan still matches, A3 is its longer part, after the knock.
  SegmentationSummary split_summary;
  const Segments split = FindSegments(knocked, &c.plan, SegmentationOptions{}, "imu.csv", &split_summary);
  const Segment* s3 = split.Find("A3");
  ASSERT_NE(s3, nullptr);
  EXPECT_GT(s3->t_start, t_knock);
  EXPECT_GT(s3->t_end - s3->t_start, 0.4 * (a3->t_end - a3->t_start));  // 12 s after the knock, trimmed
  ASSERT_EQ(split_summary.notes.size(), 2u);
  EXPECT_THAT(split_summary.notes[0], HasSubstr("split a static in two (--knock split)"));
  EXPECT_THAT(split_summary.notes[1], HasSubstr("step 'A3': a knock split its static; its longest part (t = "));
  // Downweight: A3 spans the knock, which FindKnocks then leaves out.
  SegmentationOptions down;
  down.knock = SegmentationOptions::Knock::kDownweight;
  SegmentationSummary down_summary;
  const Segments whole = FindSegments(knocked, &c.plan, down, "imu.csv", &down_summary);
  const Segment* w3 = whole.Find("A3");
  ASSERT_NE(w3, nullptr);
  EXPECT_LT(w3->t_start, t_knock);
  EXPECT_GT(w3->t_end, t_knock + 1.0);
  ASSERT_EQ(down_summary.notes.size(), 1u);
  EXPECT_THAT(down_summary.notes[0], HasSubstr("inside a static: the static kept whole, the knock left out of its "
                                               "mean (--knock downweight)"));
  EXPECT_EQ(FindKnocks(knocked, whole, &c.plan, down, "imu.csv").size(), 1u);
}

// --------------------------------------------------- segment: disagreement

// A campaign without segments.csv whose plan lacks A5 (between two free
// moves): the log has a static too many.
fs::path DisagreeingCampaign(const std::string& name) {
  const fs::path dir = TempDir(name);
  EXPECT_EQ(RunSimucal("simulate --out " + dir.string() + " --seed 4 --static_s 6 --turn_s 4 --move_s 2 --rate_hz 20")
                .code,
            0);
  fs::remove(dir / "run01" / "segments.csv");
  Plan plan = ReadPlanYaml((dir / "plan.yaml").string());
  EXPECT_EQ(plan.steps[4].id, "A5");
  plan.steps.erase(plan.steps.begin() + 4);
  WritePlanYaml(plan, (dir / "plan.yaml").string());
  return dir;
}

TEST(SegmentCommandTest, WritesWhatItFoundWhereTheLogAndThePlanDisagree) {
  const fs::path dir = DisagreeingCampaign("disagree");
  const Result r = RunSimucal("segment --campaign " + dir.string());
  EXPECT_NE(r.code, 0);
  const fs::path found = dir / "run01" / "segments.found.csv";
  EXPECT_THAT(r.out, HasSubstr("step 'A6': an extra move in the log"));
  EXPECT_THAT(r.out, HasSubstr("(wrote what was found to " + found.string() + ", marked where it disagrees"));
  ASSERT_TRUE(fs::exists(found));
  std::ifstream in(found);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  ASSERT_GT(lines.size(), 10u);
  EXPECT_THAT(lines[0], HasSubstr("# simucal segment: the log and plan.yaml DISAGREE (marked below): "));
  // A1..A4 matched, then the mark, then the statics found from the fifth on.
  std::vector<std::string> rows;
  size_t mark = 0;
  for (size_t i = 0; i < lines.size(); ++i) {
    if (lines[i].rfind("# DISAGREES WITH plan.yaml from here: ", 0) == 0) mark = rows.size();
    if (!lines[i].empty() && lines[i][0] != '#') rows.push_back(lines[i].substr(0, lines[i].find(',')));
  }
  ASSERT_GE(rows.size(), 6u);
  EXPECT_EQ(rows[0], "step");
  EXPECT_EQ(std::vector<std::string>(rows.begin() + 1, rows.begin() + 6),
            (std::vector<std::string>{"A1", "A2", "A3", "A4", "found05"}));
  EXPECT_EQ(mark, 5u);
  // It reads as a segments.csv (the comments skipped) for the user to edit.
  EXPECT_EQ(ReadSegmentsCsv(found.string()).rows.size(), rows.size() - 1);
}

TEST(SegmentCommandTest, CalibrateSaysWhereToFindTheSegmentsToEdit) {
  const fs::path dir = DisagreeingCampaign("disagree_cal");
  const Result r = RunSimucal("calibrate --campaign " + dir.string() + " --out " + (dir / "r.json").string());
  EXPECT_NE(r.code, 0);
  EXPECT_THAT(r.out, HasSubstr("(simucal segment writes what it found to run01/segments.found.csv, marked where the "
                               "log and the plan disagree, to edit into segments.csv)"));
  EXPECT_FALSE(fs::exists(dir / "r.json"));
}

TEST(SegmentCommandTest, KnockDownweightNotesInTheReport) {
  const fs::path dir = TempDir("knock_cli");
  ASSERT_EQ(RunSimucal("simulate --out " + dir.string() +
                       " --seed 4 --static_s 20 --turn_s 4 --move_s 2 --rate_hz 50 --output rate")
                .code,
            0);
  const Segments segments = ReadSegmentsCsv((dir / "run01" / "segments.csv").string());
  const double t = segments.Find("A2")->t_start + 5.0;
  ImuLog log = ReadImuCsv((dir / "run01" / "imu.csv").string(), OutputKind::kRate);
  WriteImuCsv(Knock(log, t), (dir / "run01" / "imu.csv").string());
  const std::string report = (dir / "r.json").string();
  Result r = RunSimucal("calibrate --quiet --campaign " + dir.string() + " --out " + report);
  EXPECT_NE(r.code, 0);
  EXPECT_THAT(r.out, HasSubstr("segments.csv:3: static 'A2'"));
  EXPECT_THAT(r.out, HasSubstr("--knock downweight leaves it out of the mean"));
  r = RunSimucal("calibrate --campaign " + dir.string() + " --out " + report + " --knock downweight");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_THAT(r.out, HasSubstr("note: static 'A2': a knock at t = "));
  std::ifstream in(report);
  const nlohmann::json j = nlohmann::json::parse(in);
  ASSERT_TRUE(j["runs"][0].contains("notes"));
  EXPECT_THAT(j["runs"][0]["notes"][0].get<std::string>(), HasSubstr("static 'A2': a knock at t = "));
}

}  // namespace
}  // namespace simucal
