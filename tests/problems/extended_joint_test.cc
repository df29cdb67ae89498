// The joint problem with the extended model (issue 16,
// problems/model_selection.h): simulated campaigns with every extended
// term on are recovered within 4.5 sigma (and the 21 with them), the motion
// link's whitening makes its residuals unit-variance, a plan without turns
// names what would observe the size effect and the time offset, and auto
// keeps terms that are there and leaves out terms that are not.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include <gmock/gmock.h>
#include <nlohmann/json.hpp>

#include "problems/joint_calibration.h"
#include "problems/model_selection.h"
#include "src/data/grade.h"
#include "src/sim/random.h"
#include "src/plan/plan_make.h"
#include "src/sim/simulator.h"
#include "tests/cli_helpers.h"
#include "tests/test_campaigns.h"

namespace simucal {
namespace {

// A short seeded campaign: 50 Hz, 20 s statics, 5 s turns.
SimulatorOptions Short(const std::string& grade, uint64_t seed) {
  SimulatorOptions o;
  o.preset = grade;
  o.seed = seed;
  o.rate_hz = 50.0;
  o.static_s = 20.0;
  o.turn_s = 5.0;
  o.move_s = 2.0;
  return o;
}

JointOptions Model(ModelChoice m) {
  JointOptions o;
  o.model = m;
  return o;
}

// The estimated term i against the truth in the estimate's gauge (the
// lever arms relative to accelerometer x'), in sigmas.
double ExtendedZ(const JointResult& r, const Extended& truth, int i) {
  return (r.extended.At(i) - InOriginGauge(truth).At(i)) / r.extended_sigma[i];
}

struct Recovery {
  double worst_21 = 0.0, worst_ext = 0.0;
  int observable_ext = 0;
};

Recovery Recover(const SimulatorOptions& o) {
  const Case c = Make(o);
  const JointRun run = CalibrateJoint(c.measurements, &c.campaign.plan, c.campaign.config, c.campaign.site,
                                      Model(ModelChoice::kExtended));
  const JointResult& r = run.result;
  Recovery out;
  for (int i = 0; i < kNumParams; ++i) {
    EXPECT_TRUE(r.observable[i]) << ParamTable()[i].name;
    out.worst_21 = std::max(out.worst_21, std::abs((ParamValue(r.params, i) - ParamValue(c.truth(), i)) / r.sigma[i]));
  }
  const Extended& truth = c.campaign.runs[0].truth.extended;
  EXPECT_EQ(r.extended.modelled, kAllExtGroups);
  for (int i = 0; i < kNumExtParams; ++i) {
    if (!r.extended_observable[i]) {
      // Only the gauge: accelerometer x' is the origin.
      EXPECT_EQ(ExtendedParamTable()[i].group, ExtGroup::kAccLever) << ExtendedParamTable()[i].name;
      EXPECT_LT(i, ExtGroupOffset(ExtGroup::kAccLever) + 3) << ExtendedParamTable()[i].name;
      continue;
    }
    ++out.observable_ext;
    const double z = ExtendedZ(r, truth, i);
    out.worst_ext = std::max(out.worst_ext, std::abs(z));
    std::printf("  %-16s estimate %+.4e sigma %.2e z %+.2f (truth in the estimate's gauge)\n",
                ExtendedParamTable()[i].name, r.extended.At(i), r.extended_sigma[i], z);
  }
  std::printf("%s: worst |z| of the 21 %.2f, of %d extended terms %.2f; chi-square %.1f for %d dof\n",
              o.preset.c_str(), out.worst_21, out.observable_ext, out.worst_ext, 2.0 * r.final_cost,
              r.degrees_of_freedom);
  return out;
}

// Every extended term on at sizes the campaign sees (imucal's consumer
// g-sensitivity, 100 ug/g^2, 2 cm, 2 ms): 21 + 19 estimates (the lever arm
// of accelerometer x' is the gauge), each within 4.5 sigma of the truth
// (the chance that one of 40 normal errors exceeds 4.5 sigma is 3e-4).
void ExpectRecovered(const char* grade, int seed, const ExtendedTermMagnitudes& terms) {
  SimulatorOptions o = Short(grade, seed);
  o.extended_magnitudes = terms;
  const Recovery r = Recover(o);
  EXPECT_EQ(r.observable_ext, kNumExtParams - 3);
  EXPECT_LT(r.worst_21, 4.5);
  EXPECT_LT(r.worst_ext, 4.5);
}

TEST(ExtendedJointTest, NavCampaignWithEveryTermIsRecoveredWithinItsSigmas) {
  ExpectRecovered("nav", 41, {1e-5, 1e-5, 0.02, 2e-3});
}

TEST(ExtendedJointTest, MemsCampaignWithEveryTermIsRecoveredWithinItsSigmas) {
  ExpectRecovered("mems", 42, {1e-4, 1e-4, 0.02, 5e-3});
}

// Without turns there are no velocity links: the size effect and the time
// offset are not estimated, nor the second-order scale (on set-up statics
// alone k2 g^2 at +-g is the bias: the horizontal accelerometer's reading
// sets the tilt, not the bias), and the model's tests name what would
// observe them; the g-sensitivity comes from the statics.
TEST(ExtendedJointTest, APlanWithoutTurnsNamesWhatWouldObserveTheOtherTerms) {
  SimulatorOptions o = Short("nav", 43);
  StandardPlanOptions po;
  po.series = {{false, false, false}};
  o.plan = StandardPlan(po);
  const Case c = Make(o);
  const JointResult r = CalibrateJoint(c.measurements, &c.campaign.plan, c.campaign.config, c.campaign.site,
                                       Model(ModelChoice::kExtended))
                            .result;
  EXPECT_EQ(r.extended.modelled, ExtGroupBit(ExtGroup::kGyroGSens));
  ASSERT_EQ(r.model_tests.size(), 4u);
  for (const ModelGroupTest& t : r.model_tests) std::printf("%s\n", FormatModelTest(t).c_str());
  EXPECT_TRUE(r.model_tests[0].observable);
  EXPECT_EQ(r.model_tests[0].dof, 9);
  EXPECT_FALSE(r.model_tests[1].observable);
  EXPECT_THAT(r.model_tests[1].reason, ::testing::HasSubstr("tied together by turns"));
  EXPECT_FALSE(r.model_tests[2].observable);
  EXPECT_THAT(r.model_tests[2].reason, ::testing::HasSubstr("turns at rate"));
  EXPECT_FALSE(r.model_tests[3].observable);
  EXPECT_THAT(r.model_tests[3].reason, ::testing::HasSubstr("turns about horizontal axes"));
}

// auto on a campaign with every group (each at 10 sigma or more) keeps
// them all, and on one without leaves them all out. The false-alarm
// probability is set to 1e-4 per group for this seeded test (so it fails
// by chance with probability 4e-4); the rates at the default 0.01 come
// from simucal model-study (docs/design.md).
TEST(ExtendedJointTest, AutoKeepsTermsThatAreThereAndLeavesOutThoseThatAreNot) {
  JointOptions opt = Model(ModelChoice::kAuto);
  opt.model_false_alarm = 1e-4;
  for (bool present : {true, false}) {
    SimulatorOptions o = Short("nav", present ? 44 : 45);
    if (present) o.extended_magnitudes = {1e-5, 1e-5, 0.02, 2e-3};
    const Case c = Make(o);
    const JointResult r =
        CalibrateJoint(c.measurements, &c.campaign.plan, c.campaign.config, c.campaign.site, opt).result;
    ASSERT_EQ(r.model_tests.size(), 4u);
    for (const ModelGroupTest& t : r.model_tests) {
      std::printf("%s: %s\n", present ? "with" : "without", FormatModelTest(t).c_str());
      EXPECT_TRUE(t.tested) << t.group;
      EXPECT_EQ(t.kept, present) << t.group;
    }
    EXPECT_EQ(r.extended.modelled, present ? kAllExtGroups : 0u);
  }
}

// The command line: calibrate --model auto writes the extended terms and
// each group's test into REPORT.json and the table; --model needs the
// joint method.
TEST(ExtendedJointTest, CalibrateModelAutoWritesTheTermsAndTheTests) {
  using testing_cli::RunSimucal;
  const std::filesystem::path dir = testing_cli::TempPath("simucal_extended_joint", "cli");
  const std::string campaign = (dir / "campaign").string();
  auto r = RunSimucal("simulate --out " + campaign +
                      " --seed 46 --rate_hz 50 --static_s 20 --turn_s 5 --move_s 2 --time_offset_s 2e-3"
                      " --gsens_radps_per_mps2 1e-5");
  ASSERT_EQ(r.code, 0) << r.out;
  const std::string report = (dir / "REPORT.json").string();
  r = RunSimucal("calibrate --campaign " + campaign + " --model auto --out " + report);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_THAT(r.out, ::testing::HasSubstr("model: gyro g-sensitivity: chi-square drop"));
  EXPECT_THAT(r.out, ::testing::HasSubstr("time_offset_s"));
  std::ifstream in(report);
  const nlohmann::json j = nlohmann::json::parse(in);
  const nlohmann::json& run = j["runs"][0];
  ASSERT_TRUE(run["parameters"].contains("time_offset_s"));
  ASSERT_TRUE(run["parameters"].contains("gyro_gsens_yz"));
  EXPECT_FALSE(run["parameters"].contains("acc_k2_x"));  // not simulated: left out
  // The extended fit gets a verdict like any other: the simulated unit has
  // exactly the model's terms, so its chi-square is consistent with the
  // noise (a misfit once in 1 / kMisfitPValue = 1000 campaigns).
  EXPECT_EQ(run["fit"]["verdict"], "ok") << run["fit"]["reasons"].dump();
  EXPECT_EQ(j["verdict"], "ok");
  EXPECT_THAT(r.out, ::testing::HasSubstr("verdict: ok"));
  ASSERT_EQ(run["model_selection"].size(), 4u);
  for (const nlohmann::json& t : run["model_selection"]) {
    EXPECT_TRUE(t.contains("chi_square_drop")) << t.dump();
    EXPECT_TRUE(t.contains("p_value")) << t.dump();
  }
  const double tau = run["parameters"]["time_offset_s"]["value"].get<double>();
  const double sigma = run["parameters"]["time_offset_s"]["sigma"].get<double>();
  std::printf("time_offset_s %.4e +- %.2e\n", tau, sigma);
  r = RunSimucal("calibrate --campaign " + campaign + " --model extended --method sequential --out " + report);
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.out, ::testing::HasSubstr("needs --method joint"));
  r = RunSimucal("calibrate --campaign " + campaign + " --model gsens,size --out " + report);
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.out, ::testing::HasSubstr("comma list of gsens, k2, lever, time_offset"));
  std::filesystem::remove_all(dir.parent_path());
}

}  // namespace
}  // namespace simucal
