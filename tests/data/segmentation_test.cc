// Automatic segmentation on simulated campaigns: the segments found hold
// only samples of the true statics and turns, the static means they give
// equal those of the true segments within the noise, and every kind of
// disagreement between a log and its plan is reported with the step, the
// time and the reason.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <ostream>
#include <regex>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "src/model/earth.h"
#include "src/plan/plan_make.h"
#include "src/base/error.h"
#include "src/data/io/campaign_io.h"
#include "src/data/measurements.h"
#include "src/data/segmentation.h"
#include "src/sim/simulator.h"
#include "tests/test_campaigns.h"

namespace simucal {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

struct Case {
  const char* preset;
  OutputKind output;
  double rate_hz;
  double static_s;
  bool noise_free = false;
};

std::string Name(const Case& c) {
  return std::string(c.preset) + "_" + OutputKindName(c.output) + "_" +
         std::to_string(static_cast<int>(c.rate_hz)) + "Hz" + (c.noise_free ? "_noise_free" : "");
}
std::string CaseName(const ::testing::TestParamInfo<Case>& info) { return Name(info.param); }
void PrintTo(const Case& c, std::ostream* os) { *os << Name(c); }

SimulatorOptions Options(const Case& c) {
  SimulatorOptions o;
  o.seed = 11;
  o.preset = c.preset;
  o.output = c.output;
  o.rate_hz = c.rate_hz;
  o.static_s = c.static_s;
  if (c.noise_free) o.noise = NoiseSpec{};
  return o;
}

// The message of the InputError that f throws ("" when none).
template <typename F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// The first "t = A .. B s" after `marker` in a message.
std::pair<double, double> TimesAfter(const std::string& message, const std::string& marker) {
  const size_t at = message.find(marker);
  EXPECT_NE(at, std::string::npos) << message;
  std::smatch m;
  const std::string rest = at == std::string::npos ? "" : message.substr(at);
  if (!std::regex_search(rest, m, std::regex(R"(t = ([-0-9.]+) \.\. ([-0-9.]+) s)"))) {
    ADD_FAILURE() << "no time range after '" << marker << "' in: " << message;
    return {0.0, 0.0};
  }
  return {std::stod(m[1]), std::stod(m[2])};
}


class FoundSegmentsTest : public ::testing::TestWithParam<Case> {};

TEST_P(FoundSegmentsTest, HoldOnlyTrueStaticsAndWholeTurnsAndGiveTheSameMeans) {
  const SimulatedCampaign c = Simulate(Options(GetParam()));
  const SimulatedRun& run = c.runs[0];
  const Plan& plan = c.plan;
  const SegmentationOptions options;
  SegmentationSummary summary;
  const Segments found = FindSegments(run.log, &plan, options, "imu.csv", &summary);
  ASSERT_EQ(found.rows.size(), plan.steps.size());
  EXPECT_EQ(summary.statics, 21);
  EXPECT_EQ(summary.turns, 9);

  for (size_t i = 0; i < plan.steps.size(); ++i) {
    const Segment& f = found.rows[i];
    const Segment& t = run.segments.rows[i];
    ASSERT_EQ(f.step, plan.steps[i].id);
    if (plan.steps[i].is_static()) {
      // Inside the true static: a window next to motion is never at rest,
      // so the rest stretch starts no earlier than the simulator's 0.5 s
      // pad of rest before the static, and the 1 s trim exceeds the pad.
      EXPECT_GE(f.t_start, t.t_start) << f.step;
      EXPECT_LE(f.t_end, t.t_end) << f.step;
      // And not cut by more than the trim and a second of detection
      // (a window, and the time the motion takes to exceed the thresholds).
      EXPECT_LE(f.t_start - t.t_start, options.settle_trim_s + 1.0) << f.step;
      EXPECT_LE(t.t_end - f.t_end, options.settle_trim_s + 1.0) << f.step;
    } else {
      // The whole turn, and beyond it only rest: nothing before the start
      // of the true static before it or after the end of the one after.
      EXPECT_LE(f.t_start, t.t_start) << f.step;
      EXPECT_GE(f.t_end, t.t_end) << f.step;
      EXPECT_GE(f.t_start, run.segments.rows[i - 1].t_start) << f.step;
      EXPECT_LE(f.t_end, run.segments.rows[i + 1].t_end) << f.step;
      EXPECT_EQ(f.t_start, found.rows[i - 1].t_end) << f.step;
      EXPECT_EQ(f.t_end, found.rows[i + 1].t_start) << f.step;
    }
  }

  const RunMeasurements with_found = ExtractMeasurements(run.log, found, plan, "imu.csv");
  const RunMeasurements with_truth = ExtractMeasurements(run.log, run.segments, plan, "imu.csv");
  const double arw = c.config.noise->arw_rad_sqrt_s();
  const double vrw = c.config.noise->vrw_mps_sqrt_s();
  ASSERT_EQ(with_found.statics.size(), with_truth.statics.size());
  for (size_t k = 0; k < with_found.statics.size(); ++k) {
    const StaticMeasurement& a = with_found.statics[k];
    const StaticMeasurement& b = with_truth.statics[k];
    // White noise over the found part T_f of the true static T_t: the two
    // means differ by the noise of the trimmed-off samples, 1-sigma
    // rw * sqrt(1/T_f - 1/T_t) (below rw / sqrt(T_f), the sigma of a mean
    // over the trimmed duration); any motion averaged in would show as
    // hundreds of sigmas. Tolerance 5 sigma (126 comparisons a case: a
    // 7e-5 chance of one false failure), plus rounding for noise-free logs.
    const double nested = std::sqrt(std::max(0.0, 1.0 / a.duration_s - 1.0 / b.duration_s));
    const double acc_tol = 5.0 * vrw * nested + 1e-12;
    const double gyro_tol = 5.0 * arw * nested + 1e-15;
    for (int axis = 0; axis < 3; ++axis) {
      EXPECT_NEAR(a.acc_mps2[axis], b.acc_mps2[axis], acc_tol) << a.id << " axis " << axis;
      EXPECT_NEAR(a.gyro_radps[axis], b.gyro_radps[axis], gyro_tol) << a.id << " axis " << axis;
    }
  }
  // Neither the true nor the found segments hold motion inside a static.
  EXPECT_EQ(ErrorOf([&] { CheckGivenSegments(run.log, run.segments, &plan, options, "segments.csv"); }), "");
  EXPECT_EQ(ErrorOf([&] { CheckGivenSegments(run.log, found, &plan, options, "segments.csv"); }), "");
}

INSTANTIATE_TEST_SUITE_P(Presets, FoundSegmentsTest,
                         ::testing::Values(Case{"nav", OutputKind::kIncrement, 50.0, 60.0},
                                           Case{"nav", OutputKind::kRate, 50.0, 60.0},
                                           Case{"mems", OutputKind::kIncrement, 50.0, 60.0},
                                           Case{"mems", OutputKind::kRate, 50.0, 60.0},
                                           Case{"nav", OutputKind::kIncrement, 1000.0, 5.0},
                                           Case{"nav", OutputKind::kRate, 1000.0, 5.0},
                                           Case{"mems", OutputKind::kIncrement, 1000.0, 5.0},
                                           Case{"mems", OutputKind::kRate, 1000.0, 5.0},
                                           Case{"nav", OutputKind::kIncrement, 50.0, 10.0, true}),
                         CaseName);

// A short nav campaign for the error cases.
SimulatorOptions Short(const Plan& plan) {
  SimulatorOptions o;
  o.seed = 5;
  o.rate_hz = 50.0;
  o.static_s = 10.0;
  o.plan = plan;
  return o;
}

TEST(SegmentationTest, ATurnFromATiltedSetUpMatchesItsPlan) {
  // The log's first static is 12 deg off level about north (within the
  // 15 deg up tolerance), then the table turns 180 deg about up. Written
  // in n with the programmed attitude, that turn's axis would be 12 deg
  // off, beyond the 10 deg tolerance; levelled by the measured up it is
  // exact (a perfect table otherwise: no roughness).
  const Vec3<double> up(0, 1, 0), north(1, 0, 0);
  const Mat3<double> programmed = AttitudeFromUpNorth(up, north);
  const Mat3<double> tilted = RotationAbout<double>(GeoUnit(GeoAxis::kNorth), 12.0 * kDegToRad) * programmed;
  auto half_turn_from = [](const Mat3<double>& l0) {
    Plan plan;
    plan.steps.push_back(StaticStep("P0", l0));
    plan.steps.push_back(RotationStep("R1", GeoAxis::kUp, kPi));
    plan.steps.push_back(StaticStep("P1", RotationAbout<double>(GeoUnit(GeoAxis::kUp), kPi) * l0));
    return plan;
  };
  SimulatorOptions o = Short(half_turn_from(tilted));
  o.roughness_deg = 0.0;
  const SimulatedCampaign c = Simulate(o);
  const Plan plan = half_turn_from(programmed);
  EXPECT_EQ(ErrorOf([&] { FindSegments(c.runs[0].log, &plan, SegmentationOptions{}, "imu.csv"); }), "");
}

TEST(SegmentationTest, WithoutAPlanEveryStaticIsFound) {
  const SimulatedCampaign c = Simulate(Short(DefaultPlan()));
  const SimulatedRun& run = c.runs[0];
  const Segments found = FindSegments(run.log, nullptr, SegmentationOptions{}, "imu.csv");
  const std::vector<int> statics = c.plan.StaticIndices();
  ASSERT_EQ(found.rows.size(), statics.size());
  EXPECT_EQ(found.rows.front().step, "H01");
  EXPECT_EQ(found.rows.back().step, "H21");
  for (size_t k = 0; k < statics.size(); ++k) {
    const Segment& t = run.segments.rows[statics[k]];
    EXPECT_GE(found.rows[k].t_start, t.t_start) << k;
    EXPECT_LE(found.rows[k].t_end, t.t_end) << k;
  }
}

TEST(SegmentationTest, AnAttitudeTheLogLacksIsNamed) {
  Plan without_a5 = DefaultPlan();
  without_a5.steps.erase(without_a5.steps.begin() + without_a5.Find("A5"));
  const SimulatedCampaign c = Simulate(Short(without_a5));
  const SimulatedRun& run = c.runs[0];
  const Plan plan = DefaultPlan();
  const std::string message =
      ErrorOf([&] { FindSegments(run.log, &plan, SegmentationOptions{}, "run01/imu.csv"); });
  EXPECT_THAT(message, HasSubstr("run01/imu.csv:"));
  EXPECT_THAT(message, HasSubstr("step 'A5'"));
  EXPECT_THAT(message, HasSubstr("is missing from the log"));
  EXPECT_THAT(message, HasSubstr("that of the next step 'A6'"));
  // The static it names is A6's.
  const auto [t0, t1] = TimesAfter(message, "the static at");
  const Segment* a6 = run.segments.Find("A6");
  EXPECT_GE(t0, a6->t_start - 1e-3);
  EXPECT_LE(t1, a6->t_end + 1e-3);
}

TEST(SegmentationTest, AnExtraMoveInTheLogIsNamed) {
  Plan with_extra = DefaultPlan();
  with_extra.steps.insert(with_extra.steps.begin() + with_extra.Find("A2"),
                          StaticStep("X1", Vec3<double>(0, 0, 1), Vec3<double>(1, 0, 0)));
  const SimulatedCampaign c = Simulate(Short(with_extra));
  const SimulatedRun& run = c.runs[0];
  const Plan plan = DefaultPlan();
  const std::string message =
      ErrorOf([&] { FindSegments(run.log, &plan, SegmentationOptions{}, "imu.csv"); });
  EXPECT_THAT(message, HasSubstr("step 'A2': an extra move in the log at t = "));
  EXPECT_THAT(message, HasSubstr("after step 'A1'"));
  EXPECT_THAT(message, HasSubstr("is not in the plan"));
  // The move named is the one from A1 into X1, and the static after it X1's.
  const Segment* a1 = run.segments.Find("A1");
  const Segment* x1 = run.segments.Find("X1");
  const auto [m0, m1] = TimesAfter(message, "extra move");
  EXPECT_GE(m0, a1->t_start);
  EXPECT_LE(m1, x1->t_end);
  const auto [s0, s1] = TimesAfter(message, "the static after it");
  EXPECT_GE(s0, x1->t_start - 1e-3);
  EXPECT_LE(s1, x1->t_end + 1e-3);
}

TEST(SegmentationTest, ATurnTheWrongWayIsNamed) {
  const Vec3<double> up(0, 1, 0), north(1, 0, 0);
  const Mat3<double> l0 = AttitudeFromUpNorth(up, north);
  auto quarter = [&](double angle_rad) {
    Plan plan;
    plan.steps.push_back(StaticStep("P0", up, north));
    plan.steps.push_back(RotationStep("R1", GeoAxis::kUp, angle_rad));
    plan.steps.push_back(StaticStep("P1", RotationAbout<double>(GeoUnit(GeoAxis::kUp), angle_rad) * l0));
    return plan;
  };
  const Plan positive = quarter(0.5 * kPi), negative = quarter(-0.5 * kPi);
  const SimulatedCampaign c = Simulate(Short(positive));
  const SimulatedRun& run = c.runs[0];
  // The log matches its own plan...
  EXPECT_EQ(FindSegments(run.log, &positive, SegmentationOptions{}, "imu.csv").rows.size(), 3u);
  // ...and not the one turning the other way.
  const std::string message =
      ErrorOf([&] { FindSegments(run.log, &negative, SegmentationOptions{}, "imu.csv"); });
  EXPECT_THAT(message, HasSubstr("rotation 'R1' at t = "));
  EXPECT_THAT(message, HasSubstr("the turn went the wrong way: measured 90."));
  EXPECT_THAT(message, HasSubstr("programmed -90.0 deg about up"));
  const auto [t0, t1] = TimesAfter(message, "rotation 'R1'");
  const Segment* r1 = run.segments.Find("R1");
  EXPECT_LE(t0, r1->t_start);
  EXPECT_GE(t1, r1->t_end);
}

TEST(SegmentationTest, AStaticWhoseUpIsNotTheProgrammedOneIsNamed) {
  const SimulatedCampaign c = Simulate(Short(DefaultPlan()));
  const SimulatedRun& run = c.runs[0];
  Plan wrong = DefaultPlan();
  // A7 is programmed with x' and y' both 45 deg above the horizontal; the
  // log has y' below (90 deg from it, and far from A8's up too).
  wrong.steps[wrong.Find("A7")].up_b = Vec3<double>(1, 1, 0).normalized();
  const std::string message = ErrorOf([&] { FindSegments(run.log, &wrong, SegmentationOptions{}, "imu.csv"); });
  EXPECT_THAT(message, HasSubstr("step 'A7': the static at t = "));
  EXPECT_THAT(message, HasSubstr("deg from the programmed (0.707, 0.707, 0.000) (tolerance 15.0 deg)"));
  const auto [t0, t1] = TimesAfter(message, "the static at");
  const Segment* a7 = run.segments.Find("A7");
  EXPECT_GE(t0, a7->t_start);
  EXPECT_LE(t1, a7->t_end);
}

TEST(SegmentationTest, MotionInsideAGivenStaticIsReported) {
  const SimulatedCampaign c = Simulate(Short(DefaultPlan()));
  const SimulatedRun& run = c.runs[0];
  Segments given = run.segments;
  // A3's row reaches 3 s past its end: the 0.5 s pad, then 2.5 s of the move to A4.
  Segment& a3 = given.rows[c.plan.Find("A3")];
  const double true_end = a3.t_end;
  a3.t_end += 3.0;
  const fs::path dir = fs::temp_directory_path() / ("simucal_segmentation_test_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const std::string path = (dir / "segments.csv").string();
  WriteSegmentsCsv(given, path);
  const Segments read = ReadSegmentsCsv(path);
  const std::string message =
      ErrorOf([&] { CheckGivenSegments(run.log, read, &c.plan, SegmentationOptions{}, path); });
  fs::remove_all(dir);
  // Line 1 is the header, A3 the third row.
  EXPECT_THAT(message, HasSubstr(path + ":4: static 'A3'"));
  EXPECT_THAT(message, HasSubstr("the unit moves at t = "));
  const auto [t0, t1] = TimesAfter(message, "the unit moves at");
  // The window named holds motion: it ends after the move began.
  EXPECT_GT(t1, true_end + 0.5);
  EXPECT_LE(t0, true_end + 3.0);
}

// A MEMS unit ramping at 20 degC/min (simulate --preset mems
// --temperatures_c -40,60 --ramp_c_per_min 20,-20 --static_s 10): 3.3 degC
// across each static moves its specific force by up to 0.028 m/s^2 from
// end to end, beyond the 0.024 m/s^2 a window may stray from a flat level,
// so a flat level took the drift for motion (seed 4: "static 'S3P3' ...
// the unit moves"). Against the static's own line the drift is no motion;
// the test above keeps a real move inside a static reported.
TEST(SegmentationTest, AThermalDriftInsideAStaticIsNotMotion) {
  const SimulatedCampaign c = Simulate(Ramps({-40.0, 60.0}, {20.0, -20.0}, "mems", 4));
  for (const SimulatedRun& run : c.runs) {
    EXPECT_EQ(ErrorOf([&] { CheckGivenSegments(run.log, run.segments, &c.plan, SegmentationOptions{}, "segments.csv"); }),
              "");
  }
}

// A handheld session (no plan.yaml) whose segments.csv makes one static of
// two rests and the turn between them: every row is a static, so the motion
// inside it is refused as a turn mistaken for a static.
TEST(SegmentationTest, ATurnMistakenForAStaticInAHandheldSegmentsCsvIsReported) {
  const SimulatedCampaign c = Simulate(Short(DefaultPlan()));
  const SimulatedRun& run = c.runs[0];
  const Segments found = FindSegments(run.log, nullptr, SegmentationOptions{}, "imu.csv");
  ASSERT_GE(found.rows.size(), 3u);
  EXPECT_EQ(ErrorOf([&] { CheckGivenSegments(run.log, found, nullptr, SegmentationOptions{}, "segments.csv"); }), "");
  Segments merged = found;
  merged.rows[0].t_end = merged.rows[1].t_end;
  merged.rows[0].line = 2;
  merged.rows.erase(merged.rows.begin() + 1);
  const std::string message =
      ErrorOf([&] { CheckGivenSegments(run.log, merged, nullptr, SegmentationOptions{}, "segments.csv"); });
  EXPECT_THAT(message, HasSubstr("segments.csv:2: static 'H01'"));
  EXPECT_THAT(message, HasSubstr("(a turn mistaken for a static?)"));
}

}  // namespace
}  // namespace simucal
