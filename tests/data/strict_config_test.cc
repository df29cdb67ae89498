// Strict configuration (issue 15): every unknown key of campaign.yaml,
// plan.yaml and unit.yaml is an error at its line with the nearest known
// key; the keys the contract's "Extensions" fix are read and validated.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "src/base/error.h"
#include "src/data/campaign.h"
#include "src/data/io/campaign_io.h"
#include "src/data/io/yaml_reader.h"
#include "src/data/unit_spec.h"
#include "src/model/earth.h"
#include "src/sim/simulator.h"

namespace simucal {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

class StrictConfigTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("simucal_strict_" + std::to_string(::getpid())) / info->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_.parent_path()); }

  std::string Write(const std::string& name, const std::string& text) const {
    const std::string path = (dir_ / name).string();
    std::ofstream(path, std::ios::binary) << text;
    return path;
  }

  fs::path dir_;
};

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError thrown";
  return "";
}

TEST(NearestKeyTest, TyposOnlyNotOtherWords) {
  const std::vector<std::string> imu = {"output", "turntable_accuracy_deg", "noise", "gyro_unit", "acc_unit"};
  EXPECT_EQ(NearestKey("turntable_acuracy_deg", imu), "turntable_accuracy_deg");  // a letter missing
  EXPECT_EQ(NearestKey("gyro_units", imu), "gyro_unit");                          // one added
  EXPECT_EQ(NearestKey("noise_", imu), "noise");
  EXPECT_EQ(NearestKey("Output", imu), "output");                                 // case
  EXPECT_EQ(NearestKey("ouptut", imu), "output");                                 // a swap
  EXPECT_EQ(NearestKey("temperature", imu), "");                                  // another word
  EXPECT_EQ(NearestKey("up", {"id", "kind", "north"}), "");  // 2 letters: 1 edit at most
}

// campaign.yaml with `line` (ending in \n) inserted under the block that
// starts on line `after` (1-based) of the base text: the inserted line is
// line after + 1.
const char kBase[] =
    "site:\n"                          // 1
    "  latitude_deg: 56.84\n"          // 2
    "imu:\n"                           // 3
    "  output: rate\n"                 // 4
    "  noise:\n"                       // 5
    "    arw_deg_sqrt_h: 0.005\n"      // 6
    "    vrw_mps_sqrt_h: 0.01\n"       // 7
    "  nominal:\n"                     // 8
    "    gyro_scale: [2, 2, 2]\n"      // 9
    "  expected:\n"                    // 10
    "    acc_bias_mps2: 1.0e-3\n"      // 11
    "    acc_scale: 3.0e-4\n"          // 12
    "    acc_misalign_rad: 1.5e-4\n"   // 13
    "    gyro_bias_radps: 1.5e-6\n"    // 14
    "    gyro_scale: 1.0e-4\n"         // 15
    "    gyro_misalign_rad: 7.0e-5\n"  // 16
    "  bias_instability:\n"            // 17
    "    tau_s: 300\n"                 // 18
    "runs: [run01]\n";                 // 19

std::string Insert(const std::string& line, int after) {
  std::string text = kBase;
  size_t pos = 0;
  for (int i = 0; i < after; ++i) pos = text.find('\n', pos) + 1;
  return text.insert(pos, line);
}

struct UnknownKey {
  const char* name;
  const char* line;  // inserted
  int after;
  const char* message;
};
void PrintTo(const UnknownKey& u, std::ostream* os) { *os << u.name; }

class CampaignUnknownKeyTest : public StrictConfigTest, public ::testing::WithParamInterface<UnknownKey> {};

TEST_P(CampaignUnknownKeyTest, FileLineAndNearestKey) {
  const std::string path = Write("campaign.yaml", Insert(GetParam().line, GetParam().after));
  EXPECT_NO_THROW(ReadCampaignYaml(Write("base.yaml", kBase)));
  const std::string msg = ErrorOf([&] { ReadCampaignYaml(path); });
  EXPECT_EQ(msg, path + ":" + std::to_string(GetParam().after + 1) + ": " + GetParam().message);
}

INSTANTIATE_TEST_SUITE_P(
    EveryLevel, CampaignUnknownKeyTest,
    ::testing::Values(
        UnknownKey{"Root", "sites:\n  height_m: 1\n", 0, "unknown key 'sites' (did you mean site?)"},
        UnknownKey{"Site", "  lattitude_deg: 5\n", 1,
                   "unknown key 'site.lattitude_deg' (did you mean site.latitude_deg?)"},
        UnknownKey{"Imu", "  turntable_acuracy_deg: 1.0\n", 3,
                   "unknown key 'imu.turntable_acuracy_deg' (did you mean imu.turntable_accuracy_deg?)"},
        UnknownKey{"ImuUnit", "  gyro_units: deg/s\n", 3,
                   "unknown key 'imu.gyro_units' (did you mean imu.gyro_unit?)"},
        UnknownKey{"ImuGrade", "  grades: nav\n", 3, "unknown key 'imu.grades' (did you mean imu.grade?)"},
        UnknownKey{"ImuNoiseTypo", "  noise_:\n    arw_deg_sqrt_h: 1\n", 3,
                   "unknown key 'imu.noise_' (did you mean imu.noise?)"},
        UnknownKey{"Noise", "    arw_deg_sqrt_hr: 0.1\n", 5,
                   "unknown key 'imu.noise.arw_deg_sqrt_hr' (did you mean imu.noise.arw_deg_sqrt_h?)"},
        UnknownKey{"Nominal", "    gyro_offsets: [0, 0, 0]\n", 8,
                   "unknown key 'imu.nominal.gyro_offsets' (did you mean imu.nominal.gyro_offset?)"},
        UnknownKey{"ExpectedNoNearKey", "    acc_bias: 1.0e-3\n", 10,
                   "unknown key 'imu.expected.acc_bias' (known keys: acc_bias_mps2, acc_scale, "
                   "acc_misalign_rad, gyro_bias_radps, gyro_scale, gyro_misalign_rad)"},
        UnknownKey{"BiasInstability", "    tau_sec: 100\n", 17,
                   "unknown key 'imu.bias_instability.tau_sec' (did you mean imu.bias_instability.tau_s?)"}),
    [](const auto& info) { return std::string(info.param.name); });

TEST_F(StrictConfigTest, RunEntryMapKeys) {
  const std::string path = Write("campaign.yaml",
                                 "site: {latitude_deg: 5}\nimu: {output: rate}\nruns:\n  - run01\n"
                                 "  - {name: run02, temp_c: 20}\n");
  EXPECT_EQ(ErrorOf([&] { ReadCampaignYaml(path); }),
            path + ":5: unknown key 'runs[1].temp_c' (known keys: name, temperature_c)");
}

TEST_F(StrictConfigTest, SitesNamesTheKeyItFound) {
  // The example: `sites:` used to say only "missing required key 'site'".
  const std::string path = Write("campaign.yaml", "sites:\n  latitude_deg: 5\nimu: {output: rate}\nruns: [r]\n");
  EXPECT_EQ(ErrorOf([&] { ReadCampaignYaml(path); }), path + ":1: unknown key 'sites' (did you mean site?)");
}

TEST_F(StrictConfigTest, PlanUnknownKeys) {
  const std::string head = "steps:\n  - id: S1P0\n    kind: static\n    up: [0, 1, 0]\n    north: [1, 0, 0]\n";
  std::string path = Write("p1.yaml", head + "    duration_s: 60\n");
  EXPECT_EQ(ErrorOf([&] { ReadPlanYaml(path); }),
            path + ":6: step 'S1P0': unknown key 'duration_s' in a static step (known keys: id, kind, up, north)");
  path = Write("p2.yaml", head + "    axis: up\n");
  EXPECT_EQ(ErrorOf([&] { ReadPlanYaml(path); }),
            path + ":6: step 'S1P0': unknown key 'axis' in a static step (known keys: id, kind, up, north)");
  path = Write("p3.yaml", head + "  - id: R1\n    kind: rotation\n    axis: up\n    angle_degs: 90\n");
  EXPECT_EQ(ErrorOf([&] { ReadPlanYaml(path); }),
            path + ":9: step 'R1': unknown key 'angle_degs' in a rotation step (did you mean angle_deg?)");
  path = Write("p4.yaml", "steps:\n  - id: S1P0\n    knd: static\n    up: [0, 1, 0]\n    north: [1, 0, 0]\n");
  EXPECT_EQ(ErrorOf([&] { ReadPlanYaml(path); }),
            path + ":3: step 1: unknown key 'knd' (did you mean kind?)");
  path = Write("p5.yaml", "step:\n  - id: S1P0\n");
  EXPECT_EQ(ErrorOf([&] { ReadPlanYaml(path); }), path + ":1: unknown key 'step' (did you mean steps?)");
}

TEST_F(StrictConfigTest, UnitYamlSharesTheCheck) {
  const std::string path = Write("unit.yaml",
                                 "noise:\n  arw_deg_sqrt_h: 0.005\n  vrw_mps_sqrt_h: 0.01\n  vrw: 1\n"
                                 "expected: {acc_bias_mps2: 1, acc_scale: 1, acc_misalign_rad: 1, "
                                 "gyro_bias_radps: 1, gyro_scale: 1, gyro_misalign_rad: 1}\n");
  EXPECT_EQ(ErrorOf([&] { ReadUnitYaml(path); }), path + ":4: unknown key 'noise.vrw' (known keys: "
                                                         "arw_deg_sqrt_h, vrw_mps_sqrt_h)");
  const std::string rate = Write("rate.yaml", "rate_Hz: 100\n");
  EXPECT_EQ(ErrorOf([&] { ReadUnitYaml(rate); }), rate + ":1: unknown key 'rate_Hz' (did you mean rate_hz?)");
}

// A key given twice: yaml-cpp keeps both, a lookup finds the first and an
// iteration both, so unit.yaml used the first ARW and target.yaml the last
// target, each without a word. Refused in every file the readers share.
TEST_F(StrictConfigTest, DuplicateKeysAreRefusedAtTheSecond) {
  std::string path = Insert("    arw_deg_sqrt_h: 0.5\n", 7);  // after vrw, line 8
  path = Write("campaign.yaml", path);
  EXPECT_EQ(ErrorOf([&] { ReadCampaignYaml(path); }),
            path + ":8: duplicate key 'imu.noise.arw_deg_sqrt_h' (first at line 6): one of the two values would "
                   "be dropped; keep one");
  const std::string unit = Write("unit.yaml",
                                 "noise:\n  arw_deg_sqrt_h: 0.005\n  vrw_mps_sqrt_h: 0.01\n  arw_deg_sqrt_h: 0.5\n");
  EXPECT_THAT(ErrorOf([&] { ReadUnitYaml(unit); }), HasSubstr(unit + ":4: duplicate key 'noise.arw_deg_sqrt_h'"));
  const std::string target = Write("target.yaml", "sigma:\n  gyro_bias_deg_h: 0.01\n  gyro_bias_deg_h: 1\n");
  EXPECT_THAT(ErrorOf([&] { ReadTargetYaml(target); }), HasSubstr(target + ":3: duplicate key 'sigma.gyro_bias_deg_h'"));
  const std::string plan = Write("plan.yaml",
                                 "steps:\n  - id: S1P0\n    kind: static\n    up: [0, 1, 0]\n    north: [1, 0, 0]\n"
                                 "    up: [0, -1, 0]\n");
  EXPECT_THAT(ErrorOf([&] { ReadPlanYaml(plan); }), HasSubstr(plan + ":6: duplicate key 'steps[0].up'"));
  // The same key in two different maps is two keys.
  const std::string two = Write("two.yaml", "noise: {arw_deg_sqrt_h: 0.005, vrw_mps_sqrt_h: 0.01}\n"
                                            "expected: {acc_bias_mps2: 1e-3, acc_scale: 3e-4, acc_misalign_rad: 1e-4, "
                                            "gyro_bias_radps: 1e-6, gyro_scale: 1e-4, gyro_misalign_rad: 1e-4}\n");
  EXPECT_NO_THROW(ReadUnitYaml(two));
}

// An expected magnitude in other units than SI (300 for a scale factor of
// 300 ppm): beyond any IMU, it made every joint sigma look observable.
TEST_F(StrictConfigTest, ExpectedMagnitudesBeyondAnyImuAreRefused) {
  std::string text = kBase;
  text.replace(text.find("acc_scale: 3.0e-4"), 17, "acc_scale: 300");
  const std::string path = Write("campaign.yaml", text);
  EXPECT_EQ(ErrorOf([&] { ReadCampaignYaml(path); }),
            path + ":12: imu.expected.acc_scale: 300 is beyond what an IMU of any grade has (0.2 at most, after the "
                   "nominal conversion): the magnitudes are SI (a fraction, not ppm; rad/s, not deg/h; rad, not "
                   "arcsec)");
  const std::string unit = Write("unit.yaml",
                                 "noise: {arw_deg_sqrt_h: 0.005, vrw_mps_sqrt_h: 0.01}\n"
                                 "expected: {acc_bias_mps2: 1.0e-3, acc_scale: 3.0e-4, acc_misalign_rad: 1.5e-4, "
                                 "gyro_bias_radps: 1.0, gyro_scale: 1.0e-4, gyro_misalign_rad: 7.0e-5}\n");
  EXPECT_THAT(ErrorOf([&] { ReadUnitYaml(unit); }), HasSubstr(unit + ":2: expected.gyro_bias_radps: 1 is beyond"));
}

TEST_F(StrictConfigTest, AccuraciesMustBePositive) {
  std::string path = Write("a.yaml", "site: {latitude_deg: 5}\nimu:\n  output: rate\n  turntable_accuracy_deg: 0\n"
                                     "runs: [r]\n");
  EXPECT_THAT(ErrorOf([&] { ReadCampaignYaml(path); }),
              HasSubstr(path + ":4: imu.turntable_accuracy_deg: must be positive (0)"));
  path = Write("b.yaml", "site: {latitude_deg: 5}\nimu:\n  output: rate\n  turn_angle_accuracy_deg: -0.1\n"
                         "runs: [r]\n");
  EXPECT_THAT(ErrorOf([&] { ReadCampaignYaml(path); }),
              HasSubstr(path + ":4: imu.turn_angle_accuracy_deg: must be positive (-0.1)"));
  path = Write("c.yaml", "site: {latitude_deg: 5}\nimu:\n  output: rate\n  bias_instability:\n    acc_ug: 2\n"
                         "    tau_s: 0\nruns: [r]\n");
  EXPECT_EQ(ErrorOf([&] { ReadCampaignYaml(path); }), path + ":6: imu.bias_instability.tau_s: must be positive");
  path = Write("d.yaml", "site: {latitude_deg: 5}\nimu:\n  output: rate\n  bias_instability:\n    acc_ug: -2\n"
                         "    tau_s: 10\nruns: [r]\n");
  EXPECT_THAT(ErrorOf([&] { ReadCampaignYaml(path); }),
              HasSubstr(path + ":5: imu.bias_instability.acc_ug: must not be negative"));
  path = Write("e.yaml", "site: {latitude_deg: 5}\nimu: {output: rate}\nruns:\n  - {name: r, temperature_c: -300}\n");
  EXPECT_EQ(ErrorOf([&] { ReadCampaignYaml(path); }), path + ":4: runs[0].temperature_c: below absolute zero");
  path = Write("k.yaml", "site: {latitude_deg: 5}\nimu: {output: rate}\nruns:\n  - {name: r, temperature_c: 298.15}\n");
  EXPECT_THAT(ErrorOf([&] { ReadCampaignYaml(path); }),
              HasSubstr(path + ":4: runs[0].temperature_c: 298.15 degC is beyond any IMU's operating temperature"));
}

TEST_F(StrictConfigTest, ExtensionKeysReadAndWrittenBack) {
  const std::string path = Write("campaign.yaml",
                                 "site: {latitude_deg: 5}\n"
                                 "imu:\n  output: rate\n  turntable_accuracy_deg: 0.5\n"
                                 "  turn_angle_accuracy_deg: 0.02\n"
                                 "  bias_instability: {acc_ug: 20, gyro_deg_h: 0.5, tau_s: 100}\n"
                                 "runs:\n  - run01\n  - {name: run02, temperature_c: -10.5}\n  - {name: run03}\n");
  const CampaignConfig c = ReadCampaignYaml(path);
  EXPECT_EQ(c.turntable_accuracy_deg, 0.5);
  EXPECT_EQ(c.turn_angle_accuracy_deg, 0.02);
  ASSERT_TRUE(c.bias_instability);
  EXPECT_EQ(c.bias_instability->acc_ug, 20.0);
  EXPECT_DOUBLE_EQ(c.bias_instability->acc_mps2(), 20e-6 * kStandardGravityMps2);
  EXPECT_DOUBLE_EQ(c.bias_instability->gyro_radps(), 0.5 * kDegToRad / 3600.0);
  EXPECT_EQ(c.bias_instability->tau_s, 100.0);
  EXPECT_EQ(c.runs, (std::vector<std::string>{"run01", "run02", "run03"}));
  EXPECT_EQ(c.run_temperature_c, (std::map<std::string, double>{{"run02", -10.5}}));

  const std::string again = (dir_ / "again.yaml").string();
  WriteCampaignYaml(c, again);
  const CampaignConfig r = ReadCampaignYaml(again);
  EXPECT_EQ(r.turn_angle_accuracy_deg, c.turn_angle_accuracy_deg);
  EXPECT_EQ(r.bias_instability->gyro_deg_h, 0.5);
  EXPECT_EQ(r.runs, c.runs);
  EXPECT_EQ(r.run_temperature_c, c.run_temperature_c);
}

TEST_F(StrictConfigTest, PerfectTableIsWrittenWithAStatedAccuracy) {
  SimulatorOptions o;
  o.rate_hz = 10.0;
  o.static_s = 1.0;
  o.turn_s = 2.0;
  o.move_s = 1.0;
  o.roughness_deg = 0.0;
  const SimulatedCampaign c = Simulate(o);
  EXPECT_EQ(c.config.turntable_accuracy_deg, 0.0);  // in memory: the table's truth
  WriteSimulatedCampaign(c, (dir_ / "sim").string(), false);
  const CampaignConfig r = ReadCampaignYaml((dir_ / "sim" / "campaign.yaml").string());
  EXPECT_EQ(r.turntable_accuracy_deg, kPerfectTableAccuracyDeg);
}

}  // namespace
}  // namespace simucal
