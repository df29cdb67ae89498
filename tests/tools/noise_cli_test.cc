// simucal noise and simulate-static from the command line, as a user runs
// them: a simulated static campaign analysed (NOISE.json's layout, the
// simulated white noise recovered, the log given alone the same), bad logs
// refused with the time and no NOISE.json, the plot, and the uses: the
// Kalibr export of the bundled dataset without .nan, plan evaluate with
// the unit's noise from NOISE.json.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "tests/cli_helpers.h"

namespace simucal {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing_cli::Result;
using testing_cli::RunSimucal;

fs::path TempDir(const std::string& name) { return testing_cli::TempPath("simucal_noise_cli_test", name); }

const std::string kNav = std::string(SIMUCAL_SOURCE_DIR) + "/datasets/nav_1p5deg";

std::string ReadText(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// 20 min at 100 Hz, rate output: white noise 0.005 deg/sqrt(h) and
// 0.01 m/s/sqrt(h) (the nav preset), a gyro bias instability of 0.1 deg/h
// (its floor, 0.066 deg/h, meets the white noise at 20 s).
const fs::path& StaticCampaign() {
  static const fs::path dir = [] {
    const fs::path d = TempDir("static");
    const Result r = RunSimucal("simulate-static --out " + d.string() +
                                " --duration_s 1200 --rate_hz 100 --output rate --seed 7 "
                                "--gyro_bias_instability_deg_h 0.1");
    EXPECT_EQ(r.code, 0) << r.out;
    return d;
  }();
  return dir;
}

TEST(NoiseCliTest, SimulatedStaticCampaign) {
  const fs::path& d = StaticCampaign();
  EXPECT_TRUE(fs::exists(d / "campaign.yaml"));
  EXPECT_TRUE(fs::exists(d / "noise_truth.json"));
  EXPECT_TRUE(fs::exists(d / "run01" / "imu.csv"));
  const fs::path out = TempDir("NOISE.json");
  const Result r = RunSimucal("noise --campaign " + d.string() + " --run run01 --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_THAT(r.out, HasSubstr("white (deg/sqrt(h))"));
  EXPECT_THAT(r.out, HasSubstr("Kalibr (largest axis, SI)"));
  const nlohmann::json j = nlohmann::json::parse(ReadText(out));
  EXPECT_EQ(j["source"]["intervals"], 120000);
  for (const char* c : {"gx", "gy", "gz", "ax", "ay", "az"}) {
    const auto& ch = j["channels"][c];
    ASSERT_TRUE(ch.is_object()) << c;
    const size_t n = ch["tau_s"].size();
    EXPECT_GT(n, 30u);
    for (const char* key : {"adev", "adev_low", "adev_high"}) EXPECT_EQ(ch[key].size(), n) << c << key;
    for (const char* term : {"white", "bias_instability", "random_walk", "quantization", "ramp"}) {
      EXPECT_TRUE(ch["fit"][term].contains("value")) << c << term;
      EXPECT_TRUE(ch["fit"][term].contains("sigma")) << c << term;
    }
    // The simulated white noise, SI (rad/s/sqrt(Hz) = 0.005 / 60 deg/sqrt(s)).
    const bool gyro = c[0] == 'g';
    const double truth = gyro ? 0.005 / 60.0 * M_PI / 180.0 : 0.01 / 60.0;
    const auto& white = ch["fit"]["white"];
    ASSERT_TRUE(white["value"].is_number()) << c;
    EXPECT_NEAR(white["value"].get<double>(), truth, 3.0 * white["sigma"].get<double>()) << c;
    EXPECT_TRUE(ch["fit"]["random_walk"]["value"].is_null()) << "20 min resolve no random walk";
    EXPECT_TRUE(ch["fit"]["random_walk"]["note"].is_string());
  }
  // The log given alone, its kind read from the header: the same numbers.
  const fs::path alone = TempDir("alone.json");
  const Result a = RunSimucal("noise --imu " + (d / "run01" / "imu.csv").string() + " --out " + alone.string());
  ASSERT_EQ(a.code, 0) << a.out;
  const nlohmann::json k = nlohmann::json::parse(ReadText(alone));
  EXPECT_EQ(k["channels"]["gx"]["adev"], j["channels"]["gx"]["adev"]);
}

TEST(NoiseCliTest, Plot) {
  const fs::path png = TempDir("allan.png");
  const Result r = RunSimucal("noise --campaign " + StaticCampaign().string() + " --to_s 300 --plot " + png.string());
  ASSERT_EQ(r.code, 0) << r.out;
  ASSERT_TRUE(fs::exists(png));
  EXPECT_GT(fs::file_size(png), 20000u);
  EXPECT_EQ(ReadText(png).substr(1, 3), "PNG");
}

// A log with motion (a calibration campaign's run), one too short for the
// averaging time asked, one with a gap: exit 2, the time, no NOISE.json.
TEST(NoiseCliTest, BadLogsLeaveNoNoiseJson) {
  const fs::path out = TempDir("bad.json");
  Result r = RunSimucal("noise --campaign " + kNav + " --run run01 --out " + out.string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_THAT(r.out, HasSubstr("not static at t = 61.000 .. 62.000 s"));
  EXPECT_THAT(r.out, HasSubstr("give a static stretch with --from_s/--to_s (static from t = 0.000 to 61.000 s)"));
  EXPECT_FALSE(fs::exists(out));

  r = RunSimucal("noise --campaign " + StaticCampaign().string() + " --max_tau_s 200 --out " + out.string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_THAT(r.out, HasSubstr("too short for an averaging time of 200 s: the log is 1200 s"));
  EXPECT_FALSE(fs::exists(out));

  // Lines 50002 .. 50006 dropped: 50 ms missing after t = 499.99 s; the
  // sample after the gap is then on line 50002.
  const fs::path gap = TempDir("gap/imu.csv");
  fs::create_directories(gap.parent_path());
  {
    std::ifstream in(StaticCampaign() / "run01" / "imu.csv");
    std::ofstream o(gap);
    std::string line;
    for (int n = 1; std::getline(in, line); ++n) {
      if (n < 50002 || n > 50006) o << line << "\n";
    }
  }
  r = RunSimucal("noise --imu " + gap.string() + " --out " + out.string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_THAT(r.out, HasSubstr(gap.string() + ":50002: a gap: the interval (499.990000, 500.050000] s"));
  EXPECT_FALSE(fs::exists(out));
  EXPECT_EQ(RunSimucal("noise --imu " + gap.string() + " --to_s 499.99 --out " + out.string()).code, 0);
  EXPECT_TRUE(fs::exists(out));
}

// The first static of the bundled dataset: NOISE.json fills every noise key
// of the Kalibr export (the random walks by their upper bounds, said so).
TEST(NoiseCliTest, KalibrExportWithNoiseJsonHasNoNan) {
  const fs::path noise = TempDir("nav_noise.json"), report = TempDir("nav_report.json"), yaml = TempDir("imu.yaml");
  Result r = RunSimucal("noise --campaign " + kNav + " --run run01 --from_s 0.5 --to_s 60.5 --out " +
                        noise.string());
  ASSERT_EQ(r.code, 0) << r.out;
  r = RunSimucal("calibrate --quiet --campaign " + kNav + " --run run01 --out " + report.string());
  ASSERT_EQ(r.code, 0) << r.out;
  r = RunSimucal("export --calibration " + report.string() + " --format kalibr --noise_json " + noise.string() +
                 " --out " + yaml.string());
  ASSERT_EQ(r.code, 0) << r.out;
  const std::string text = ReadText(yaml);
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    const std::string value = line.substr(0, line.find('#'));  // comments mention .nan
    EXPECT_EQ(value.find(".nan"), std::string::npos) << line;
  }
  EXPECT_THAT(text, HasSubstr("gyroscope_random_walk (its upper bound: not resolved by the log)"));
  EXPECT_THAT(r.out, ::testing::Not(HasSubstr("warning")));
}

// plan evaluate with a unit.yaml without noise and --noise_json: the noise
// comes from NOISE.json, the mapping printed.
TEST(NoiseCliTest, PlanEvaluateTakesNoiseJson) {
  const fs::path unit = TempDir("unit.yaml");
  {
    std::ofstream o(unit);
    o << "expected:\n  acc_bias_mps2: 1.0e-3\n  acc_scale: 3.0e-4\n  acc_misalign_rad: 1.5e-4\n"
         "  gyro_bias_radps: 1.5e-6\n  gyro_scale: 1.0e-4\n  gyro_misalign_rad: 7.0e-5\n";
  }
  Result r = RunSimucal("plan evaluate --unit " + unit.string() + " --cf_trials 2");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_THAT(r.out, HasSubstr("noise"));
  const fs::path noise = TempDir("static_noise.json");
  r = RunSimucal("noise --campaign " + StaticCampaign().string() + " --out " + noise.string());
  ASSERT_EQ(r.code, 0) << r.out;
  r = RunSimucal("plan evaluate --unit " + unit.string() + " --noise_json " + noise.string() + " --cf_trials 2");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_THAT(r.out, HasSubstr("noise from " + noise.string() + " (largest axis): arw_deg_sqrt_h 0.00"));
  EXPECT_THAT(r.out, HasSubstr("bias instability from the flicker floor B: Gauss-Markov 1-sigma 1.076 B"));
  EXPECT_THAT(r.out, HasSubstr("gyro_bias_x"));
}

// A campaign of run01 of the bundled dataset whose campaign.yaml has
// `noise_yaml` in place of its imu.noise block (the rest as bundled).
fs::path CampaignWithNoise(const std::string& name, const std::string& noise_yaml) {
  const fs::path d = TempDir(name);
  fs::create_directories(d / "run01");
  fs::copy_file(kNav + "/plan.yaml", d / "plan.yaml");
  fs::copy_file(kNav + "/run01/imu.csv.gz", d / "run01" / "imu.csv.gz");
  fs::copy_file(kNav + "/run01/segments.csv", d / "run01" / "segments.csv");
  std::ofstream o(d / "campaign.yaml");
  o << "site:\n  latitude_deg: 56.84\n  height_m: 270\n  gravity_mps2: 9.815787887767936\n"
       "imu:\n  output: increment\n  turntable_accuracy_deg: 1.5\n"
    << noise_yaml << "runs: [run01]\n";
  return d;
}

// campaign.yaml imu.noise_json: calibrate whitens with NOISE.json's white
// noise (largest gyro axis: the same number, only unit conversions between)
// and says so; report draws its Allan deviation; two sources of the noise,
// or a missing file, are refused naming campaign.yaml.
TEST(NoiseCliTest, CalibrateAndReportTakeNoiseJsonFromTheCampaign) {
  const fs::path noise = TempDir("campaign_noise.json");
  Result r = RunSimucal("noise --campaign " + StaticCampaign().string() + " --out " + noise.string());
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json nj = nlohmann::json::parse(ReadText(noise));
  double largest_n = 0.0;
  for (const char* c : {"gx", "gy", "gz"}) largest_n = std::max(largest_n, nj["channels"][c]["fit"]["white"]["value"].get<double>());

  const fs::path d = CampaignWithNoise("with_noise_json", "  noise_json: " + noise.string() + "\n");
  const fs::path report = TempDir("noise_json_report.json");
  r = RunSimucal("calibrate --quiet --campaign " + d.string() + " --out " + report.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_THAT(r.out, HasSubstr("noise from " + noise.string() + " (largest axis)"));
  EXPECT_THAT(r.out, HasSubstr("bias instability from the flicker floor B"));
  const nlohmann::json rj = nlohmann::json::parse(ReadText(report));
  const auto& fit = rj["runs"][0]["fit"];
  EXPECT_THAT(fit["noise"].get<std::string>(), HasSubstr("NOISE.json " + noise.string()));
  EXPECT_NEAR(fit["arw_rad_sqrt_s"].get<double>() / largest_n, 1.0, 1e-12);

  const fs::path folder = TempDir("noise_json_report_folder");
  r = RunSimucal("report --campaign " + d.string() + " --out " + folder.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(fs::exists(folder / "noise.json"));
  EXPECT_TRUE(fs::exists(folder / "figures" / "allan_deviation.png"));
  EXPECT_THAT(ReadText(folder / "report.html"), HasSubstr("<h2>Noise</h2>"));

  const fs::path both = CampaignWithNoise(
      "both_noises", "  noise:\n    arw_deg_sqrt_h: 0.005\n    vrw_mps_sqrt_h: 0.01\n  noise_json: " + noise.string() + "\n");
  r = RunSimucal("calibrate --quiet --campaign " + both.string() + " --out " + report.string() + ".both");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_THAT(r.out, HasSubstr("campaign.yaml:11: imu.noise_json and imu.noise both give the white noise: keep one"));
  EXPECT_FALSE(fs::exists(report.string() + ".both"));

  const fs::path missing = CampaignWithNoise("missing_noise", "  noise_json: NOISE.json\n");
  r = RunSimucal("calibrate --quiet --campaign " + missing.string() + " --out " + report.string() + ".missing");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_THAT(r.out, HasSubstr("imu.noise_json: " + (missing / "NOISE.json").string() + " does not exist"));
  EXPECT_FALSE(fs::exists(report.string() + ".missing"));
}

}  // namespace
}  // namespace simucal
