// simucal report on the bundled dataset: the report is produced, every
// figure is a real PNG embedded in the one HTML file, and the HTML tables
// hold the values of REPORT.json. matplotlib is required (scripts/setup
// installs it): without it these tests fail, they do not skip.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <regex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "src/model/params.h"
#include "src/model/units.h"
#include "tests/cli_helpers.h"

namespace simucal {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing_cli::Result;
using testing_cli::RunSimucal;

fs::path TempDir(const std::string& name) { return testing_cli::TempPath("simucal_report_test", name); }

std::string ReadAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

std::string Base64(const std::string& bytes) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) | (static_cast<unsigned char>(bytes[i + 1]) << 8) |
                       static_cast<unsigned char>(bytes[i + 2]);
    out += {k[v >> 18], k[(v >> 12) & 63], k[(v >> 6) & 63], k[v & 63]};
  }
  if (i + 1 == bytes.size()) {
    const unsigned v = static_cast<unsigned char>(bytes[i]) << 16;
    out += {k[v >> 18], k[(v >> 12) & 63], '=', '='};
  } else if (i + 2 == bytes.size()) {
    const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) | (static_cast<unsigned char>(bytes[i + 1]) << 8);
    out += {k[v >> 18], k[(v >> 12) & 63], k[(v >> 6) & 63], '='};
  }
  return out;
}

// A PNG: its signature, an IHDR of a real picture and enough bytes to
// hold more than a blank canvas.
void ExpectRealPng(const fs::path& p) {
  ASSERT_TRUE(fs::exists(p)) << p;
  const std::string b = ReadAll(p);
  ASSERT_GT(b.size(), 20000u) << p << " is too small to hold a figure";
  EXPECT_EQ(b.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8)) << p;
  EXPECT_EQ(b.substr(12, 4), "IHDR") << p;
  auto be32 = [&](size_t at) {
    return (static_cast<unsigned>(static_cast<unsigned char>(b[at])) << 24) |
           (static_cast<unsigned>(static_cast<unsigned char>(b[at + 1])) << 16) |
           (static_cast<unsigned>(static_cast<unsigned char>(b[at + 2])) << 8) | static_cast<unsigned char>(b[at + 3]);
  };
  EXPECT_GT(be32(16), 400u) << p << " width";
  EXPECT_GT(be32(20), 300u) << p << " height";
  EXPECT_EQ(b.substr(b.size() - 8, 4), "IEND") << p;
}

// The table cells of the HTML: (run, param, key) -> number shown.
std::map<std::string, double> Cells(const std::string& html) {
  std::map<std::string, double> out;
  const std::regex cell(R"re(<td( data-run="([^"]*)")? data-param="([^"]*)" data-key="([^"]*)">([^<]*)</td>)re");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), cell); it != std::sregex_iterator(); ++it) {
    const std::string text = (*it)[5];
    if (text == "n/a" || text == "null" || text.empty()) continue;
    out[std::string((*it)[2]) + "|" + std::string((*it)[3]) + "|" + std::string((*it)[4])] = std::stod(text);
  }
  return out;
}

// A small study and consistency CSV for the study figures (seconds).
struct StudyFiles {
  fs::path study, consistency;
};
const StudyFiles& Studies() {
  static const StudyFiles files = [] {
    StudyFiles f{TempDir("study.csv"), TempDir("consistency.csv")};
    Result r = RunSimucal("study --trials 6 --roughnesses_deg 0.5,1,2 --csv " + f.study.string());
    EXPECT_EQ(r.code, 0) << r.out;
    r = RunSimucal("consistency --trials 40 --static_s 10 --turn_s 5 --move_s 2 --rate_hz 50 --csv " +
                   f.consistency.string());
    EXPECT_EQ(r.code, 0) << r.out;
    return f;
  }();
  return files;
}

const fs::path& BundledReport() {
  static const fs::path dir = [] {
    const fs::path d = TempDir("nav_report");
    const Result r = RunSimucal("report --campaign " + std::string(SIMUCAL_SOURCE_DIR) + "/datasets/nav_1p5deg --out " +
                                d.string() + " --study_csv " + Studies().study.string() + " --consistency_csv " +
                                Studies().consistency.string());
    EXPECT_EQ(r.code, 0) << r.out;
    EXPECT_THAT(r.out, HasSubstr("report.html"));
    return d;
  }();
  return dir;
}

const std::vector<std::string> kFigures = {"residuals.png",       "run_to_run.png",       "convergence.png",
                                           "correlation_run01.png", "correlation_run02.png", "correlation_run03.png",
                                           "study_roughness.png", "normalized_errors.png"};

// One report of the bundled dataset (with small study CSVs) serves the
// three checks below, so the test makes it once (about 10 s).
void ExpectFiguresEmbeddedInOneSelfContainedHtml(const fs::path& dir);
void ExpectTablesHoldTheValuesOfReportJson(const fs::path& dir);
void ExpectReportJsonExtensionsConsistent(const fs::path& dir);

TEST(ReportTest, BundledDatasetFiguresTablesAndReportJsonExtensions) {
  const fs::path dir = BundledReport();
  {
    SCOPED_TRACE("every figure is a real PNG embedded in one self-contained HTML");
    ExpectFiguresEmbeddedInOneSelfContainedHtml(dir);
  }
  {
    SCOPED_TRACE("the HTML tables hold the values of REPORT.json");
    ExpectTablesHoldTheValuesOfReportJson(dir);
  }
  {
    SCOPED_TRACE("the REPORT.json extensions are consistent");
    ExpectReportJsonExtensionsConsistent(dir);
  }
}

void ExpectFiguresEmbeddedInOneSelfContainedHtml(const fs::path& dir) {
  ASSERT_TRUE(fs::exists(dir / "report.html"));
  const std::string html = ReadAll(dir / "report.html");
  for (const std::string& f : kFigures) {
    ExpectRealPng(dir / "figures" / f);
    EXPECT_THAT(html, HasSubstr("data-figure='" + f + "' src='data:image/png;base64," +
                                Base64(ReadAll(dir / "figures" / f)) + "'"))
        << f << " is not embedded";
  }
  // Self-contained: nothing is fetched from elsewhere.
  EXPECT_EQ(html.find("src='http"), std::string::npos);
  EXPECT_EQ(html.find("href="), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  // The folder holds what the figures come from, and no leftovers.
  for (const char* f : {"REPORT.json", "units.csv", "convergence.csv", "study.csv", "consistency.csv"}) {
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  }
  for (const auto& e : fs::directory_iterator(dir.parent_path())) {
    EXPECT_EQ(e.path().string().find(".partial."), std::string::npos) << e.path();
  }
}

void ExpectTablesHoldTheValuesOfReportJson(const fs::path& dir) {
  const std::map<std::string, double> cells = Cells(ReadAll(dir / "report.html"));
  const nlohmann::json report = nlohmann::json::parse(ReadAll(dir / "REPORT.json"));
  ASSERT_EQ(report["runs"].size(), 3u);
  int checked = 0;
  // Shown with 4 decimals in natural units: equal within half the last digit.
  auto expect_shown = [&](const std::string& key, double si, double per_si) {
    auto it = cells.find(key);
    ASSERT_NE(it, cells.end()) << key << " missing from the HTML tables";
    EXPECT_NEAR(it->second, si * per_si, 0.5e-4 + 1e-12 * std::abs(si * per_si)) << key;
    ++checked;
  };
  for (const auto& run : report["runs"]) {
    const std::string name = run["name"];
    ASSERT_EQ(run["closed_form"].size(), 2u) << name;
    for (int i = 0; i < kNumParams; ++i) {
      const ParamInfo& info = ParamTable()[i];
      const double u = NaturalUnitOf(info).per_si;
      const auto& p = run["parameters"][info.name];
      expect_shown(name + "|" + info.name + "|value", p["value"], u);
      expect_shown(name + "|" + info.name + "|sigma", p["sigma"], u);
      expect_shown(name + "|" + info.name + "|joint", p["value"], u);
      expect_shown(name + "|" + info.name + "|joint_sigma", p["sigma"], u);
      for (const auto& cf : run["closed_form"]) {
        const double v = cf["composed"].back()["parameters"][info.name]["value"];
        expect_shown(name + "|" + info.name + "|" + std::string(cf["method"]), v, u);
      }
    }
  }
  for (int i = 0; i < kNumParams; ++i) {
    const ParamInfo& info = ParamTable()[i];
    const double u = NaturalUnitOf(info).per_si;
    expect_shown(std::string("|") + info.name + "|mean", report["run_to_run"][info.name]["mean"], u);
    expect_shown(std::string("|") + info.name + "|std", report["run_to_run"][info.name]["std"], u);
  }
  EXPECT_EQ(checked, 3 * 21 * 6 + 2 * 21);
}

void ExpectReportJsonExtensionsConsistent(const fs::path& dir) {
  const nlohmann::json report = nlohmann::json::parse(ReadAll(dir / "REPORT.json"));
  for (const auto& run : report["runs"]) {
    // Correlation: unit diagonal, symmetric, within [-1, 1].
    const auto& m = run["correlation"]["matrix"];
    ASSERT_EQ(m.size(), 21u);
    for (int i = 0; i < 21; ++i) {
      EXPECT_NEAR(m[i][i].get<double>(), 1.0, 1e-9);
      for (int k = 0; k < 21; ++k) {
        EXPECT_NEAR(m[i][k].get<double>(), m[k][i].get<double>(), 1e-12);
        EXPECT_LE(std::abs(m[i][k].get<double>()), 1.0 + 1e-9);
      }
    }
    // Residuals: every static twice (acc, gyro) and every turn once; their
    // squares add up to the chi-square less the attitude priors' share.
    double chi2 = 0.0;
    int statics = 0, turns = 0;
    for (const auto& r : run["residuals"]) {
      for (double w : r["whitened"]) chi2 += w * w;
      statics += r["type"] != "turn";
      turns += r["type"] == "turn";
    }
    EXPECT_EQ(statics, 2 * 21);
    EXPECT_EQ(turns, 9);
    EXPECT_LE(chi2, run["fit"]["chi_square"].get<double>() * (1 + 1e-9));
    EXPECT_GT(run["fit"]["arw_rad_sqrt_s"].get<double>(), 0.0);
    EXPECT_NEAR(run["sample_rate_hz"].get<double>(), 50.0, 1e-6);  // datasets/README.md
    // The bundled dataset fits its model: converged, ok, sigmas unscaled,
    // no diagnosis finding.
    EXPECT_EQ(run["fit"]["verdict"], "ok");
    EXPECT_EQ(run["fit"]["sigma_scale"], 1.0);
    EXPECT_EQ(run["fit"]["termination"], "CONVERGENCE");
    EXPECT_GT(run["fit"]["iterations"].get<int>(), 0);
    EXPECT_THAT(run["fit"]["solver_report"].get<std::string>(), HasSubstr("Termination: CONVERGENCE"));
    for (const auto& reason : run["fit"]["reasons"]) {
      EXPECT_EQ(reason.get<std::string>().find("diagnosis"), std::string::npos) << reason;
    }
  }
  EXPECT_EQ(report["verdict"], "ok");
  EXPECT_THAT(ReadAll(dir / "report.html"), HasSubstr("<div class='banner ok'><span data-key='verdict'>verdict: ok</span>"));
}

// Case 8 of issue 13: one misfit rule. A campaign whose imu.noise states a
// third of the simulated noise (residuals about 3 times the stated noise):
// misfit in the console (calibrate.txt), REPORT.json and report.html alike,
// the sigmas scaled by the same factor in all three; exit 0, 5 with --strict.
TEST(ReportTest, OneVerdictRuleConsoleReportJsonAndHtmlAgree) {
  const fs::path campaign = TempDir("misfit_campaign");
  Result r = RunSimucal("simulate --out " + campaign.string() +
                        " --runs 1 --seed 31 --rate_hz 20 --static_s 10 --turn_s 5 --move_s 2");
  ASSERT_EQ(r.code, 0) << r.out;
  {
    std::ifstream in(campaign / "campaign.yaml");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    in.close();
    for (const auto& [from, to] : {std::pair<std::string, std::string>{"arw_deg_sqrt_h: 0.005", "arw_deg_sqrt_h: 0.00166667"},
                                   {"vrw_mps_sqrt_h: 0.01", "vrw_mps_sqrt_h: 0.00333333"}}) {
      const size_t at = text.find(from);
      ASSERT_NE(at, std::string::npos) << from;
      text.replace(at, from.size(), to);
    }
    std::ofstream(campaign / "campaign.yaml") << text;
  }
  const fs::path out = TempDir("misfit_report");
  r = RunSimucal("report --campaign " + campaign.string() + " --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.out;  // misfit without --strict
  const nlohmann::json report = nlohmann::json::parse(ReadAll(out / "REPORT.json"));
  const auto& fit = report["runs"][0]["fit"];
  EXPECT_EQ(report["verdict"], "misfit");
  ASSERT_EQ(fit["verdict"], "misfit");
  const double scale = fit["sigma_scale"];
  EXPECT_NEAR(scale, std::sqrt(fit["chi_square"].get<double>() / fit["degrees_of_freedom"].get<double>()), 1e-12);
  EXPECT_GT(scale, 2.0);  // about 3: the static residuals are 3 times the stated noise
  EXPECT_LT(scale, 10.0);

  char scaled[32];
  std::snprintf(scaled, sizeof(scaled), "%.2f", scale);
  const std::string console = ReadAll(out / "calibrate.txt");
  EXPECT_THAT(console, HasSubstr("verdict: misfit (run01 misfit)\n"));
  EXPECT_THAT(console, HasSubstr("\nverdict: misfit (sigmas scaled by " + std::string(scaled) + ")\n"));
  const std::string html = ReadAll(out / "report.html");
  EXPECT_THAT(html, HasSubstr("<div class='banner misfit'><span data-key='verdict'>verdict: misfit</span>"));
  EXPECT_THAT(html, HasSubstr("<span data-run='run01' data-key='verdict'>misfit</span>"));
  EXPECT_THAT(html, HasSubstr("<span data-run='run01' data-key='sigma_scale'>" + std::string(scaled) + "</span>"));
  // The sigmas shown: REPORT.json's (already scaled) in the HTML and on the console.
  const std::map<std::string, double> cells = Cells(html);
  const std::regex row(R"re(\nacc_bias_x\s+ug\s+(\S+) \+-\s+(\S+))re");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(console, m, row)) << console;
  const double sigma_ug = report["runs"][0]["parameters"]["acc_bias_x"]["sigma"].get<double>() *
                          NaturalUnitOf(ParamTable()[0]).per_si;
  EXPECT_NEAR(std::stod(m[2]), sigma_ug, 0.5e-4);
  EXPECT_NEAR(cells.at("run01|acc_bias_x|sigma"), sigma_ug, 0.5e-4);

  const fs::path strict = TempDir("misfit_strict");
  r = RunSimucal("report --strict --campaign " + campaign.string() + " --out " + strict.string());
  EXPECT_EQ(r.code, 5) << r.out;
  EXPECT_THAT(r.out, HasSubstr("simucal report: verdict misfit (--strict): run01: misfit: chi-square"));
  EXPECT_TRUE(fs::exists(strict / "report.html"));  // written, and it says why
  r = RunSimucal("calibrate --strict --campaign " + campaign.string() + " --out " + (strict / "c.json").string());
  EXPECT_EQ(r.code, 5) << r.out;
}

TEST(ReportTest, WithoutMatplotlibItFailsClearlyAndWritesNothing) {
  // Debian's Python without its site packages: no matplotlib.
  const fs::path wrapper = TempDir("python_without_site");
  std::ofstream(wrapper) << "#!/bin/sh\nexec /usr/bin/python3 -S \"$@\"\n";
  fs::permissions(wrapper, fs::perms::owner_all);
  const fs::path out = TempDir("no_matplotlib");
  const Result r = RunSimucal("report --campaign " + std::string(SIMUCAL_SOURCE_DIR) +
                              "/datasets/nav_1p5deg --run run01 --out " + out.string() + " --python " + wrapper.string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_THAT(r.out, HasSubstr("python3-matplotlib"));
  EXPECT_THAT(r.out, HasSubstr("no report written"));
  EXPECT_FALSE(fs::exists(out));
  const Result bad = RunSimucal("report --campaign " + std::string(SIMUCAL_SOURCE_DIR) +
                                "/datasets/nav_1p5deg --out " + out.string() + " --python /nonexistent/python3");
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.out, HasSubstr("cannot run the Python '/nonexistent/python3'"));
  EXPECT_FALSE(fs::exists(out));
}

TEST(ReportTest, RefusesAFolderThatIsNotAReport) {
  const fs::path out = TempDir("occupied");
  fs::create_directories(out);
  std::ofstream(out / "notes.txt") << "mine\n";
  const Result r = RunSimucal("report --campaign " + std::string(SIMUCAL_SOURCE_DIR) + "/datasets/nav_1p5deg --out " +
                              out.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.out, HasSubstr("not a simucal report"));
  EXPECT_TRUE(fs::exists(out / "notes.txt"));
}

}  // namespace
}  // namespace simucal
