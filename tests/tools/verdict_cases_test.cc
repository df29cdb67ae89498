// The numbered cases of issue 13 ("no confident nonsense") as a user runs
// them: `simucal calibrate` on a short simulated campaign broken the way
// each case says; the verdict it prints first, the exit status, and the
// diagnosis in REPORT.json's reasons. (Case 4's zero accuracy is the
// reader's to refuse; a tiny positive one is tested here. Case 6, 7 and the
// priors of 4 belong to the estimator's tests; case 8, one rule for the
// console, REPORT.json and report.html, to report_test.)
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <nlohmann/json.hpp>

#include "src/data/grade.h"
#include "src/model/params.h"
#include "tests/cli_helpers.h"

namespace simucal {
namespace {

namespace fs = std::filesystem;
using ::testing::AnyOf;
using ::testing::Contains;
using ::testing::HasSubstr;
using ::testing::MatchesRegex;
using ::testing::StartsWith;
using testing_cli::Result;
using testing_cli::RunShell;
using testing_cli::RunSimucal;

// Short campaigns where the physics allows: the gross errors show at any
// length, a nav unit's statics of 10 s at 20 Hz resolve Earth rate.
const char kShort[] = " --runs 1 --rate_hz 20 --static_s 10 --turn_s 5 --move_s 2 --output rate";

// flags come after kShort's, so a flag there (--runs 3) overrides its own.
fs::path Simulated(const std::string& name, const std::string& flags = "") {
  const fs::path dir = testing_cli::TempPath("simucal_verdict_cases", name);
  const Result r = RunSimucal("simulate --out " + dir.string() + kShort + " " + flags);
  EXPECT_EQ(r.code, 0) << r.out;
  return dir;
}

// An awk program over the data lines of run01/imu.csv (t,gx,gy,gz,ax,ay,az
// are $1..$7).
void EditColumns(const fs::path& campaign, const std::string& program) {
  const std::string imu = (campaign / "run01" / "imu.csv").string();
  const Result r = RunShell("awk -F, 'BEGIN{OFS=\",\"} /^[#t]/{print;next} {" + program + ";print}' " + imu + " > " +
                            imu + ".new && mv " + imu + ".new " + imu);
  ASSERT_EQ(r.code, 0) << r.out;
}

void ReplaceInFile(const fs::path& file, const std::string& from, const std::string& to) {
  std::ifstream in(file);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  in.close();
  const size_t at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from << " not in " << file;
  text.replace(at, from.size(), to);
  std::ofstream(file) << text;
}

struct Calibrated {
  Result result;
  nlohmann::json report;
  std::string reasons;  // run01's, one a line
};

Calibrated Calibrate(const fs::path& campaign, const std::string& flags = "") {
  Calibrated c;
  const fs::path out = campaign / "REPORT.json";
  c.result = RunSimucal("calibrate --campaign " + campaign.string() + " --out " + out.string() + " " + flags);
  if (!fs::exists(out)) return c;
  std::ifstream in(out);
  c.report = nlohmann::json::parse(in);
  for (const auto& r : c.report["runs"][0]["fit"]["reasons"]) c.reasons += r.get<std::string>() + "\n";
  return c;
}

// The console prints the campaign's verdict first, then each run's.
void ExpectVerdictFirst(const Calibrated& c, const std::string& verdict) {
  EXPECT_EQ(c.report["verdict"], verdict) << c.result.out;
  EXPECT_EQ(c.report["runs"][0]["fit"]["verdict"], verdict);
  EXPECT_THAT(c.result.out, HasSubstr("\nverdict: " + verdict + " (run01 " + verdict + ")\n"));
  EXPECT_THAT(c.result.out, HasSubstr("\nrun run01 (truth.json present: truth and error shown)\nverdict: " + verdict));
}

// Case 1: gx/gy swapped, ax/ay swapped, gz reversed, with and without
// segments.csv: failed (exit 4, REPORT.json written), the diagnosis naming
// the columns; `calibrate` says why on its last line (a batch log's).
struct AxesCase {
  const char* name;
  const char* program;
  const char* finding;
};

void PrintTo(const AxesCase& c, std::ostream* os) { *os << c.name; }

class AxesCaseTest : public ::testing::TestWithParam<std::tuple<AxesCase, bool>> {};

TEST_P(AxesCaseTest, FailsWithTheDiagnosisWithAndWithoutSegments) {
  const auto& [c, segments] = GetParam();
  const fs::path dir = Simulated(std::string(c.name) + (segments ? "_seg" : "_noseg"), "--seed 21");
  EditColumns(dir, c.program);
  if (!segments) fs::remove(dir / "run01" / "segments.csv");
  const Calibrated r = Calibrate(dir);
  EXPECT_EQ(r.result.code, 4) << r.result.out;
  ExpectVerdictFirst(r, "failed");
  const std::string finding = "diagnosis: " + (dir / "run01" / "imu.csv").string() + ": " + c.finding;
  EXPECT_THAT(r.reasons, StartsWith(finding + "\n"));
  EXPECT_THAT(r.result.out, HasSubstr("simucal calibrate: verdict failed: run01: " + finding));
}

INSTANTIATE_TEST_SUITE_P(
    Case1, AxesCaseTest,
    ::testing::Combine(
        ::testing::Values(
            AxesCase{"gyro_xy", "t=$2;$2=$3;$3=t", "gyro axes x and y look swapped (left-handed triad; columns gx, gy)"},
            AxesCase{"acc_xy", "t=$5;$5=$6;$6=t",
                     "accelerometer axes x and y look swapped (left-handed triad; columns ax, ay)"},
            AxesCase{"gyro_z", "$4=-$4", "gyro z axis looks reversed (left-handed triad; column gz)"}),
        ::testing::Bool()),
    [](const auto& info) {
      return std::string(std::get<0>(info.param).name) + (std::get<1>(info.param) ? "_segments" : "_no_segments");
    });

// Case 2: a Ferraris-style session, six faces then a full turn about each
// axis. A full turn ends where it started: the gyro scale factors reach the
// fit only through the attitude priors. Never ok with an implausible gyro
// scale factor: either plausible ones or failed with the reason.
TEST(VerdictCasesTest, Case2FullTurnsArePlausibleOrFailedWithTheReason) {
  const fs::path dir = testing_cli::TempPath("simucal_verdict_cases", "ferraris");
  const fs::path plan = testing_cli::TempPath("simucal_verdict_cases", "ferraris_plan.yaml");
  std::ofstream(plan) << "steps:\n"
                         "  - {id: F1, kind: static, up: [1, 0, 0], north: [0, 1, 0]}\n"
                         "  - {id: F2, kind: static, up: [-1, 0, 0], north: [0, 1, 0]}\n"
                         "  - {id: F3, kind: static, up: [0, 1, 0], north: [0, 0, 1]}\n"
                         "  - {id: F4, kind: static, up: [0, -1, 0], north: [0, 0, 1]}\n"
                         "  - {id: F5, kind: static, up: [0, 0, 1], north: [1, 0, 0]}\n"
                         "  - {id: F6, kind: static, up: [0, 0, -1], north: [1, 0, 0]}\n"
                         "  - {id: X0, kind: static, up: [1, 0, 0], north: [0, 1, 0]}\n"
                         "  - {id: XR, kind: rotation, axis: up, angle_deg: 360}\n"
                         "  - {id: X1, kind: static, up: [1, 0, 0], north: [0, 1, 0]}\n"
                         "  - {id: Y0, kind: static, up: [0, 1, 0], north: [0, 0, 1]}\n"
                         "  - {id: YR, kind: rotation, axis: up, angle_deg: 360}\n"
                         "  - {id: Y1, kind: static, up: [0, 1, 0], north: [0, 0, 1]}\n"
                         "  - {id: Z0, kind: static, up: [0, 0, 1], north: [1, 0, 0]}\n"
                         "  - {id: ZR, kind: rotation, axis: up, angle_deg: 360}\n"
                         "  - {id: Z1, kind: static, up: [0, 0, 1], north: [1, 0, 0]}\n";
  ASSERT_EQ(RunSimucal("simulate --out " + dir.string() + kShort + " --seed 22 --plan " + plan.string()).code, 0);
  const Calibrated r = Calibrate(dir);
  const std::string verdict = r.report["verdict"];
  if (verdict == "failed") {
    EXPECT_EQ(r.result.code, 4);
    EXPECT_THAT(r.reasons, AnyOf(HasSubstr("did not converge"), HasSubstr("(the cap)"), HasSubstr("implausible")));
  } else {
    for (int i = 0; i < kNumParams; ++i) {
      const char* name = ParamTable()[i].name;
      const double v = r.report["runs"][0]["parameters"][name]["value"];
      EXPECT_LE(std::abs(v), PlausibleLimit(UnitGrade::kNavigation, i)) << name;
    }
  }
  EXPECT_THAT(r.result.out, HasSubstr("\nverdict: " + verdict + " (run01 " + verdict + ")\n"));
}

// Case 3: five statics and no turns. Not ok; when the solver stops at its
// cap, the reasons name it.
TEST(VerdictCasesTest, Case3FiveStaticsAndNoTurnsIsNotOkAndCapsAreNamed) {
  const fs::path plan = testing_cli::TempPath("simucal_verdict_cases", "five_plan.yaml");
  std::ofstream(plan) << "steps:\n"
                         "  - {id: A1, kind: static, up: [1, 0, 0], north: [0, 1, 0]}\n"
                         "  - {id: A2, kind: static, up: [-1, 0, 0], north: [0, 1, 0]}\n"
                         "  - {id: A3, kind: static, up: [0, 1, 0], north: [0, 0, 1]}\n"
                         "  - {id: A4, kind: static, up: [0, -1, 0], north: [0, 0, 1]}\n"
                         "  - {id: A5, kind: static, up: [0, 0, 1], north: [1, 0, 0]}\n";
  const fs::path dir = Simulated("five", "--seed 23 --plan " + plan.string());
  const Calibrated r = Calibrate(dir);
  EXPECT_NE(r.report["verdict"], "ok") << r.result.out;
  EXPECT_NE(r.result.code, 0);
  const auto& fit = r.report["runs"][0]["fit"];
  EXPECT_TRUE(fit.contains("termination") && fit.contains("iterations") && fit.contains("final_gradient"));
  if (fit["termination"] != "CONVERGENCE") {
    EXPECT_THAT(r.reasons, HasSubstr("the solver ended with " + fit["termination"].get<std::string>()));
  }
}

// Case 4: the table's attitudes stated as exact (a tiny positive accuracy;
// zero is the reader's to refuse): the 1.5 deg set-up errors are then
// thousands of sigmas: not ok.
TEST(VerdictCasesTest, Case4ExactTurntablePriorsAreNotOk) {
  const fs::path dir = Simulated("tiny", "--seed 24");
  ReplaceInFile(dir / "campaign.yaml", "turntable_accuracy_deg: 1.5", "turntable_accuracy_deg: 0.0001");
  const Calibrated r = Calibrate(dir);
  EXPECT_EQ(r.report["verdict"], "failed") << r.result.out;
  EXPECT_EQ(r.result.code, 4);
  EXPECT_THAT(r.reasons, HasSubstr("gross mismatch"));
}

// Case 5: north of A5 reversed in plan.yaml (line 21 of the simulator's
// plan; A5's step starts at line 18).
TEST(VerdictCasesTest, Case5AHeadingTypoNamesA5AndItsLine) {
  const fs::path dir = Simulated("heading", "--seed 25");
  ReplaceInFile(dir / "plan.yaml", "  - id: A5\n    kind: static\n    up: [0, 0, 1]\n    north: [1, 0, 0]",
                "  - id: A5\n    kind: static\n    up: [0, 0, 1]\n    north: [-1, 0, 0]");
  const Calibrated r = Calibrate(dir);
  EXPECT_EQ(r.result.code, 4) << r.result.out;
  ExpectVerdictFirst(r, "failed");
  EXPECT_THAT(r.reasons, MatchesRegex("diagnosis: A5: measured heading 1(7[5-9]|80) deg from " +
                                      (dir / "plan.yaml").string() + ":18 \\(up agrees within [0-5]\\.[0-9] deg\\)\n"
                                      "(.|\n)*"));
}

// Wrong units without segments.csv: the log is checked before it is
// segmented (the segmentation's thresholds are in SI and would fail first,
// with "no static found" or a mismatch with the plan), so the hint names
// the unit to set. Bad input: exit 2, no REPORT.json.
TEST(VerdictCasesTest, WrongUnitsWithoutSegmentsGiveTheHint) {
  const fs::path deg = Simulated("degrees", "--seed 26");
  EditColumns(deg, "$2*=57.29578;$3*=57.29578;$4*=57.29578");
  fs::remove(deg / "run01" / "segments.csv");
  Calibrated r = Calibrate(deg);
  EXPECT_EQ(r.result.code, 2) << r.result.out;
  EXPECT_FALSE(fs::exists(deg / "REPORT.json"));
  EXPECT_THAT(r.result.out, HasSubstr("the gyros look like degrees: set imu.gyro_unit: deg/s"));
  const fs::path g = Simulated("g_units", "--seed 27");
  EditColumns(g, "$5/=9.80665;$6/=9.80665;$7/=9.80665");
  fs::remove(g / "run01" / "segments.csv");
  r = Calibrate(g);
  EXPECT_EQ(r.result.code, 2) << r.result.out;
  EXPECT_THAT(r.result.out, HasSubstr("the accelerometers look like g units: set imu.acc_unit: g"));
}

// The clean campaign these cases break stays ok (exit 0), and --strict
// changes nothing for it.
TEST(VerdictCasesTest, TheCleanCampaignIsOk) {
  const fs::path dir = Simulated("clean", "--seed 21");
  const Calibrated r = Calibrate(dir, "--strict");
  EXPECT_EQ(r.result.code, 0) << r.result.out;
  ExpectVerdictFirst(r, "ok");
  EXPECT_EQ(r.report["runs"][0]["fit"]["sigma_scale"], 1.0);
  EXPECT_EQ(r.report["runs"][0]["fit"]["termination"], "CONVERGENCE");
  // A closed-form method gets a verdict too, from plausibility and the diagnosis.
  const Calibrated s = Calibrate(dir, "--method sequential");
  EXPECT_EQ(s.result.code, 0) << s.result.out;
  EXPECT_EQ(s.report["runs"][0]["fit"]["verdict"], "ok");
  EXPECT_THAT(s.reasons, HasSubstr("closed-form method: no chi-square"));
  EXPECT_FALSE(s.report["runs"][0]["fit"].contains("chi_square"));
}

// The pooled refit (--pooled) of runs that do not share their scale factors
// and angles: here two different units (a run of seed 5's unit, one of
// seed 21's), the break-it probe's campaign. The top-level verdict stays
// the runs' worst (contract.md), each run being fine alone; the pooled one
// is failed with the reason, exits 4 with or without --strict, and the
// console prints it as a run's verdict.
TEST(VerdictCasesTest, PooledRunsOfTwoUnitsFailSayingTheRunsDoNotShare) {
  const fs::path a = Simulated("pooled_unit_a", "--seed 5");
  const fs::path b = Simulated("pooled_unit_b", "--seed 21");
  const fs::path m = testing_cli::TempPath("simucal_verdict_cases", "pooled_two_units");
  fs::create_directories(m);
  fs::copy_file(a / "plan.yaml", m / "plan.yaml");
  fs::copy(a / "run01", m / "run01", fs::copy_options::recursive);
  fs::copy(b / "run01", m / "run02", fs::copy_options::recursive);
  fs::copy_file(a / "campaign.yaml", m / "campaign.yaml");
  ReplaceInFile(m / "campaign.yaml", "runs: [run01]", "runs: [run01, run02]");
  for (const char* flags : {"--pooled --strict", "--pooled"}) {
    const Calibrated r = Calibrate(m, flags);
    EXPECT_EQ(r.result.code, 4) << flags << "\n" << r.result.out;
    EXPECT_EQ(r.report["verdict"], "ok") << "the runs' worst";
    for (const auto& run : r.report["runs"]) EXPECT_EQ(run["fit"]["verdict"], "ok");
    const nlohmann::json& fit = r.report["pooled"]["fit"];
    EXPECT_EQ(fit["verdict"], "failed");
    EXPECT_EQ(fit["degrees_of_freedom"], 2 * r.report["runs"][0]["fit"]["degrees_of_freedom"].get<int>() + 15);
    EXPECT_GT(fit["chi_square"].get<double>(), 1e4);
    EXPECT_EQ(fit["sharing"]["delta_degrees_of_freedom"], 15);
    EXPECT_LT(fit["sharing"]["p_value"].get<double>(), 1e-3);
    const std::string reason = fit["reasons"][0];
    EXPECT_THAT(reason, HasSubstr("the runs do not share their scale factors and angles"));
    EXPECT_THAT(reason, HasSubstr("different units, or the unit changed between the runs"));
    EXPECT_THAT(reason, HasSubstr("use the per-run values"));
    EXPECT_THAT(r.result.out, HasSubstr("\nverdict: ok (run01 ok, run02 ok); pooled refit: failed"));
    EXPECT_THAT(r.result.out, HasSubstr("biases per run\nverdict: failed (sigmas scaled by "));
    EXPECT_THAT(r.result.out, HasSubstr("\n  - the runs do not share their scale factors and angles"));
    EXPECT_THAT(r.result.out, HasSubstr("simucal calibrate: verdict failed: pooled refit: the runs do not share"));
  }
  // Without --pooled nothing of it: exit 0, no pooled block.
  const Calibrated plain = Calibrate(m, "--strict");
  EXPECT_EQ(plain.result.code, 0) << plain.result.out;
  EXPECT_FALSE(plain.report.contains("pooled"));
}

// Three runs of one unit whose scale factors and angles do not change
// between runs (--spread_other 0): the pooled verdict is ok, --strict exits
// 0, and every pooled estimate, shared or per-run bias, lies within 4 of
// its sigmas of truth.json (63 normal draws: all within 4 sigma with
// probability 0.996).
TEST(VerdictCasesTest, PooledRunsOfOneUnitAreOkAndWithinTheirSigmasOfTheTruth) {
  const fs::path dir = Simulated("pooled_one_unit", "--runs 3 --seed 7 --spread_other 0");
  ASSERT_TRUE(fs::exists(dir / "run03"));
  const Calibrated r = Calibrate(dir, "--pooled --strict");
  EXPECT_EQ(r.result.code, 0) << r.result.out;
  const nlohmann::json& pooled = r.report["pooled"];
  EXPECT_EQ(pooled["fit"]["verdict"], "ok") << r.result.out;
  EXPECT_EQ(pooled["fit"]["sigma_scale"], 1.0);
  EXPECT_THAT(pooled["fit"]["reasons"][0].get<std::string>(), StartsWith("the runs share their scale factors"));
  EXPECT_EQ(pooled["fit"]["degrees_of_freedom"],
            3 * r.report["runs"][0]["fit"]["degrees_of_freedom"].get<int>() + 2 * 15);
  EXPECT_THAT(r.result.out, HasSubstr("; pooled refit: ok (not in the campaign's verdict"));
  std::ifstream in(dir / "truth.json");
  const nlohmann::json truth = nlohmann::json::parse(in);
  ASSERT_EQ(pooled["runs"].size(), 3u);
  for (const auto& run : pooled["runs"]) {
    const nlohmann::json& t = truth["runs"][run["name"].get<std::string>()];
    for (int i = 0; i < kNumParams; ++i) {
      const char* name = ParamTable()[i].name;
      const nlohmann::json& p = run["parameters"][name];
      ASSERT_TRUE(p["sigma"].is_number()) << name;
      EXPECT_LT(std::abs(p["value"].get<double>() - t[name].get<double>()), 4.0 * p["sigma"].get<double>())
          << run["name"] << " " << name;
    }
  }
}

// One unit whose scale factors and angles changed a little between two
// runs (--spread_other 0.02: 2 % of their magnitudes, a few of their
// sigmas): the pooled chi-square rises by 50.5 for 15 dof (p = 1e-5), a
// misfit, with its sigmas scaled; --strict exits 5 as for a run's misfit,
// without it 0. (At 0.01 the change is not resolved at 1e-3: p = 0.004.)
TEST(VerdictCasesTest, PooledRunsOfAUnitThatChangedAreAMisfitThatStrictRefuses) {
  const fs::path dir = Simulated("pooled_changed", "--runs 2 --seed 11 --spread_other 0.02");
  ASSERT_TRUE(fs::exists(dir / "run02"));
  const Calibrated strict = Calibrate(dir, "--pooled --strict");
  EXPECT_EQ(strict.result.code, 5) << strict.result.out;
  EXPECT_EQ(strict.report["verdict"], "ok");
  const nlohmann::json& fit = strict.report["pooled"]["fit"];
  EXPECT_EQ(fit["verdict"], "misfit");
  EXPECT_GT(fit["sigma_scale"].get<double>(), 1.0);
  EXPECT_THAT(fit["reasons"][0].get<std::string>(), HasSubstr("the runs do not share their scale factors and angles"));
  EXPECT_THAT(strict.result.out,
              HasSubstr("simucal calibrate: verdict misfit (--strict): pooled refit: the runs do not share"));
  EXPECT_EQ(Calibrate(dir, "--pooled").result.code, 0);
}

}  // namespace
}  // namespace simucal
