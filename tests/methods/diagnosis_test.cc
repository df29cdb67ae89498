// The diagnosis of gross errors (src/methods/diagnosis.h): silent on good
// data (clean nav and MEMS simulations, the bundled dataset, the real
// Xsens log), and on data with one gross error it names that error, the
// file and the line: every one of the 47 wrong signed permutations of
// either triad, a heading or an up typo, a turn the wrong way.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "src/base/error.h"
#include "src/data/io/campaign_io.h"
#include "src/data/io/imutk_import.h"
#include "src/data/segmentation.h"
#include "src/data/sensor_units.h"
#include "src/methods/diagnosis.h"
#include "src/sim/simulator.h"
#include "tests/test_campaigns.h"
#include "tests/xsens_log.h"

namespace simucal {
namespace {

namespace fs = std::filesystem;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::IsEmpty;
using ::testing::MatchesRegex;

// Short campaigns (tests/test_campaigns.h): the diagnosis looks at
// directions of degrees, which they resolve.
SimulatorOptions Short(const std::string& preset, uint64_t seed) { return ShortRate(seed, preset); }

struct SimRun {
  SimulatedCampaign campaign;
  ImuLog log;
  Segments segments;
};

SimRun Simulated(const SimulatorOptions& o) {
  SimRun r{Simulate(o), {}, {}};
  r.log = r.campaign.runs[0].log;
  r.segments = r.campaign.runs[0].segments;
  return r;
}

std::vector<std::string> Findings(const ImuLog& log, const Segments& segments, const Plan& plan, const Site& site,
                                  double accuracy_deg = 1.5) {
  const RunMeasurements m = ExtractMeasurements(log, segments, plan, "run01/imu.csv");
  DiagnosisInput in;
  in.measurements = &m;
  in.plan = &plan;
  in.site = site;
  in.turntable_accuracy_deg = accuracy_deg;
  in.output = log.kind;
  in.imu_path = "run01/imu.csv";
  in.plan_path = "plan.yaml";
  return DiagnoseRun(in);
}

AxisDiagnosis Axes(const ImuLog& log, const Segments& segments, const Plan& plan, const Site& site) {
  const RunMeasurements m = ExtractMeasurements(log, segments, plan, "imu.csv");
  DiagnosisInput in;
  in.measurements = &m;
  in.plan = &plan;
  in.site = site;
  in.turntable_accuracy_deg = 1.5;
  return DiagnoseAxes(in);
}

// The log as a converter that wrote the columns through `map` would have
// written it: column map.column[i] holds sign[i] times instrument axis i.
ImuLog Scrambled(const ImuLog& log, const AxisMap& gyro, const AxisMap& acc) {
  ImuLog out = log;
  for (size_t k = 0; k < log.size(); ++k) {
    for (int i = 0; i < 3; ++i) {
      out.v[k][gyro.column[i]] = gyro.sign[i] * log.v[k][i];
      out.v[k][3 + acc.column[i]] = acc.sign[i] * log.v[k][3 + i];
    }
  }
  return out;
}

bool Same(const AxisMap& a, const AxisMap& b) { return a.column == b.column && a.sign == b.sign; }

TEST(DiagnosisTest, FortyEightMapsTheIdentityFirstHalfOfThemLeftHanded) {
  const std::vector<AxisMap> all = AxisMap::All();
  ASSERT_EQ(all.size(), 48u);
  EXPECT_TRUE(all[0].identity());
  int left = 0;
  for (const AxisMap& m : all) {
    left += !m.right_handed();
    EXPECT_NEAR(std::abs(m.Matrix().determinant()), 1.0, 0.0);
  }
  EXPECT_EQ(left, 24);
  EXPECT_NEAR(DiagnosisToleranceRad(1.5), 10.0 * kDegToRad, 1e-15);
  EXPECT_NEAR(DiagnosisToleranceRad(3.0), 15.0 * kDegToRad, 1e-15);
}

TEST(DiagnosisTest, SilentOnCleanNavAndMemsSimulations) {
  for (const char* preset : {"nav", "mems"}) {
    for (uint64_t seed : {3u, 4u}) {
      const SimRun r = Simulated(Short(preset, seed));
      EXPECT_THAT(Findings(r.log, r.segments, r.campaign.plan, r.campaign.site), IsEmpty()) << preset << seed;
    }
  }
}

// Every wrong map of either triad is found, and only it: the paper's plan
// has ups along every axis and the pairs (accelerometers), and turns about
// every axis whose quarter points tell a half turn's sign (gyros).
TEST(DiagnosisTest, FindsEachOfTheFortySevenWrongMapsOfEitherTriad) {
  const SimRun r = Simulated(Short("nav", 5));
  const Plan& plan = r.campaign.plan;
  for (const AxisMap& map : AxisMap::All()) {
    if (map.identity()) continue;
    const AxisDiagnosis g = Axes(Scrambled(r.log, map, AxisMap{}), r.segments, plan, r.campaign.site);
    EXPECT_FALSE(g.acc);
    ASSERT_TRUE(g.gyro) << "gyro map " << map.column[0] << map.column[1] << map.column[2];
    EXPECT_TRUE(Same(*g.gyro, map));
    const AxisDiagnosis a = Axes(Scrambled(r.log, AxisMap{}, map), r.segments, plan, r.campaign.site);
    EXPECT_FALSE(a.gyro);
    ASSERT_TRUE(a.acc) << "acc map " << map.column[0] << map.column[1] << map.column[2];
    EXPECT_TRUE(Same(*a.acc, map));
  }
  // Both at once, and put right by WithAxesMapped.
  AxisMap swap_xy, flip_z;
  swap_xy.column = {{1, 0, 2}};
  flip_z.sign = {{1, 1, -1}};
  const ImuLog both = Scrambled(r.log, swap_xy, flip_z);
  const AxisDiagnosis d = Axes(both, r.segments, plan, r.campaign.site);
  ASSERT_TRUE(d.gyro && d.acc);
  EXPECT_TRUE(Same(*d.gyro, swap_xy));
  EXPECT_TRUE(Same(*d.acc, flip_z));
  EXPECT_EQ(WithAxesMapped(both, d).v, r.log.v);
}

TEST(DiagnosisTest, NamesTheColumnsToFix) {
  const SimRun r = Simulated(Short("nav", 6));
  AxisMap swap_xy, flip_z, none;
  swap_xy.column = {{1, 0, 2}};
  flip_z.sign = {{1, 1, -1}};
  const Plan& plan = r.campaign.plan;
  const Site& site = r.campaign.site;
  EXPECT_THAT(Findings(Scrambled(r.log, swap_xy, none), r.segments, plan, site),
              ElementsAre("run01/imu.csv: gyro axes x and y look swapped (left-handed triad; columns gx, gy)"));
  EXPECT_THAT(Findings(Scrambled(r.log, none, swap_xy), r.segments, plan, site),
              ElementsAre("run01/imu.csv: accelerometer axes x and y look swapped (left-handed triad; columns ax, ay)"));
  EXPECT_THAT(Findings(Scrambled(r.log, flip_z, none), r.segments, plan, site),
              ElementsAre("run01/imu.csv: gyro z axis looks reversed (left-handed triad; column gz)"));
  AxisMap cycle;  // gx holds z, gy holds x, gz holds y: a rotation, right-handed
  cycle.column = {{1, 2, 0}};
  EXPECT_THAT(Findings(Scrambled(r.log, cycle, none), r.segments, plan, site),
              ElementsAre("run01/imu.csv: gyro axes look permuted (columns: gx holds +z, gy holds +x, gz holds +y)"));
}

// A5 (up z, north x) written with north reversed: its heading, measured
// from the horizontal Earth rate, is 180 deg off; the up agrees.
TEST(DiagnosisTest, AHeadingTypoNamesTheStaticAndItsLine) {
  const SimRun r = Simulated(Short("nav", 7));
  Plan typo = r.campaign.plan;
  const int a5 = typo.Find("A5");
  ASSERT_GE(a5, 0);
  typo.steps[a5].north_b = -typo.steps[a5].north_b;
  typo.steps[a5].line = 18;
  const std::vector<std::string> f = Findings(r.log, r.segments, typo, r.campaign.site);
  ASSERT_EQ(f.size(), 1u);
  // Heading within the set-up error (1.5 deg) of 180; up within its tilt.
  EXPECT_THAT(f[0], MatchesRegex("A5: measured heading 1(7[5-9]|80) deg from plan.yaml:18 \\(up agrees within "
                                 "[0-5]\\.[0-9] deg\\)"));
}

TEST(DiagnosisTest, AnUpTypoNamesTheStaticAndItsLine) {
  const SimRun r = Simulated(Short("mems", 8));
  Plan typo = r.campaign.plan;
  const int a3 = typo.Find("A3");
  typo.steps[a3].up_b = Vec3<double>(1, 0, 0);  // y up written as x up
  typo.steps[a3].north_b = Vec3<double>(0, 0, 1);
  typo.steps[a3].line = 10;
  const std::vector<std::string> f = Findings(r.log, r.segments, typo, r.campaign.site);
  ASSERT_EQ(f.size(), 1u);
  EXPECT_THAT(f[0], MatchesRegex("A3: measured up (8[5-9]|9[0-5]) deg from plan.yaml:10"));
}

// The plan's turn written the other way: the table turns +180 deg about up,
// plan.yaml says -180 (a half turn ends alike either way, so only the
// integrated angle about the axis tells).
TEST(DiagnosisTest, ATurnTheOtherWayNamesTheTurnAndItsLine) {
  const SimRun r = Simulated(Short("nav", 9));
  Plan typo = r.campaign.plan;
  const int s1r2 = typo.Find("S1R2");
  ASSERT_EQ(typo.steps[s1r2].axis, GeoAxis::kUp);
  typo.steps[s1r2].angle_rad = -typo.steps[s1r2].angle_rad;
  typo.steps[s1r2].line = 50;
  EXPECT_THAT(Findings(r.log, r.segments, typo, r.campaign.site),
              ElementsAre(MatchesRegex("S1R2: the gyros turned \\+1(79|80|81) deg about up; plan.yaml:50 says -180")));
}

TEST(DiagnosisTest, StaticsFoundWithoutThePlanMapOntoIt) {
  const SimRun r = Simulated(Short("nav", 10));
  const Segments found = FindSegments(r.log, nullptr, SegmentationOptions{}, "imu.csv");
  RunMeasurements m = ExtractHandheld(r.log, found, "imu.csv");
  const Plan& plan = r.campaign.plan;
  ASSERT_TRUE(MapOntoPlan(plan, &m));
  ASSERT_EQ(m.statics.size(), plan.StaticIndices().size());
  ASSERT_EQ(m.turns.size(), plan.RotationIndices().size());  // the free moves dropped
  for (const TurnMeasurement& t : m.turns) {
    EXPECT_EQ(plan.steps[t.step].id, t.id);
    EXPECT_EQ(m.statics[t.static_before].step + 1, t.step);
  }
  RunMeasurements fewer = ExtractHandheld(r.log, found, "imu.csv");
  fewer.statics.pop_back();
  EXPECT_FALSE(MapOntoPlan(plan, &fewer));
}

// The real Xsens handheld log (tests/xsens_log.h): its gyros integrate the hand
// motions within 26 deg (raw nominal conversion), far inside the 45 deg a
// map must fit within, and no wrong map fits; with gx and gy swapped the
// swap is found.
TEST(DiagnosisTest, RealXsensLogSilentAndItsSwappedGyrosFound) {
  const std::optional<XsensLog> xsens = LoadXsensLog();
  if (!xsens) GTEST_SKIP() << "no " << SIMUCAL_DATASETS_DIR << "/xsens-imutk";
  const ImuLog& log = xsens->log;
  const CampaignConfig& config = xsens->config;
  const Segments& found = xsens->found;
  auto diagnose = [&](const ImuLog& l) {
    const RunMeasurements m = ExtractHandheld(l, found, "xsens");
    DiagnosisInput in;
    in.measurements = &m;
    in.site = config.MakeSite();
    in.imu_path = "xsens";
    return DiagnoseRun(in);
  };
  EXPECT_THAT(diagnose(log), IsEmpty());
  AxisMap swap_xy;
  swap_xy.column = {{1, 0, 2}};
  EXPECT_THAT(diagnose(Scrambled(log, swap_xy, AxisMap{})),
              ElementsAre("xsens: gyro axes x and y look swapped (left-handed triad; columns gx, gy)"));
  // A given segments.csv of what was found holds no motion in its statics;
  // two statics merged over the motion between them are refused.
  EXPECT_NO_THROW(CheckGivenSegments(log, found, nullptr, SegmentationOptions{}, "segments.csv"));
  Segments merged = found;
  merged.rows[1].t_end = merged.rows[2].t_end;
  merged.rows[1].line = 3;
  merged.rows.erase(merged.rows.begin() + 2);
  try {
    CheckGivenSegments(log, merged, nullptr, SegmentationOptions{}, "segments.csv");
    ADD_FAILURE() << "a motion inside a static was not refused";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("segments.csv:3: static 'H02'"));
    EXPECT_THAT(e.what(), HasSubstr("(a turn mistaken for a static?)"));
  }
}

}  // namespace
}  // namespace simucal
