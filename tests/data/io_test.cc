// The campaign files (contract.md): round trips, byte-identical writes,
// and one test per kind of bad input, checking that the message names the
// file, the line and the problem.
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "src/data/campaign.h"
#include "src/data/grade.h"
#include "src/model/earth.h"
#include "src/base/error.h"
#include "src/data/io/campaign_io.h"
#include "src/data/io/file_util.h"
#include "src/plan/plan.h"
#include "src/plan/plan_make.h"
#include "tests/input_error.h"

namespace simucal {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;

class IoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = "/tmp/simucal_io_test_" + std::to_string(::getpid()) + "/" + info->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(fs::path(dir_).parent_path()); }

  std::string Path(const std::string& name) const { return dir_ + "/" + name; }

  std::string Write(const std::string& name, const std::string& text) const {
    const std::string path = Path(name);
    fs::create_directories(fs::path(path).parent_path());
    std::ofstream(path, std::ios::binary) << text;
    return path;
  }

  std::string dir_;
};

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

using testing_errors::ErrorOf;

// Files in dir other than the expected ones (e.g. left-over temporaries).
std::vector<std::string> FilesIn(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

CampaignConfig FullConfig() {
  CampaignConfig c;
  c.latitude_deg = 56.84;
  c.height_m = 270.0;
  c.gravity_mps2 = 9.8155;
  c.output = OutputKind::kIncrement;
  c.turntable_accuracy_deg = 1.5;
  c.turn_angle_accuracy_deg = 0.001;
  c.bias_instability = BiasInstabilitySpec{2.0, 0.005, 300.0};
  c.noise = NoiseSpec{0.005, 0.01};
  c.gyro_unit = "counts";
  c.acc_unit = "g";
  NominalConversion nom;
  nom.gyro_offset = {32768, 32768, 32767.5};
  nom.gyro_scale = {4770, 4771.25, -4770};
  nom.acc_offset = {32768, 1e-3, 0};
  nom.acc_scale = {414, 414, 1.0 / 3.0};
  c.nominal = nom;
  c.expected = ExpectedMagnitudes{1.0e-3, 3.0e-4, 1.5e-4, 1.5e-6, 1.0e-4, 7.0e-5};
  c.grade = UnitGrade::kMems;
  c.runs = {"run01", "run02", "03"};
  c.simulation = {{"seed", "42"}, {"roughness_deg", "1.0"}, {"note", "a: b # c"}, {"empty", ""}};
  return c;
}

ImuLog MakeLog(OutputKind kind, int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-9, 3);
  ImuLog log;
  log.kind = kind;
  for (int i = 0; i < n; ++i) {
    log.t.push_back(12.5 + 0.01 * i + 1e-7 * (i % 3));
    std::array<double, 6> v;
    for (double& x : v) x = mantissa(rng) * std::pow(10.0, exponent(rng));
    log.v.push_back(v);
  }
  return log;
}

void ExpectSameSamples(const ImuLog& a, const ImuLog& b) {
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a.kind, b.kind);
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_NEAR(a.t[i], b.t[i], 1e-6) << i;
    for (int k = 0; k < 6; ++k) {
      EXPECT_LE(std::abs(a.v[i][k] - b.v[i][k]), 1e-11 * std::abs(a.v[i][k])) << i << " " << k;
    }
  }
}

void ExpectSamePlan(const Plan& a, const Plan& b) {
  ASSERT_EQ(a.steps.size(), b.steps.size());
  for (size_t i = 0; i < a.steps.size(); ++i) {
    const Step& x = a.steps[i];
    const Step& y = b.steps[i];
    EXPECT_EQ(x.id, y.id);
    EXPECT_EQ(x.kind, y.kind) << x.id;
    EXPECT_EQ(x.up_b, y.up_b) << x.id;
    EXPECT_EQ(x.north_b, y.north_b) << x.id;
    EXPECT_EQ(x.axis, y.axis) << x.id;
    EXPECT_EQ(x.angle_rad, y.angle_rad) << x.id;
  }
}

Truth MakeTruth() {
  Truth truth;
  for (int r = 0; r < 2; ++r) {
    RunTruth rt;
    for (int i = 0; i < kNumParams; ++i) ParamRef(rt.params, i) = (i + 1) * 1.234567890123e-5 / (r + 1);
    rt.attitudes["A1"] = DefaultPlan().steps[0].Attitude();
    rt.attitudes["S1P0"] = RotationAbout<double>(Vec3<double>(0.6, 0.8, 0.0), 0.0123) *
                           DefaultPlan().steps[9].Attitude();
    truth.runs["run0" + std::to_string(r + 1)] = rt;
  }
  return truth;
}

constexpr const char* kCampaignYaml =
    "site:\n"
    "  latitude_deg: 56.84\n"
    "imu:\n"
    "  output: rate\n"
    "runs: [run01]\n";

constexpr const char* kPlanYaml =
    "steps:\n"
    "  - id: S1P0\n"
    "    kind: static\n"
    "    up: [0, 1, 0]\n"
    "    north: [1, 0, 0]\n"
    "  - id: S1R1\n"
    "    kind: rotation\n"
    "    axis: north\n"
    "    angle_deg: 180\n"
    "  - id: S1P1\n"
    "    kind: static\n"
    "    up: [0, -1, 0]\n"
    "    north: [1, 0, 0]\n";

constexpr const char* kRateCsv =
    "t,gx,gy,gz,ax,ay,az\n"
    "0.00,0,0,0,0,9.8,0\n"
    "0.01,0,0,0,0,9.8,0\n"
    "0.02,0,0,0,0,9.8,0\n";

// ---------------------------------------------------------------- campaign.h

TEST(CampaignTest, SmallHelpers) {
  EXPECT_STREQ(OutputKindName(OutputKind::kRate), "rate");
  EXPECT_STREQ(OutputKindName(OutputKind::kIncrement), "increment");
  const NoiseSpec noise{0.005, 0.01};
  EXPECT_DOUBLE_EQ(noise.arw_rad_sqrt_s(), 0.005 * kPi / 180.0 / 60.0);
  EXPECT_DOUBLE_EQ(noise.vrw_mps_sqrt_s(), 0.01 / 60.0);
  const ExpectedMagnitudes e{1, 2, 3, 4, 5, 6};
  for (int i = 0; i < kNumParams; ++i) {
    const std::string name = ParamTable()[i].name;
    const double want = name.find("acc_bias") == 0        ? 1
                        : name.find("acc_scale") == 0     ? 2
                        : name.find("acc_misalign") == 0  ? 3
                        : name.find("gyro_bias") == 0     ? 4
                        : name.find("gyro_scale") == 0    ? 5
                                                          : 6;
    EXPECT_EQ(e.ForParam(i), want) << name;
  }
  Segments segments;
  segments.rows = {{"A1", 1, 2, 2}, {"A2", 3, 4, 3}};
  ASSERT_NE(segments.Find("A2"), nullptr);
  EXPECT_EQ(segments.Find("A2")->t_start, 3);
  EXPECT_EQ(segments.Find("A3"), nullptr);
}

TEST(CampaignTest, MakeSite) {
  CampaignConfig c;
  c.latitude_deg = 56.84;
  c.height_m = 270.0;
  Site site = c.MakeSite();
  EXPECT_DOUBLE_EQ(site.latitude_rad, 56.84 * kDegToRad);
  EXPECT_EQ(site.height_m, 270.0);
  EXPECT_DOUBLE_EQ(site.gravity_mps2, NormalGravity(56.84 * kDegToRad, 270.0));
  c.gravity_mps2 = 9.8155;
  EXPECT_EQ(c.MakeSite().gravity_mps2, 9.8155);
  c.latitude_deg.reset();
  EXPECT_EQ(c.MakeSite().latitude_rad, 0.0);
  EXPECT_EQ(c.MakeSite().gravity_mps2, 9.8155);
}

TEST(CampaignTest, Increment) {
  ImuLog log;
  log.t = {1.0, 1.5};
  log.v = {{0, 0, 0, 0, 0, 0}, {1, 2, 3, 4, 5, 6}};
  Vec3<double> dtheta, dv;
  log.kind = OutputKind::kRate;
  log.Increment(1, &dtheta, &dv);
  EXPECT_EQ(dtheta, Vec3<double>(0.5, 1.0, 1.5));
  EXPECT_EQ(dv, Vec3<double>(2.0, 2.5, 3.0));
  log.kind = OutputKind::kIncrement;
  log.Increment(1, &dtheta, &dv);
  EXPECT_EQ(dtheta, Vec3<double>(1, 2, 3));
  EXPECT_EQ(dv, Vec3<double>(4, 5, 6));
}

// ------------------------------------------------------------ campaign.yaml

TEST_F(IoTest, CampaignYamlRoundTripAllKeys) {
  const CampaignConfig c = FullConfig();
  WriteCampaignYaml(c, Path("campaign.yaml"));
  const CampaignConfig r = ReadCampaignYaml(Path("campaign.yaml"));
  EXPECT_EQ(r.latitude_deg, c.latitude_deg);
  EXPECT_EQ(r.height_m, c.height_m);
  EXPECT_EQ(r.gravity_mps2, c.gravity_mps2);
  EXPECT_EQ(r.output, c.output);
  EXPECT_EQ(r.turntable_accuracy_deg, c.turntable_accuracy_deg);
  EXPECT_EQ(r.turn_angle_accuracy_deg, c.turn_angle_accuracy_deg);
  ASSERT_TRUE(r.bias_instability);
  EXPECT_EQ(r.bias_instability->acc_ug, 2.0);
  EXPECT_EQ(r.bias_instability->gyro_deg_h, 0.005);
  EXPECT_EQ(r.bias_instability->tau_s, 300.0);
  ASSERT_TRUE(r.noise);
  EXPECT_EQ(r.noise->arw_deg_sqrt_h, 0.005);
  EXPECT_EQ(r.noise->vrw_mps_sqrt_h, 0.01);
  EXPECT_EQ(r.gyro_unit, "counts");
  EXPECT_EQ(r.acc_unit, "g");
  ASSERT_TRUE(r.nominal);
  EXPECT_EQ(r.nominal->gyro_offset, c.nominal->gyro_offset);
  EXPECT_EQ(r.nominal->gyro_scale, c.nominal->gyro_scale);
  EXPECT_EQ(r.nominal->acc_offset, c.nominal->acc_offset);
  EXPECT_EQ(r.nominal->acc_scale, c.nominal->acc_scale);
  ASSERT_TRUE(r.expected);
  for (int i = 0; i < kNumParams; ++i) EXPECT_EQ(r.expected->ForParam(i), c.expected->ForParam(i));
  EXPECT_EQ(r.grade, UnitGrade::kMems);
  EXPECT_EQ(r.runs, c.runs);
  EXPECT_EQ(r.simulation, c.simulation);

  WriteCampaignYaml(r, Path("again.yaml"));
  EXPECT_EQ(ReadBytes(Path("campaign.yaml")), ReadBytes(Path("again.yaml")));
}

TEST_F(IoTest, CampaignYamlDefaults) {
  const CampaignConfig c = ReadCampaignYaml(Write("campaign.yaml", kCampaignYaml));
  EXPECT_EQ(c.latitude_deg, 56.84);
  EXPECT_EQ(c.height_m, 0.0);
  EXPECT_FALSE(c.gravity_mps2);
  EXPECT_EQ(c.output, OutputKind::kRate);
  EXPECT_EQ(c.turntable_accuracy_deg, 2.0);
  EXPECT_FALSE(c.noise);
  EXPECT_FALSE(c.expected);
  EXPECT_FALSE(c.nominal);
  EXPECT_FALSE(c.grade);  // inferred from the white noise where it is needed
  EXPECT_EQ(c.gyro_unit, "rad/s");
  EXPECT_EQ(c.acc_unit, "m/s^2");
  EXPECT_EQ(c.runs, std::vector<std::string>{"run01"});
  EXPECT_TRUE(c.simulation.empty());
}

TEST_F(IoTest, CampaignYamlContractExample) {
  const std::string text =
      "site:\n"
      "  latitude_deg: 56.84       # required\n"
      "  height_m: 270.0\n"
      "  gravity_mps2: 9.8155\n"
      "imu:\n"
      "  output: increment\n"
      "  turntable_accuracy_deg: 2.0\n"
      "  noise:\n"
      "    arw_deg_sqrt_h: 0.005\n"
      "    vrw_mps_sqrt_h: 0.01\n"
      "  gyro_unit: deg\n"
      "  acc_unit: m/s\n"
      "  expected:\n"
      "    acc_bias_mps2: 1.0e-3\n"
      "    acc_scale: 3.0e-4\n"
      "    acc_misalign_rad: 1.5e-4\n"
      "    gyro_bias_radps: 1.5e-6\n"
      "    gyro_scale: 1.0e-4\n"
      "    gyro_misalign_rad: 7.0e-5\n"
      "runs: [run01, run02]\n";
  const CampaignConfig c = ReadCampaignYaml(Write("campaign.yaml", text));
  EXPECT_EQ(c.output, OutputKind::kIncrement);
  // Increment units are stored in their rate form.
  EXPECT_EQ(c.gyro_unit, "deg/s");
  EXPECT_EQ(c.acc_unit, "m/s^2");
  EXPECT_EQ(c.expected->gyro_misalign_rad, 7.0e-5);
  EXPECT_EQ(c.runs, (std::vector<std::string>{"run01", "run02"}));
}

TEST_F(IoTest, CampaignYamlHandheld) {
  const CampaignConfig c = ReadCampaignYaml(Write(
      "campaign.yaml", "site:\n  gravity_mps2: 9.81\nimu:\n  output: rate\nruns: [r]\n"));
  EXPECT_FALSE(c.latitude_deg);
  EXPECT_EQ(c.MakeSite().gravity_mps2, 9.81);
  EXPECT_EQ(c.MakeSite().latitude_rad, 0.0);
}

struct BadYaml {
  const char* name;
  const char* text;
  int line;
  const char* problem;
};

void PrintTo(const BadYaml& b, std::ostream* os) { *os << b.name; }

class BadCampaignYamlTest : public IoTest, public ::testing::WithParamInterface<BadYaml> {};

TEST_P(BadCampaignYamlTest, NamesFileLineAndProblem) {
  const std::string path = Write("campaign.yaml", GetParam().text);
  const std::string msg = ErrorOf([&] { ReadCampaignYaml(path); });
  const std::string where =
      GetParam().line > 0 ? path + ":" + std::to_string(GetParam().line) + ": " : path + ": ";
  EXPECT_THAT(msg, HasSubstr(where));
  EXPECT_THAT(msg, HasSubstr(GetParam().problem));
}

INSTANTIATE_TEST_SUITE_P(
    Cases, BadCampaignYamlTest,
    ::testing::Values(
        BadYaml{"SyntaxError", "site:\n  latitude_deg: 56\nimu: [rate\nruns: [r]\n", 4,
                "YAML syntax error"},
        BadYaml{"UnknownGrade",
                "site:\n  latitude_deg: 56\nimu:\n  output: rate\n  grade: tactical\nruns: [r]\n", 5,
                "imu.grade: unknown grade 'tactical' (known: nav, mems, consumer)"},
        BadYaml{"UnknownOutput",
                "site:\n  latitude_deg: 56\nimu:\n  output: velocity\nruns: [r]\n", 4,
                "imu.output: unknown output kind 'velocity' (allowed: rate, increment)"},
        BadYaml{"MissingOutput", "site:\n  latitude_deg: 56\nimu:\n  noise: x\nruns: [r]\n", 4,
                "missing required key 'imu.output'"},
        BadYaml{"MissingLatitude", "site:\n  height_m: 5\nimu:\n  output: rate\nruns: [r]\n", 2,
                "missing required key 'site.latitude_deg'"},
        BadYaml{"MissingSite", "imu:\n  output: rate\nruns: [r]\n", 1,
                "missing required key 'site'"},
        BadYaml{"MissingRuns", "site:\n  latitude_deg: 56\nimu:\n  output: rate\n", 1,
                "missing required key 'runs'"},
        BadYaml{"EmptyRuns", "site:\n  latitude_deg: 56\nimu:\n  output: rate\nruns: []\n", 5,
                "runs: expected a non-empty list"},
        BadYaml{"DuplicateRun",
                "site:\n  latitude_deg: 56\nimu:\n  output: rate\nruns:\n  - a\n  - a\n", 7,
                "run 'a' is listed twice"},
        // 9.81 typed for the local g at 56.84 deg, 270 m: 579 mGal off, which
        // every accelerometer scale factor would absorb unseen.
        BadYaml{"GravityNoSiteHas",
                "site:\n  latitude_deg: 56.84\n  height_m: 270\n  gravity_mps2: 9.81\nimu:\n  output: rate\n"
                "runs: [r]\n",
                4, "site.gravity_mps2: 9.81 m/s^2 is 579 mGal below the WGS-84 normal gravity at latitude 56.8400 deg"},
        // Without a latitude (a handheld session) the window of every site:
        // 9.7 is below the equator's g 3000 m up less 500 mGal.
        BadYaml{"GravityNoSiteAnywhereHas", "site:\n  gravity_mps2: 9.7\nimu:\n  output: rate\nruns: [r]\n", 2,
                "site.gravity_mps2: 9.7 m/s^2 is a g no site on the Earth's surface has"},
        BadYaml{"NotANumber",
                "site:\n  latitude_deg: 56\n  height_m: abc\nimu:\n  output: rate\nruns: [r]\n", 3,
                "site.height_m: 'abc' is not a number"},
        BadYaml{"MapInsteadOfNumber",
                "site:\n  latitude_deg:\n    x: 1\nimu:\n  output: rate\nruns: [r]\n", 3,
                "site.latitude_deg: expected a number"},
        BadYaml{"NonFiniteNan",
                "site:\n  latitude_deg: nan\nimu:\n  output: rate\nruns: [r]\n", 2,
                "site.latitude_deg: 'nan' is not a finite number"},
        BadYaml{"NonFiniteYamlInf",
                "site:\n  latitude_deg: 5\n  height_m: -.inf\nimu:\n  output: rate\nruns: [r]\n",
                3, "site.height_m: '-.inf' is not a finite number"},
        BadYaml{"NegativeAccuracy",
                "site:\n  latitude_deg: 5\nimu:\n  output: rate\n  turntable_accuracy_deg: -1\n"
                "runs: [r]\n",
                5, "imu.turntable_accuracy_deg: must be positive"},
        // Issue 13 case 4: a zero accuracy made every attitude prior a 1e-6 rad constraint.
        BadYaml{"ZeroAccuracy",
                "site:\n  latitude_deg: 5\nimu:\n  output: rate\n  turntable_accuracy_deg: 0\n"
                "runs: [r]\n",
                5, "imu.turntable_accuracy_deg: must be positive"},
        BadYaml{"ZeroTurnAngleAccuracy",
                "site:\n  latitude_deg: 5\nimu:\n  output: rate\n  turn_angle_accuracy_deg: 0.0\n"
                "runs: [r]\n",
                5, "imu.turn_angle_accuracy_deg: must be positive"},
        BadYaml{"BiasInstabilityWithoutTau",
                "site:\n  latitude_deg: 5\nimu:\n  output: rate\n  bias_instability:\n    acc_ug: 2\n"
                "runs: [r]\n",
                6, "imu.bias_instability.tau_s"},
        BadYaml{"NegativeBiasInstability",
                "site:\n  latitude_deg: 5\nimu:\n  output: rate\n  bias_instability:\n"
                "    gyro_deg_h: -0.005\n    tau_s: 300\nruns: [r]\n",
                6, "imu.bias_instability.gyro_deg_h: must not be negative"},
        BadYaml{"NegativeNoise",
                "site:\n  latitude_deg: 5\nimu:\n  output: rate\n  noise:\n"
                "    arw_deg_sqrt_h: 0.1\n    vrw_mps_sqrt_h: -0.01\nruns: [r]\n",
                7, "imu.noise.vrw_mps_sqrt_h: must not be negative"},
        BadYaml{"IncompleteNoise",
                "site:\n  latitude_deg: 5\nimu:\n  output: rate\n  noise:\n"
                "    arw_deg_sqrt_h: 0.1\nruns: [r]\n",
                6, "missing required key 'imu.noise.vrw_mps_sqrt_h'"},
        BadYaml{"UnknownUnit",
                "site:\n  latitude_deg: 5\nimu:\n  output: rate\n  gyro_unit: deg\nruns: [r]\n", 5,
                "imu.gyro_unit: unknown unit 'deg' for output: rate (allowed: rad/s, deg/s, "
                "deg/h, counts)"},
        BadYaml{"CountsWithoutNominal",
                "site:\n  latitude_deg: 5\nimu:\n  output: rate\n  acc_unit: counts\nruns: [r]\n",
                4, "unit counts needs imu.nominal"},
        BadYaml{"ShortNominalVector",
                "site:\n  latitude_deg: 5\nimu:\n  output: rate\n  nominal:\n"
                "    acc_scale: [1, 2]\nruns: [r]\n",
                6, "imu.nominal.acc_scale: expected a sequence of 3 numbers, found 2"},
        BadYaml{"LatitudeOutOfRange",
                "site:\n  latitude_deg: 91\nimu:\n  output: rate\nruns: [r]\n", 2,
                "is not a latitude"},
        BadYaml{"NotAMap", "just text\n", 1, "expected a map of site, imu and runs"},
        BadYaml{"OnlyComments", "# nothing\n", 0, "empty file"},
        BadYaml{"Empty", "", 0, "empty file"}),
    [](const auto& info) { return std::string(info.param.name); });

// ---------------------------------------------------------------- plan.yaml

TEST_F(IoTest, PlanYamlRoundTripDefaultPlan) {
  const Plan plan = DefaultPlan();
  WritePlanYaml(plan, Path("plan.yaml"));
  const Plan read = ReadPlanYaml(Path("plan.yaml"));
  ExpectSamePlan(plan, read);
  for (size_t i = 0; i < read.steps.size(); ++i) EXPECT_GT(read.steps[i].line, 0);
  WritePlanYaml(read, Path("again.yaml"));
  EXPECT_EQ(ReadBytes(Path("plan.yaml")), ReadBytes(Path("again.yaml")));
  EXPECT_THAT(ReadBytes(Path("plan.yaml")), HasSubstr("up: [1, 0, 0]"));
  EXPECT_THAT(ReadBytes(Path("plan.yaml")), HasSubstr("angle_deg: 180\n"));
}

TEST_F(IoTest, PlanYamlArbitraryAnglesRoundTripExactly) {
  Plan plan;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-2.0 * kPi, 2.0 * kPi);
  for (int i = 0; i < 50; ++i) {
    Step a;
    a.id = "P" + std::to_string(i);
    a.up_b = Vec3<double>(0, 1, 0);
    a.north_b = Vec3<double>(1, 0, 0);
    Step r;
    r.id = "R" + std::to_string(i);
    r.kind = StepKind::kRotation;
    r.axis = GeoAxis::kUp;
    r.angle_rad = angle(rng);
    Step b = a;
    b.id = "Q" + std::to_string(i);
    // L = I before the turn; after it, north in b is the first row of the turn.
    b.north_b = r.Turn().row(0).transpose();
    plan.steps.insert(plan.steps.end(), {a, r, b});
  }
  WritePlanYaml(plan, Path("plan.yaml"));
  const Plan read = ReadPlanYaml(Path("plan.yaml"));
  ASSERT_EQ(read.steps.size(), plan.steps.size());
  for (size_t i = 0; i < plan.steps.size(); ++i) {
    EXPECT_NEAR(read.steps[i].angle_rad, plan.steps[i].angle_rad, 1e-15) << i;
    EXPECT_LE((read.steps[i].north_b - plan.steps[i].north_b).norm(), 1e-15) << i;
  }
}

TEST_F(IoTest, PlanYamlContractExampleLinesAndNormalisation) {
  std::string text = kPlanYaml;
  text.replace(text.find("up: [0, -1, 0]"), 14, "up: [0, -2, 0]");
  const Plan plan = ReadPlanYaml(Write("plan.yaml", text));
  ASSERT_EQ(plan.steps.size(), 3u);
  EXPECT_EQ(plan.steps[0].line, 2);
  EXPECT_EQ(plan.steps[1].line, 6);
  EXPECT_EQ(plan.steps[2].line, 10);
  EXPECT_EQ(plan.steps[1].kind, StepKind::kRotation);
  EXPECT_EQ(plan.steps[1].axis, GeoAxis::kNorth);
  EXPECT_EQ(plan.steps[1].angle_rad, kPi);
  EXPECT_EQ(plan.steps[2].up_b, Vec3<double>(0, -1, 0));
}

class BadPlanYamlTest : public IoTest, public ::testing::WithParamInterface<BadYaml> {};

TEST_P(BadPlanYamlTest, NamesFileLineAndProblem) {
  std::string text = kPlanYaml;
  const std::string edit = GetParam().text;  // "old|new"
  const size_t bar = edit.find('|');
  const std::string from = edit.substr(0, bar), to = edit.substr(bar + 1);
  ASSERT_NE(text.find(from), std::string::npos) << from;
  text.replace(text.find(from), from.size(), to);
  const std::string path = Write("plan.yaml", text);
  const std::string msg = ErrorOf([&] { ReadPlanYaml(path); });
  EXPECT_THAT(msg, HasSubstr(path + ":" + std::to_string(GetParam().line) + ": "));
  EXPECT_THAT(msg, HasSubstr(GetParam().problem));
}

INSTANTIATE_TEST_SUITE_P(
    Cases, BadPlanYamlTest,
    ::testing::Values(
        BadYaml{"UnknownKind", "kind: rotation|kind: spin", 7,
                "step 'S1R1': kind: unknown step kind 'spin' (allowed: static, rotation)"},
        BadYaml{"UnknownAxis", "axis: north|axis: west", 8,
                "step 'S1R1': axis: unknown axis 'west' (allowed: north, up, east)"},
        BadYaml{"ShortVector", "up: [0, 1, 0]|up: [0, 1]", 4,
                "step 'S1P0': up: expected a sequence of 3 numbers, found 2"},
        BadYaml{"ScalarVector", "up: [0, 1, 0]|up: 1", 4,
                "step 'S1P0': up: expected a sequence of 3 numbers"},
        BadYaml{"NotANumberInVector", "north: [1, 0, 0]|north: [1, x, 0]", 5,
                "step 'S1P0': north[1]: 'x' is not a number"},
        BadYaml{"NonFiniteAngle", "angle_deg: 180|angle_deg: .inf", 9,
                "step 'S1R1': angle_deg: '.inf' is not a finite number"},
        BadYaml{"MissingAngle", "    angle_deg: 180\n|", 6,
                "step 'S1R1': missing required key 'angle_deg'"},
        BadYaml{"MissingId", "- id: S1R1\n    kind|- kind", 6, "step 2: missing required key 'id'"},
        BadYaml{"SyntaxError", "kind: static\n    up: [0, 1, 0]|kind: static\n    up: [0, 1, 0",
                5, "YAML syntax error"},
        BadYaml{"RotationNotBetweenStatics",
                "kind: static\n    up: [0, 1, 0]\n    north: [1, 0, 0]|"
                "kind: rotation\n    axis: up\n    angle_deg: 90",
                2, "step 'S1P0': a rotation must stand between two static steps"},
        BadYaml{"TurnMismatch", "up: [0, -1, 0]|up: [0, 0, 1]", 10,
                "is not the programmed turn of static 'S1P0'"}),
    [](const auto& info) { return std::string(info.param.name); });

// ------------------------------------------------------------------ imu.csv

TEST_F(IoTest, ImuCsvRoundTripRateAndIncrement) {
  for (OutputKind kind : {OutputKind::kRate, OutputKind::kIncrement}) {
    const ImuLog log = MakeLog(kind, 500, 1);
    const std::string path = Path(std::string(OutputKindName(kind)) + ".csv");
    WriteImuCsv(log, path);
    const ImuLog read = ReadImuCsv(path, kind);
    ExpectSameSamples(log, read);
    EXPECT_EQ(read.line.front(), 2);
    EXPECT_EQ(read.line.back(), 501);
  }
  EXPECT_THAT(ReadBytes(Path("rate.csv")), ::testing::StartsWith("t,gx,gy,gz,ax,ay,az\n12.500000,"));
  EXPECT_THAT(ReadBytes(Path("increment.csv")),
              ::testing::StartsWith("t,dthx,dthy,dthz,dvx,dvy,dvz\n12.500000,"));
}

TEST_F(IoTest, ImuCsvWritesAreByteIdentical) {
  const ImuLog log = MakeLog(OutputKind::kRate, 300, 2);
  for (const std::string ext : {".csv", ".csv.gz"}) {
    WriteImuCsv(log, Path("a" + ext));
    WriteImuCsv(log, Path("b" + ext));
    EXPECT_EQ(ReadBytes(Path("a" + ext)), ReadBytes(Path("b" + ext))) << ext;
    // What was read back writes the same bytes again.
    WriteImuCsv(ReadImuCsv(Path("a" + ext), log.kind), Path("c" + ext));
    EXPECT_EQ(ReadBytes(Path("a" + ext)), ReadBytes(Path("c" + ext))) << ext;
  }
}

TEST_F(IoTest, ImuCsvGzip) {
  const ImuLog log = MakeLog(OutputKind::kIncrement, 1000, 3);
  WriteImuCsv(log, Path("imu.csv.gz"));
  WriteImuCsv(log, Path("imu.csv"));
  const std::string gz = ReadBytes(Path("imu.csv.gz"));
  ASSERT_GT(gz.size(), 10u);
  EXPECT_EQ(static_cast<unsigned char>(gz[0]), 0x1f);
  EXPECT_EQ(static_cast<unsigned char>(gz[1]), 0x8b);
  EXPECT_EQ(gz.substr(4, 4), std::string(4, '\0')) << "gzip mtime must be 0";
  EXPECT_LT(gz.size(), ReadBytes(Path("imu.csv")).size());
  EXPECT_EQ(FileContents(Path("imu.csv.gz")).view(), ReadBytes(Path("imu.csv")));
  ExpectSameSamples(log, ReadImuCsv(Path("imu.csv.gz"), log.kind));
}

// imu.csv is streamed through a 4 MiB buffer: a log of several buffers,
// with CRLF ends and comment lines everywhere (some straddle a buffer
// boundary), reads the same samples plain and gzipped, and an error far into
// the file names its true line.
TEST_F(IoTest, ImuCsvStreamedAcrossBuffers) {
  const ImuLog log = MakeLog(OutputKind::kRate, 120000, 5);
  std::string text = "# a long log\r\nt,gx,gy,gz,ax,ay,az\r\n";
  std::vector<int> line_of(log.size());
  int line = 2;
  for (size_t i = 0; i < log.size(); ++i) {
    if (i % 7 == 3) {
      text += "# comment " + std::string(i % 50, '.') + "\r\n\r\n";
      line += 2;
    }
    AppendFixed(&text, log.t[i], 6);
    for (double x : log.v[i]) {
      text += ',';
      AppendGeneral(&text, x, 17);
    }
    text += "\r\n";
    line_of[i] = ++line;
  }
  ASSERT_GT(text.size(), 3u * (size_t{4} << 20)) << "the test must span several buffers";
  Write("imu.csv", text);
  WriteFileAtomic(Path("imu.csv.gz"), text);
  for (const std::string name : {"imu.csv", "imu.csv.gz"}) {
    const ImuLog read = ReadImuCsv(Path(name), OutputKind::kRate);
    ExpectSameSamples(log, read);
    ASSERT_EQ(read.line.size(), line_of.size());
    EXPECT_EQ(read.line.front(), line_of.front());
    EXPECT_EQ(read.line.back(), line_of.back());
    EXPECT_EQ(read.line[77777], line_of[77777]);
  }
  // A bad number in the last buffer, and no line end at the end of the file.
  const size_t bad = log.size() - 10;
  std::string broken = text.substr(0, text.size() - 2);
  size_t pos = 0;
  for (int l = 1; l < line_of[bad]; ++l) pos = broken.find('\n', pos) + 1;
  broken.insert(broken.find(',', pos) + 1, "x");
  Write("bad.csv", broken);
  EXPECT_THAT(ErrorOf([&] { ReadImuCsv(Path("bad.csv"), OutputKind::kRate); }),
              HasSubstr(Path("bad.csv") + ":" + std::to_string(line_of[bad]) + ": column 'gx': '"));
}

// A line longer than the 4 MiB buffer grows it: a 6 MB comment before the
// header is skipped, and a 6 MB field is reported on its own line.
TEST_F(IoTest, ImuCsvLineLongerThanTheBuffer) {
  const std::string long_comment = "# " + std::string(6'000'000, 'c') + "\n";
  Write("long.csv", long_comment + "t,gx,gy,gz,ax,ay,az\n1,0,0,0,0,0,9.8\n2,0,0,0,0,0,9.8\n");
  const ImuLog log = ReadImuCsv(Path("long.csv"), OutputKind::kRate);
  ASSERT_EQ(log.size(), 2u);
  EXPECT_EQ(log.line[1], 4);
  Write("field.csv", "t,gx,gy,gz,ax,ay,az\n1,0,0,0,0,0,9.8\n2," + std::string(6'000'000, '7') + "x,0,0,0,0,9.8\n");
  EXPECT_THAT(ErrorOf([&] { ReadImuCsv(Path("field.csv"), OutputKind::kRate); }),
              HasSubstr(Path("field.csv") + ":3: column 'gx': '777"));
}

TEST_F(IoTest, ImuCsvKindFromHeader) {
  WriteImuCsv(MakeLog(OutputKind::kIncrement, 10, 1), Path("inc.csv.gz"));
  WriteImuCsv(MakeLog(OutputKind::kRate, 10, 1), Path("rate.csv"));
  EXPECT_EQ(ImuCsvKind(Path("inc.csv.gz")), OutputKind::kIncrement);
  EXPECT_EQ(ImuCsvKind(Path("rate.csv")), OutputKind::kRate);
  Write("other.csv", "# comment\ntime,wx,wy,wz\n1,2,3,4\n");
  EXPECT_THAT(ErrorOf([&] { ImuCsvKind(Path("other.csv")); }),
              HasSubstr(Path("other.csv") + ":2: the header names neither an increment log"));
}

// The binary cache of a parsed log: the same samples as the text, written
// outside the campaign, read while the source is unchanged, rebuilt when the
// source changes or the cache is damaged, and only a warning when it cannot
// be written.
TEST_F(IoTest, ImuCsvBinaryCache) {
  const ImuLog log = MakeLog(OutputKind::kIncrement, 3000, 8);
  fs::create_directories(Path("run"));
  WriteImuCsv(log, Path("run/imu.csv.gz"));
  const std::string source = Path("run/imu.csv.gz"), cache_dir = Path("cache");
  std::string warning = "x";
  const ImuLog first = ReadImuCsvCached(source, log.kind, cache_dir, &warning);
  EXPECT_EQ(warning, "");
  const std::string cache = ImuCachePath(cache_dir, source);
  ASSERT_TRUE(fs::exists(cache));
  EXPECT_EQ(fs::file_size(cache), 64 + 3000 * (7 * 8 + 4));
  EXPECT_EQ(std::distance(fs::directory_iterator(Path("run")), fs::directory_iterator()), 1)
      << "nothing is written beside the input";
  const ImuLog parsed = ReadImuCsv(source, log.kind);
  auto expect_identical = [](const ImuLog& a, const ImuLog& b) {
    EXPECT_EQ(a.kind, b.kind);
    EXPECT_EQ(a.t, b.t);
    EXPECT_EQ(a.v, b.v);
    EXPECT_EQ(a.line, b.line);
  };
  expect_identical(first, parsed);
  expect_identical(ReadImuCsvCached(source, log.kind, cache_dir, &warning), parsed);

  // The second read comes from the cache: a value changed in the cache shows.
  {
    std::fstream f(cache, std::ios::in | std::ios::out | std::ios::binary);
    const double marker = 12345.0;
    f.seekp(64);
    f.write(reinterpret_cast<const char*>(&marker), sizeof(marker));
  }
  EXPECT_EQ(ReadImuCsvCached(source, log.kind, cache_dir, &warning).t[0], 12345.0);
  // Another kind asked of the same file is not served from the cache.
  EXPECT_THAT(ErrorOf([&] { ReadImuCsvCached(source, OutputKind::kRate, cache_dir, &warning); }),
              HasSubstr("no column 'gx'"));

  // A changed source is parsed again.
  const ImuLog other = MakeLog(OutputKind::kIncrement, 2000, 9);
  WriteImuCsv(other, source);
  expect_identical(ReadImuCsvCached(source, log.kind, cache_dir, &warning), ReadImuCsv(source, log.kind));
  EXPECT_EQ(fs::file_size(cache), 64 + 2000 * (7 * 8 + 4));

  // A truncated cache is rebuilt.
  fs::resize_file(cache, 1000);
  expect_identical(ReadImuCsvCached(source, log.kind, cache_dir, &warning), ReadImuCsv(source, log.kind));
  EXPECT_EQ(fs::file_size(cache), 64 + 2000 * (7 * 8 + 4));

  // A cache folder that cannot be made: the samples all the same, and a warning.
  Write("blocked", "a file, not a folder");
  const ImuLog unblocked = ReadImuCsvCached(source, log.kind, Path("blocked/cache"), &warning);
  expect_identical(unblocked, ReadImuCsv(source, log.kind));
  EXPECT_THAT(warning, HasSubstr("cannot write the cache " + Path("blocked/cache")));
}

// The whole samples of a streamed log, concatenated from its blocks.
ImuLog Collect(const std::function<void(const ImuBlockSink&)>& stream, OutputKind kind, size_t* blocks = nullptr) {
  ImuLog log;
  log.kind = kind;
  size_t n = 0;
  stream([&](const ImuBlock& b) {
    ++n;
    EXPECT_GT(b.size, 0u);
    log.t.insert(log.t.end(), b.t, b.t + b.size);
    log.v.insert(log.v.end(), b.v, b.v + b.size);
    log.line.insert(log.line.end(), b.line, b.line + b.size);
    return true;
  });
  if (blocks != nullptr) *blocks = n;
  return log;
}

// The streaming readers hand over exactly ReadImuCsv's samples (text plain
// and gzipped, and the binary cache), a block at a time, and stop when asked.
TEST_F(IoTest, ImuCsvStreamed) {
  const ImuLog log = MakeLog(OutputKind::kIncrement, 10000, 12);
  fs::create_directories(Path("run"));
  WriteImuCsv(log, Path("run/imu.csv"));
  WriteImuCsv(log, Path("run/imu.csv.gz"));
  for (const std::string name : {"run/imu.csv", "run/imu.csv.gz"}) {
    const ImuLog read = ReadImuCsv(Path(name), log.kind);
    size_t blocks = 0;
    const ImuLog streamed =
        Collect([&](const ImuBlockSink& sink) { StreamImuCsv(Path(name), log.kind, sink); }, log.kind, &blocks);
    EXPECT_EQ(streamed.t, read.t);
    EXPECT_EQ(streamed.v, read.v);
    EXPECT_EQ(streamed.line, read.line);
    EXPECT_EQ(blocks, (log.size() + ImuBlockBuffer::kCapacity - 1) / ImuBlockBuffer::kCapacity);
  }
  // Stopping after the first block.
  size_t seen = 0;
  StreamImuCsv(Path("run/imu.csv"), log.kind, [&](const ImuBlock& b) {
    seen += b.size;
    return false;
  });
  EXPECT_EQ(seen, ImuBlockBuffer::kCapacity);

  // Through the cache: without one the text (and none is written), with one
  // the cache, stale the text again.
  const std::string source = Path("run/imu.csv"), cache_dir = Path("cache");
  const ImuLog parsed = ReadImuCsv(source, log.kind);
  bool from_cache = true;
  ImuLog streamed = Collect(
      [&](const ImuBlockSink& sink) { StreamImuCsvCached(source, log.kind, cache_dir, sink, &from_cache); }, log.kind);
  EXPECT_FALSE(from_cache);
  EXPECT_FALSE(fs::exists(ImuCachePath(cache_dir, source)));
  EXPECT_EQ(streamed.v, parsed.v);
  std::string warning;
  ReadImuCsvCached(source, log.kind, cache_dir, &warning);
  ASSERT_TRUE(fs::exists(ImuCachePath(cache_dir, source)));
  streamed = Collect(
      [&](const ImuBlockSink& sink) { StreamImuCsvCached(source, log.kind, cache_dir, sink, &from_cache); }, log.kind);
  EXPECT_TRUE(from_cache);
  EXPECT_EQ(streamed.t, parsed.t);
  EXPECT_EQ(streamed.v, parsed.v);
  EXPECT_EQ(streamed.line, parsed.line);
  const ImuLog other = MakeLog(OutputKind::kIncrement, 5000, 13);
  WriteImuCsv(other, source);
  streamed = Collect(
      [&](const ImuBlockSink& sink) { StreamImuCsvCached(source, log.kind, cache_dir, sink, &from_cache); }, log.kind);
  EXPECT_FALSE(from_cache);
  EXPECT_EQ(streamed.v, ReadImuCsv(source, log.kind).v);
}

// Reading ahead on a second thread hands over the same blocks in order,
// stops the reader when the sink says so, and rethrows a reader's error
// after the blocks before it, a sink's error at once.
TEST_F(IoTest, StreamReadAhead) {
  const ImuLog log = MakeLog(OutputKind::kRate, 50000, 15);
  WriteImuCsv(log, Path("imu.csv"));
  const ImuLog read = ReadImuCsv(Path("imu.csv"), log.kind);
  auto from_file = [&](const ImuBlockSink& s) { StreamImuCsv(Path("imu.csv"), log.kind, s); };
  for (size_t depth : {1, 3}) {
    const ImuLog ahead =
        Collect([&](const ImuBlockSink& sink) { StreamReadAhead(from_file, sink, depth); }, log.kind);
    EXPECT_EQ(ahead.t, read.t);
    EXPECT_EQ(ahead.v, read.v);
    EXPECT_EQ(ahead.line, read.line);
  }
  size_t blocks = 0;
  StreamReadAhead(from_file, [&](const ImuBlock&) { return ++blocks < 2; });
  EXPECT_EQ(blocks, 2u);
  // A bad number near the end: every block before it arrives first.
  std::string text(FileContents(Path("imu.csv")).view());
  text.insert(text.rfind('\n', text.size() - 2) + 1, "x");
  Write("bad.csv", text);
  size_t seen = 0;
  const std::string msg = ErrorOf([&] {
    StreamReadAhead([&](const ImuBlockSink& s) { StreamImuCsv(Path("bad.csv"), log.kind, s); },
                    [&](const ImuBlock& b) {
                      seen += b.size;
                      return true;
                    });
  });
  EXPECT_THAT(msg, HasSubstr(Path("bad.csv") + ":" + std::to_string(log.size() + 1) + ": column 't'"));
  EXPECT_EQ(seen, (log.size() - 1) / ImuBlockBuffer::kCapacity * ImuBlockBuffer::kCapacity);
  EXPECT_THAT(ErrorOf([&] {
                StreamReadAhead(from_file, [&](const ImuBlock&) -> bool { throw InputError("sink failed"); });
              }),
              HasSubstr("sink failed"));
}

// StreamImuSi converts raw units per sample exactly as LoadCampaign converts
// the whole log (counts with offsets accruing over dt, g, deg/s).
TEST_F(IoTest, StreamImuSiMatchesLoadCampaign) {
  for (const bool counts : {true, false}) {
    const std::string dir = Path(counts ? "counts" : "deg");
    fs::create_directories(dir + "/run01");
    CampaignConfig c = FullConfig();
    c.runs = {"run01"};
    if (!counts) {
      c.gyro_unit = "deg/s";
      c.nominal.reset();
    }
    WriteCampaignYaml(c, dir + "/campaign.yaml");
    ImuLog raw = MakeLog(OutputKind::kIncrement, 9000, 14);
    WriteImuCsv(raw, dir + "/run01/imu.csv.gz");
    const Campaign loaded = LoadCampaign(dir);
    const std::string path = RunImuPath(dir, dir + "/campaign.yaml", "run01");
    EXPECT_EQ(path, dir + "/run01/imu.csv.gz");
    const ImuLog streamed = Collect(
        [&](const ImuBlockSink& sink) { StreamImuSi(path, loaded.config, "", sink); }, OutputKind::kIncrement);
    EXPECT_EQ(streamed.t, loaded.runs[0].log.t);
    EXPECT_EQ(streamed.v, loaded.runs[0].log.v) << (counts ? "counts" : "deg/s");
  }
}

// A file written in pieces appears whole or not at all.
TEST_F(IoTest, AtomicFileWriterLeavesNoPartialFile) {
  for (const std::string name : {"big.txt", "big.txt.gz"}) {
    {
      AtomicFileWriter w(Path(name));
      w.Append("line 1\n");
      w.Append("line 2\n");
      EXPECT_FALSE(fs::exists(Path(name)));
    }  // no Commit: abandoned
    EXPECT_FALSE(fs::exists(Path(name)));
    EXPECT_THAT(FilesIn(dir_), ::testing::IsEmpty());
    {
      AtomicFileWriter w(Path(name));
      w.Append("line 1\n");
      w.Append("line 2\n");
      w.Commit();
    }
    EXPECT_EQ(FileContents(Path(name)).view(), "line 1\nline 2\n");
    fs::remove(Path(name));
  }
  EXPECT_THAT(ErrorOf([&] { AtomicFileWriter w(Path("no/such/folder/x.csv")); }),
              HasSubstr(Path("no/such/folder/x.csv") + ": cannot write"));
}

TEST_F(IoTest, ImuCsvFlexibleLayout) {
  const std::string text =
      "\xEF\xBB\xBF# exported by a converter\r\n"
      "# second comment\r\n"
      " temp , ax,ay,az , gx,gy,gz,t\r\n"
      "21.5, 0.1, 9.8, -0.2, 1e-5, +2e-5, -3e-5, 100.000001\r\n"
      "# a comment between samples\r\n"
      "21.6,0.1,9.8,-0.2,1E-5,2e-5,-3e-5,100.010001\r\n"
      "\r\n";
  const ImuLog log = ReadImuCsv(Write("imu.csv", text), OutputKind::kRate);
  ASSERT_EQ(log.size(), 2u);
  EXPECT_EQ(log.t[0], 100.000001);
  EXPECT_EQ(log.v[0][0], 1e-5);
  EXPECT_EQ(log.v[0][1], 2e-5);
  EXPECT_EQ(log.v[0][2], -3e-5);
  EXPECT_EQ(log.v[1][3], 0.1);
  EXPECT_EQ(log.v[1][4], 9.8);
  EXPECT_EQ(log.v[1][5], -0.2);
  EXPECT_THAT(log.line, ::testing::ElementsAre(4, 6));
}

struct BadCsv {
  const char* name;
  const char* text;
  int line;
  const char* problem;
};

void PrintTo(const BadCsv& b, std::ostream* os) { *os << b.name; }

class BadImuCsvTest : public IoTest, public ::testing::WithParamInterface<BadCsv> {};

TEST_P(BadImuCsvTest, NamesFileLineAndProblem) {
  const std::string path = Write("run01/imu.csv", GetParam().text);
  const std::string msg = ErrorOf([&] { ReadImuCsv(path, OutputKind::kRate); });
  const std::string where =
      GetParam().line > 0 ? path + ":" + std::to_string(GetParam().line) + ": " : path + ": ";
  EXPECT_THAT(msg, ::testing::StartsWith(where));
  EXPECT_THAT(msg, HasSubstr(GetParam().problem));
  // The streaming reader shares the parser: the same message.
  EXPECT_EQ(ErrorOf([&] { StreamImuCsv(path, OutputKind::kRate, [](const ImuBlock&) { return true; }); }), msg);
}

INSTANTIATE_TEST_SUITE_P(
    Cases, BadImuCsvTest,
    ::testing::Values(
        BadCsv{"Empty", "", 0, "empty file: no header line (expected t,gx,gy,gz,ax,ay,az)"},
        BadCsv{"OnlyComments", "# a\n# b\n", 0, "empty file: no header line"},
        BadCsv{"MissingColumn", "# c\nt,gx,gy,ax,ay,az\n0,1,2,3,4,5\n1,1,2,3,4,5\n", 2,
               "no column 'gz' in the header"},
        BadCsv{"IncrementLogForRate",
               "t,dthx,dthy,dthz,dvx,dvy,dvz\n0,1,2,3,4,5,6\n1,1,2,3,4,5,6\n", 1,
               "no column 'gx' in the header (expected t,gx,gy,gz,ax,ay,az); this looks like an "
               "increment log; campaign.yaml says output: rate"},
        // What the header holds instead: said after the expected names.
        BadCsv{"MissingColumnListsTheHeader", "# c\nt,gx,gy,ax,ay,az\n0,1,2,3,4,5\n1,1,2,3,4,5\n", 2,
               "no column 'gz' in the header (expected t,gx,gy,gz,ax,ay,az); the header holds t,gx,gy,ax,ay,az"},
        BadCsv{"NoHeaderLine", "0,1,2,3,4,5,6\n1,1,2,3,4,5,6\n", 1,
               "; the first line is data: imu.csv begins with the header line t,gx,gy,gz,ax,ay,az"},
        BadCsv{"CapitalNames", "T,GX,GY,GZ,AX,AY,AZ\n0,1,2,3,4,5,6\n", 1,
               "no column 't' in the header (expected t,gx,gy,gz,ax,ay,az); found 'T': column names are lower case"},
        BadCsv{"UnitsInNames", "t,gx,gy,gz(rad/s),ax,ay,az\n0,1,2,3,4,5,6\n", 1,
               "no column 'gz' in the header (expected t,gx,gy,gz,ax,ay,az); found 'gz(rad/s)': a column's name "
               "carries no unit"},
        BadCsv{"TimeNamedTime", "timestamp,gx,gy,gz,ax,ay,az\n0,1,2,3,4,5,6\n", 1,
               "; found 'timestamp': the time column is named t (seconds)"},
        BadCsv{"DuplicateColumn", "t,gx,gy,gz,ax,ay,az,gx\n", 1, "column 'gx' appears twice"},
        BadCsv{"TruncatedLine", "t,gx,gy,gz,ax,ay,az\n0,1,2,3,4,5,6\n0.01,1,2,3\n", 3,
               "expected 7 fields as in the header (line 1), found 4 (truncated line?)"},
        BadCsv{"TooManyFields", "t,gx,gy,gz,ax,ay,az\n0,1,2,3,4,5,6,7\n", 2,
               "expected 7 fields as in the header (line 1), found 8"},
        BadCsv{"NotANumber",
               "t,gx,gy,gz,ax,ay,az\n0,1,2,3,4,5,6\n# c\n0.01,1,2,3,abc,5,6\n", 4,
               "column 'ax': 'abc' is not a number"},
        BadCsv{"EmptyField", "t,gx,gy,gz,ax,ay,az\n0,1,2,3,4,5,6\n0.01,1,2,3,4,,6\n", 3,
               "column 'ay': empty field, expected a number"},
        BadCsv{"NumberWithJunk", "t,gx,gy,gz,ax,ay,az\n0,1,2,3,4,5,6\n0.01,1,2,3,4,5,6x\n", 3,
               "column 'az': '6x' is not a number"},
        BadCsv{"Nan", "t,gx,gy,gz,ax,ay,az\n0,1,2,3,4,5,6\n0.01,NaN,2,3,4,5,6\n", 3,
               "column 'gx': 'NaN' is not a finite number"},
        BadCsv{"Infinity", "t,gx,gy,gz,ax,ay,az\n0,1,2,3,4,5,6\n0.01,1,-inf,3,4,5,6\n", 3,
               "column 'gy': '-inf' is not a finite number"},
        BadCsv{"OutOfRange", "t,gx,gy,gz,ax,ay,az\n0,1,2,3,4,5,6\n0.01,1,2,1e999,4,5,6\n", 3,
               "column 'gz': '1e999' is out of the range of a double"},
        BadCsv{"DuplicateTime",
               "t,gx,gy,gz,ax,ay,az\n0,1,2,3,4,5,6\n0.5,1,2,3,4,5,6\n0.5,1,2,3,4,5,6\n", 4,
               "duplicate time 0.5: the previous sample (line 3) has the same time"},
        BadCsv{"BackwardsTime",
               "t,gx,gy,gz,ax,ay,az\n0,1,2,3,4,5,6\n0.5,1,2,3,4,5,6\n0.25,1,2,3,4,5,6\n", 4,
               "time goes backwards: 0.25 after the previous sample's 0.5 (line 3)"},
        BadCsv{"OneSample", "t,gx,gy,gz,ax,ay,az\n0,1,2,3,4,5,6\n", 0,
               "only 1 sample(s) after the header; at least 2 are needed"}),
    [](const auto& info) { return std::string(info.param.name); });

TEST_F(IoTest, ImuCsvRateLogForIncrementCampaign) {
  const std::string path = Write("imu.csv", kRateCsv);
  EXPECT_THAT(ErrorOf([&] { ReadImuCsv(path, OutputKind::kIncrement); }),
              HasSubstr(path + ":1: no column 'dthx' in the header (expected "
                               "t,dthx,dthy,dthz,dvx,dvy,dvz); this looks like a rate log; "
                               "campaign.yaml says output: increment"));
}

TEST_F(IoTest, ImuCsvMissingAndCorruptFiles) {
  EXPECT_THAT(ErrorOf([&] { ReadImuCsv(Path("none.csv"), OutputKind::kRate); }),
              HasSubstr(Path("none.csv") + ": cannot read: No such file or directory"));
  fs::create_directories(Path("dir.csv"));
  EXPECT_THAT(ErrorOf([&] { ReadImuCsv(Path("dir.csv"), OutputKind::kRate); }),
              HasSubstr(Path("dir.csv") + ": cannot read: not a regular file"));
  WriteImuCsv(MakeLog(OutputKind::kRate, 2000, 4), Path("imu.csv.gz"));
  const std::string gz = ReadBytes(Path("imu.csv.gz"));
  Write("cut.csv.gz", gz.substr(0, gz.size() / 2));
  EXPECT_THAT(ErrorOf([&] { ReadImuCsv(Path("cut.csv.gz"), OutputKind::kRate); }),
              HasSubstr(Path("cut.csv.gz") + ": truncated gzip file"));
}

// ------------------------------------------------------------- segments.csv

Segments MakeSegments(const Plan& plan) {
  Segments s;
  double t = 10.0;
  int line = 2;
  for (const Step& step : plan.steps) {
    const double len = step.is_static() ? 60.0 : 20.0;
    s.rows.push_back({step.id, t, t + len, line++});
    t += len + 0.5;
  }
  return s;
}

TEST_F(IoTest, SegmentsCsvRoundTrip) {
  const Plan plan = DefaultPlan();
  Segments s = MakeSegments(plan);
  s.rows[0].t_start = 1.0 / 3.0;
  WriteSegmentsCsv(s, Path("segments.csv"));
  const Segments r = ReadSegmentsCsv(Path("segments.csv"));
  ASSERT_EQ(r.rows.size(), s.rows.size());
  for (size_t i = 0; i < s.rows.size(); ++i) {
    EXPECT_EQ(r.rows[i].step, s.rows[i].step);
    EXPECT_NEAR(r.rows[i].t_start, s.rows[i].t_start, 1e-6);
    EXPECT_NEAR(r.rows[i].t_end, s.rows[i].t_end, 1e-6);
    EXPECT_EQ(r.rows[i].line, static_cast<int>(i) + 2);
  }
  CheckSegments(r, plan, Path("segments.csv"));
  EXPECT_THAT(ReadBytes(Path("segments.csv")),
              ::testing::StartsWith("step,t_start,t_end\nA1,0.333333,70.000000\n"));
  WriteSegmentsCsv(r, Path("again.csv"));
  EXPECT_EQ(ReadBytes(Path("segments.csv")), ReadBytes(Path("again.csv")));
}

TEST_F(IoTest, SegmentsCsvContractExampleWithExtras) {
  const std::string path = Write(
      "segments.csv",
      "# times in s\nt_end , step, t_start,note\n70.0,S1P0,10.0,x\n90.5,S1R1,70.5,\n"
      "151.0,S1P1,91.0,y\r\n");
  const Segments s = ReadSegmentsCsv(path);
  ASSERT_EQ(s.rows.size(), 3u);
  EXPECT_EQ(s.rows[1].step, "S1R1");
  EXPECT_EQ(s.rows[1].t_start, 70.5);
  EXPECT_EQ(s.rows[1].t_end, 90.5);
  EXPECT_EQ(s.rows[2].line, 5);
  const Plan plan = ReadPlanYaml(Write("plan.yaml", kPlanYaml));
  CheckSegments(s, plan, path);
}

class BadSegmentsCsvTest : public IoTest, public ::testing::WithParamInterface<BadCsv> {};

TEST_P(BadSegmentsCsvTest, NamesFileLineAndProblem) {
  const std::string path = Write("run01/segments.csv", GetParam().text);
  const std::string msg = ErrorOf([&] { ReadSegmentsCsv(path); });
  EXPECT_THAT(msg, ::testing::StartsWith(path + ":" + std::to_string(GetParam().line) + ": "));
  EXPECT_THAT(msg, HasSubstr(GetParam().problem));
}

INSTANTIATE_TEST_SUITE_P(
    Cases, BadSegmentsCsvTest,
    ::testing::Values(
        BadCsv{"MissingColumn", "# c\nstep,t_start\nA,1\n", 2, "no column 't_end' in the header"},
        BadCsv{"NotANumber", "step,t_start,t_end\nA,1,2\nB,3,four\n", 3,
               "column 't_end': 'four' is not a number"},
        BadCsv{"NonFinite", "step,t_start,t_end\nA,inf,2\n", 2,
               "column 't_start': 'inf' is not a finite number"},
        BadCsv{"EndNotAfterStart", "step,t_start,t_end\nA,1,2\nB,3,3\n", 3,
               "step 'B': t_end 3 is not after t_start 3"},
        BadCsv{"DuplicateStep", "step,t_start,t_end\nA,1,2\nB,3,4\nA,5,6\n", 4,
               "duplicate step 'A' (first on line 2)"},
        BadCsv{"WrongFieldCount", "step,t_start,t_end\nA,1\n", 2,
               "expected 3 fields as in the header (line 1), found 2 (truncated line?)"}),
    [](const auto& info) { return std::string(info.param.name); });

TEST_F(IoTest, CheckSegmentsAgainstPlan) {
  const Plan plan = ReadPlanYaml(Write("plan.yaml", kPlanYaml));
  const std::string path = Path("segments.csv");
  auto check = [&](const std::string& rows) {
    Write("segments.csv", "step,t_start,t_end\n" + rows);
    return ErrorOf([&] { CheckSegments(ReadSegmentsCsv(path), plan, path); });
  };
  EXPECT_THAT(check("S1P0,10,70\nS1R1,70.5,90.5\nS1X,95,96\nS1P1,91,151\n"),
              HasSubstr(path + ":4: step 'S1X' is not in plan.yaml"));
  EXPECT_THAT(check("S1P0,10,70\nS1P1,91,151\n"),
              HasSubstr(path + ": plan step 'S1R1' has no row"));
  EXPECT_THAT(check("S1P0,10,70\nS1R1,69,90.5\nS1P1,91,151\n"),
              HasSubstr(path + ":3: step 'S1R1' (69 .. 90.5) overlaps step 'S1P0' (10 .. 70)"));
  EXPECT_THAT(check("S1P0,100,170\nS1R1,70.5,90.5\nS1P1,191,251\n"),
              HasSubstr(path + ":3: step 'S1R1' (70.5 .. 90.5) starts before step 'S1P0' "
                               "(100 .. 170) which comes before it in the plan"));
  // Touching intervals do not overlap: t_start < t <= t_end.
  Write("segments.csv", "step,t_start,t_end\nS1P0,10,70\nS1R1,70,90\nS1P1,90,150\n");
  CheckSegments(ReadSegmentsCsv(path), plan, path);
}

// --------------------------------------------------------------- truth.json

TEST_F(IoTest, TruthJsonRoundTripWithAttitudes) {
  const Truth truth = MakeTruth();
  WriteTruthJson(truth, Path("truth.json"));
  const Truth read = ReadTruthJson(Path("truth.json"));
  ASSERT_EQ(read.runs.size(), truth.runs.size());
  for (const auto& [run, rt] : truth.runs) {
    ASSERT_TRUE(read.runs.count(run));
    const RunTruth& r = read.runs.at(run);
    for (int i = 0; i < kNumParams; ++i) EXPECT_EQ(ParamValue(r.params, i), ParamValue(rt.params, i));
    ASSERT_EQ(r.attitudes.size(), rt.attitudes.size());
    for (const auto& [step, l] : rt.attitudes) EXPECT_EQ(r.attitudes.at(step), l) << step;
  }
  WriteTruthJson(read, Path("again.json"));
  const std::string text = ReadBytes(Path("truth.json"));
  EXPECT_EQ(text, ReadBytes(Path("again.json")));
  EXPECT_LT(text.find("\"runs\""), text.find("\"attitudes\""));
  EXPECT_LT(text.find("\"acc_bias_x\""), text.find("\"gyro_misalign_zy\""));
}

TEST_F(IoTest, TruthJsonContractFormWithoutAttitudes) {
  std::string params;
  for (int i = 0; i < kNumParams; ++i) {
    params += std::string(i ? ", " : "") + "\"" + ParamTable()[i].name + "\": " + std::to_string(i);
  }
  const Truth t = ReadTruthJson(Write("truth.json", "{\"runs\": {\"run01\": {" + params + "}}}"));
  ASSERT_EQ(t.runs.size(), 1u);
  EXPECT_EQ(ParamValue(t.runs.at("run01").params, 20), 20.0);
  EXPECT_TRUE(t.runs.at("run01").attitudes.empty());
}

TEST_F(IoTest, TruthJsonErrors) {
  const std::string path = Path("truth.json");
  Write("truth.json", "{\"runs\": {\"run01\": {\"acc_bias_x\": 1.0}}}");
  EXPECT_THAT(ErrorOf([&] { ReadTruthJson(path); }),
              HasSubstr(path + ": run 'run01': missing parameter 'acc_bias_y'"));
  Write("truth.json", "{\n  \"runs\": {\n    \"run01\": {,\n  }\n}\n");
  const std::string msg = ErrorOf([&] { ReadTruthJson(path); });
  EXPECT_THAT(msg, HasSubstr(path + ":3: JSON parse error at line 3"));
  EXPECT_THAT(msg, Not(HasSubstr("[json.exception")));
  Write("truth.json", "{\"run\": {}}");
  EXPECT_THAT(ErrorOf([&] { ReadTruthJson(path); }), HasSubstr(path + ": missing 'runs'"));
  Write("truth.json", "{\"runs\": {}, \"attitudes\": {\"run01\": {\"A1\": [[1, 0], [0, 1]]}}}");
  EXPECT_THAT(ErrorOf([&] { ReadTruthJson(path); }),
              HasSubstr("attitude 'A1' of run 'run01' must be 3 rows of 3 numbers"));
}

// ----------------------------------------------------------- campaign folder

// A complete turntable campaign written with the writers.
// A run's log for WriteCampaign: 100 samples every 15 s from 0 to 1485 s,
// a span that holds MakeSegments' steps (10 .. 1465 s).
ImuLog CampaignLog(unsigned seed) {
  ImuLog log = MakeLog(OutputKind::kRate, 100, seed);
  for (size_t i = 0; i < log.size(); ++i) log.t[i] = 15.0 * static_cast<double>(i);
  return log;
}

void WriteCampaign(const std::string& dir, bool gzip) {
  CampaignConfig c;
  c.latitude_deg = 56.84;
  c.runs = {"run01", "run02"};
  WriteCampaignYaml(c, dir + "/campaign.yaml");
  const Plan plan = DefaultPlan();
  WritePlanYaml(plan, dir + "/plan.yaml");
  unsigned seed = 5;  // each run its own samples, as two recordings are
  for (const std::string& run : c.runs) {
    fs::create_directories(dir + "/" + run);
    WriteImuCsv(CampaignLog(seed++), dir + "/" + run + (gzip ? "/imu.csv.gz" : "/imu.csv"));
    WriteSegmentsCsv(MakeSegments(plan), dir + "/" + run + "/segments.csv");
  }
  WriteTruthJson(MakeTruth(), dir + "/truth.json");
}

TEST_F(IoTest, LoadCampaignTurntable) {
  WriteCampaign(dir_, /*gzip=*/false);
  const Campaign c = LoadCampaign(dir_ + "/");
  ASSERT_TRUE(c.plan);
  EXPECT_EQ(c.plan->steps.size(), DefaultPlan().steps.size());
  ASSERT_EQ(c.runs.size(), 2u);
  EXPECT_EQ(c.runs[1].name, "run02");
  EXPECT_EQ(c.runs[1].imu_path, dir_ + "/run02/imu.csv");
  EXPECT_EQ(c.runs[1].log.size(), 100u);
  ASSERT_TRUE(c.runs[1].segments);
  EXPECT_EQ(c.runs[1].segments->rows.size(), DefaultPlan().steps.size());
  ASSERT_TRUE(c.truth);
  EXPECT_EQ(c.truth->runs.size(), 2u);
  EXPECT_DOUBLE_EQ(c.site.latitude_rad, 56.84 * kDegToRad);
  EXPECT_DOUBLE_EQ(c.site.gravity_mps2, NormalGravity(56.84 * kDegToRad, 0.0));
}

TEST_F(IoTest, LoadCampaignHandheldGzip) {
  CampaignConfig c;
  c.gravity_mps2 = 9.81;
  c.runs = {"walk"};
  WriteCampaignYaml(c, Path("campaign.yaml"));
  fs::create_directories(Path("walk"));
  WriteImuCsv(MakeLog(OutputKind::kRate, 50, 6), Path("walk/imu.csv.gz"));
  const Campaign campaign = LoadCampaign(dir_);
  EXPECT_FALSE(campaign.plan);
  EXPECT_FALSE(campaign.truth);
  ASSERT_EQ(campaign.runs.size(), 1u);
  EXPECT_EQ(campaign.runs[0].imu_path, Path("walk/imu.csv.gz"));
  EXPECT_FALSE(campaign.runs[0].segments);
  EXPECT_EQ(campaign.site.gravity_mps2, 9.81);
}

TEST_F(IoTest, LoadCampaignErrors) {
  WriteCampaign(dir_, /*gzip=*/true);
  fs::remove(Path("run02/imu.csv.gz"));
  EXPECT_THAT(ErrorOf([&] { LoadCampaign(dir_); }),
              HasSubstr(Path("campaign.yaml") + " lists run 'run02' but " + Path("run02/imu.csv") +
                        "(.gz) does not exist"));
  fs::remove_all(Path("run02"));
  EXPECT_THAT(ErrorOf([&] { LoadCampaign(dir_); }),
              HasSubstr(Path("campaign.yaml") + " lists run 'run02' but folder " + Path("run02") +
                        " does not exist"));

  WriteCampaign(dir_, /*gzip=*/false);
  WriteImuCsv(MakeLog(OutputKind::kRate, 10, 5), Path("run01/imu.csv.gz"));
  EXPECT_THAT(ErrorOf([&] { LoadCampaign(dir_); }),
              HasSubstr("both imu.csv and imu.csv.gz exist"));
  fs::remove(Path("run01/imu.csv.gz"));

  // One recording twice: run02's log copied over run01's.
  fs::copy_file(Path("run02/imu.csv"), Path("run01/imu.csv"), fs::copy_options::overwrite_existing);
  EXPECT_THAT(ErrorOf([&] { LoadCampaign(dir_); }),
              HasSubstr(Path("run02/imu.csv") + ": the same 100 samples as " + Path("run01/imu.csv") +
                        " (run 'run01'), value for value"));
  // Streamed (over stream_min_bytes): compared by the bytes of the files.
  LoadOptions streamed;
  streamed.stream_min_bytes = 0;
  EXPECT_THAT(ErrorOf([&] { LoadCampaign(dir_, streamed); }),
              HasSubstr(Path("run02/imu.csv") + ": the same bytes as " + Path("run01/imu.csv") +
                        " (run 'run01'): two runs of a unit never log the same noise"));
  WriteImuCsv(CampaignLog(11), Path("run01/imu.csv"));
  EXPECT_NO_THROW(LoadCampaign(dir_, streamed));
  // The same samples with one value changed in its ninth digit are two logs
  // (the writer prints twelve).
  ImuLog almost = CampaignLog(11);
  almost.v[57][4] *= 1.0 + 1e-9;
  WriteImuCsv(almost, Path("run02/imu.csv"));
  EXPECT_NO_THROW(LoadCampaign(dir_));

  // segments.csv on another time base than imu.csv (absolute times against
  // times from the start), and a log cut short before the last steps.
  Segments absolute = MakeSegments(DefaultPlan());
  for (Segment& row : absolute.rows) {
    row.t_start += 1.7e9;
    row.t_end += 1.7e9;
  }
  WriteSegmentsCsv(absolute, Path("run01/segments.csv"));
  EXPECT_THAT(ErrorOf([&] { LoadCampaign(dir_); }),
              HasSubstr(Path("run01/segments.csv") + ":2: step 'A1' (1700000010 .. 1700000070 s) lies outside the "
                        "time span of " + Path("run01/imu.csv") + " (0 .. 1485 s), as every step does"));
  ImuLog short_log = CampaignLog(11);
  short_log.t.resize(90);
  short_log.v.resize(90);
  WriteImuCsv(short_log, Path("run01/imu.csv"));
  WriteSegmentsCsv(MakeSegments(DefaultPlan()), Path("run01/segments.csv"));
  EXPECT_THAT(ErrorOf([&] { LoadCampaign(dir_); }),
              HasSubstr(Path("run01/segments.csv") + ":30: step 'S3R3' (1384 .. 1404 s) lies after the end of " +
                        Path("run01/imu.csv") + " (0 .. 1335 s), where other steps lie within it: the log was cut short"));
  WriteImuCsv(CampaignLog(11), Path("run01/imu.csv"));

  Write("run01/segments.csv", "step,t_start,t_end\nA1,1,2\n");
  EXPECT_THAT(ErrorOf([&] { LoadCampaign(dir_); }),
              HasSubstr(Path("run01/segments.csv") + ": plan step 'A2' has no row"));

  Write("campaign.yaml", "site:\n  gravity_mps2: 9.81\nimu:\n  output: rate\nruns: [run01]\n");
  EXPECT_THAT(ErrorOf([&] { LoadCampaign(dir_); }),
              HasSubstr(Path("campaign.yaml") +
                        ": missing site.latitude_deg, required for a turntable campaign"));
  EXPECT_THAT(ErrorOf([&] { LoadCampaign(Path("nowhere")); }),
              HasSubstr(Path("nowhere") + ": campaign folder does not exist"));
}

// ------------------------------------------------------------------ writers

TEST_F(IoTest, FailedWritesLeaveNoFile) {
  // A directory in the way: the rename fails after the data were written.
  fs::create_directories(Path("out/imu.csv"));
  fs::create_directories(Path("out/imu.csv.gz"));
  fs::create_directories(Path("out/plan.yaml"));
  fs::create_directories(Path("out/truth.json"));
  const ImuLog log = MakeLog(OutputKind::kRate, 20, 8);
  EXPECT_THAT(ErrorOf([&] { WriteImuCsv(log, Path("out/imu.csv")); }),
              HasSubstr(Path("out/imu.csv") + ": cannot write: "));
  EXPECT_THAT(ErrorOf([&] { WriteImuCsv(log, Path("out/imu.csv.gz")); }),
              HasSubstr(Path("out/imu.csv.gz") + ": cannot write: "));
  EXPECT_THAT(ErrorOf([&] { WritePlanYaml(DefaultPlan(), Path("out/plan.yaml")); }),
              HasSubstr("cannot write"));
  EXPECT_THAT(ErrorOf([&] { WriteTruthJson(MakeTruth(), Path("out/truth.json")); }),
              HasSubstr("cannot write"));
  EXPECT_EQ(FilesIn(Path("out")),
            (std::vector<std::string>{"imu.csv", "imu.csv.gz", "plan.yaml", "truth.json"}));

  // A missing folder.
  EXPECT_THAT(ErrorOf([&] { WriteCampaignYaml(FullConfig(), Path("missing/campaign.yaml")); }),
              HasSubstr(Path("missing/campaign.yaml") + ": cannot write: No such file"));
  EXPECT_FALSE(fs::exists(Path("missing")));

  // Data a reader would reject are not written, and an old file stays.
  WriteImuCsv(log, Path("imu.csv"));
  const std::string before = ReadBytes(Path("imu.csv"));
  ImuLog bad = log;
  bad.v[7][2] = std::nan("");
  EXPECT_THAT(ErrorOf([&] { WriteImuCsv(bad, Path("imu.csv")); }),
              HasSubstr("cannot write sample 7: not finite"));
  bad = log;
  bad.t[5] = bad.t[4];
  EXPECT_THAT(ErrorOf([&] { WriteImuCsv(bad, Path("imu.csv")); }),
              HasSubstr("cannot write sample 5: time not after the previous sample's"));
  EXPECT_EQ(ReadBytes(Path("imu.csv")), before);
  Truth truth = MakeTruth();
  truth.runs["run01"].params.gyro.bias[1] = INFINITY;
  EXPECT_THAT(ErrorOf([&] { WriteTruthJson(truth, Path("t.json")); }),
              HasSubstr("gyro_bias_y is not finite"));
  EXPECT_EQ(FilesIn(dir_), (std::vector<std::string>{"imu.csv", "out"}));
}

TEST_F(IoTest, ReadersDoNotModifyInput) {
  WriteCampaign(dir_, /*gzip=*/true);
  std::vector<std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir_)) {
    if (e.is_regular_file()) files.push_back(e.path().string());
  }
  ASSERT_EQ(files.size(), 7u);
  std::vector<std::string> bytes;
  std::vector<struct stat> stats;
  for (const std::string& f : files) {
    bytes.push_back(ReadBytes(f));
    struct stat st;
    ASSERT_EQ(::stat(f.c_str(), &st), 0);
    stats.push_back(st);
  }
  LoadCampaign(dir_);
  size_t after = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir_)) after += e.is_regular_file();
  EXPECT_EQ(after, files.size());
  for (size_t i = 0; i < files.size(); ++i) {
    struct stat st;
    ASSERT_EQ(::stat(files[i].c_str(), &st), 0);
    EXPECT_EQ(st.st_mtim.tv_sec, stats[i].st_mtim.tv_sec) << files[i];
    EXPECT_EQ(st.st_mtim.tv_nsec, stats[i].st_mtim.tv_nsec) << files[i];
    EXPECT_EQ(st.st_mode, stats[i].st_mode) << files[i];
    EXPECT_EQ(ReadBytes(files[i]), bytes[i]) << files[i];
  }
}

// ------------------------------------------------------------- file_util.h

TEST(FileUtilTest, ParseNumber) {
  double v = 0;
  EXPECT_EQ(ParseNumber("1.5e-3", &v), NumberStatus::kOk);
  EXPECT_EQ(v, 1.5e-3);
  EXPECT_EQ(ParseNumber("+2", &v), NumberStatus::kOk);
  EXPECT_EQ(v, 2.0);
  EXPECT_EQ(ParseNumber("-.5", &v), NumberStatus::kOk);
  EXPECT_EQ(v, -0.5);
  EXPECT_EQ(ParseNumber("", &v), NumberStatus::kNotANumber);
  EXPECT_EQ(ParseNumber("+", &v), NumberStatus::kNotANumber);
  EXPECT_EQ(ParseNumber("+-1", &v), NumberStatus::kNotANumber);
  EXPECT_EQ(ParseNumber("0x10", &v), NumberStatus::kNotANumber);
  EXPECT_EQ(ParseNumber(" 1", &v), NumberStatus::kNotANumber);
  EXPECT_EQ(ParseNumber("nan", &v), NumberStatus::kNotFinite);
  EXPECT_EQ(ParseNumber("Infinity", &v), NumberStatus::kNotFinite);
  EXPECT_EQ(ParseNumber("1e400", &v), NumberStatus::kOutOfRange);
}

TEST(FileUtilTest, Formatting) {
  std::string s;
  AppendFixed(&s, 12.5, 6);
  s += ' ';
  AppendGeneral(&s, 1.0 / 3.0, 12);
  s += ' ';
  AppendGeneral(&s, -1.25e-7, 12);
  EXPECT_EQ(s, "12.500000 0.333333333333 -1.25e-07");
  EXPECT_EQ(FormatShortest(0.1), "0.1");
  EXPECT_EQ(FormatShortest(180.0), "180");
  EXPECT_EQ(JoinPath("a/", "b"), "a/b");
  EXPECT_EQ(JoinPath("a", "b"), "a/b");
}

}  // namespace
}  // namespace simucal
