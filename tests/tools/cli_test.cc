// The simucal command line as a user runs it.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "src/data/io/campaign_io.h"
#include "src/data/measurements.h"
#include "src/report/report.h"
#include "src/model/sensor_model.h"
#include "src/model/units.h"
#include "tests/cli_helpers.h"

namespace simucal {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing_cli::Result;
using testing_cli::RunShell;
using testing_cli::RunSimucal;

fs::path TempDir(const std::string& name) { return testing_cli::TempPath("simucal_cli_test", name); }

TEST(CliTest, HelpListsCommandsAndEveryFlagWithUnits) {
  const Result top = RunSimucal("--help");
  EXPECT_EQ(top.code, 0);
  EXPECT_THAT(top.out, HasSubstr("simulate"));
  const Result sim = RunSimucal("simulate --help");
  EXPECT_EQ(sim.code, 0);
  for (const char* flag : {"--out", "--runs", "--seed", "--preset", "--roughness_deg", "--rate_hz",
                           "--output", "--static_s", "--turn_s", "--move_s", "--gzip"}) {
    EXPECT_THAT(sim.out, HasSubstr(flag)) << flag;
  }
  EXPECT_THAT(sim.out, HasSubstr("deg/sqrt(h)"));
  EXPECT_THAT(sim.out, HasSubstr("Hz"));
  // Only the command's own flags, not glog's.
  EXPECT_THAT(sim.out, ::testing::Not(HasSubstr("--logtostderr")));
}

// A flag as a command's --help lists it: "  --name (type, default value)".
struct HelpFlag {
  std::string name, type, default_value, description;
};

std::vector<HelpFlag> HelpFlags(const std::string& help) {
  std::vector<HelpFlag> flags;
  std::istringstream in(help);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("  --", 0) != 0) {
      if (!flags.empty() && line.rfind("      ", 0) == 0) flags.back().description += line.substr(6);
      continue;
    }
    const size_t open = line.find(" ("), comma = line.find(", default ");
    if (open == std::string::npos || comma == std::string::npos || line.back() != ')') continue;
    HelpFlag f;
    f.name = line.substr(4, open - 4);
    f.type = line.substr(open + 2, comma - open - 2);
    f.default_value = line.substr(comma + 10, line.size() - comma - 11);
    flags.push_back(f);
  }
  return flags;
}

// The fewest significant digits that read back as exactly v.
int ShortestDigits(double v) {
  char buf[64];
  int digits = 1;
  for (; digits < 17; ++digits) {
    std::snprintf(buf, sizeof(buf), "%.*g", digits, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return digits;
}

// The significant digits of a number's text ("0.29999999999999999": 17,
// "5e-04": 1, "300": 1).
int DigitsOf(const std::string& text) {
  std::string digits;
  for (char ch : text.substr(0, text.find_first_of("eE"))) {
    if (ch >= '0' && ch <= '9') digits += ch;
  }
  const size_t first = digits.find_first_not_of('0');
  if (first == std::string::npos) return 1;
  digits = digits.substr(first);
  return static_cast<int>(digits.find_last_not_of('0') + 1);
}

TEST(CliTest, EveryCommandsHelpListsItsOwnFlagsOnlyWithShortestDefaults) {
  struct Case {
    std::string command;
    std::vector<std::string> has, lacks;
  };
  const std::vector<Case> cases = {
      {"simulate", {"out", "runs", "seed", "preset", "plan", "rate_hz", "bias_tau_s", "gzip"},
       {"campaign", "method", "unit", "trials", "threads", "seg_window_s"}},
      {"calibrate",
       {"campaign", "out", "method", "iterations", "run", "pooled", "robust_loss", "convergence_csv", "quiet",
        "threads", "cache_dir", "series_in_direct", "seg_window_s", "seg_turn_tolerance_deg", "model",
        "model_false_alarm"},
       {"study_csv", "unit", "trials", "seed", "format", "variant", "rate_hz"}},
      {"report", {"campaign", "out", "run", "iterations", "pooled", "study_csv", "consistency_csv", "python",
                  "seg_window_s"},
       {"method", "quiet", "convergence_csv", "unit", "format", "trials"}},
      {"segment", {"campaign", "run", "out", "cache_dir", "seg_window_s"}, {"method", "iterations", "unit"}},
      {"apply", {"calibration", "run", "in", "out", "campaign", "out_units"}, {"format", "threads", "seg_window_s"}},
      {"export", {"calibration", "run", "format", "out", "rostopic", "gyro_random_walk"},
       {"campaign", "in", "threads"}},
      {"summarize", {"reports_dir", "out"}, {"campaign", "run", "threads"}},
      {"import-imutk", {"acc", "gyro", "out", "gravity_mps2", "latitude_deg", "offset_counts"},
       {"runs", "seed", "campaign", "height_m"}},
      {"import-bag", {"bag", "topic", "out", "plan", "latitude_deg", "gravity_mps2", "height_m"},
       {"acc", "gyro", "runs", "seed", "campaign"}},
      {"consistency",
       {"trials", "seed", "cf_iterations", "csv", "threads", "rate_hz", "static_s", "plan", "model",
        "gsens_radps_per_mps2"},
       {"out", "runs", "gzip", "campaign", "unit"}},
      {"model-study",
       {"trials", "seed", "present_sigmas", "model_false_alarm", "threads", "rate_hz", "gsens_radps_per_mps2"},
       {"out", "campaign", "method", "csv"}},
      {"study", {"roughnesses_deg", "methods", "trials", "seed", "csv", "threads", "preset"},
       {"out", "campaign", "rate_hz", "unit", "cf_iterations"}},
      {"plan evaluate",
       {"unit", "plan", "roughness_deg", "static_s", "turn_s", "move_s", "cf_trials", "monte_carlo", "model", "out",
        "temperatures_c", "ramp_c_per_min", "thermal_degree"},
       {"target", "variant", "campaign", "rate_hz", "trials", "csv"}},
      {"plan require",
       {"unit", "target", "plan", "turn_s", "move_s", "cf_trials", "out", "temperatures_c", "thermal_degree",
        "roughness_deg", "static_s"},
       {"monte_carlo", "variant", "unit_yaml", "ramp_c_per_min"}},
      {"plan make", {"variant", "out", "static_s", "turn_s", "move_s"}, {"unit", "target", "threads", "seed", "plan"}},
      {"noise", {"campaign", "run", "imu", "gyro_unit", "acc_unit", "from_s", "to_s", "max_tau_s", "out", "plot"},
       {"method", "iterations", "unit", "trials", "duration_s"}},
      {"simulate-static", {"out", "duration_s", "rate_hz", "seed", "gyro_bias_instability_deg_h", "flicker_tc_min_s"},
       {"campaign", "run", "method", "imu", "plan"}},
  };
  std::set<std::string> listed;
  std::map<std::string, std::string> out_description;
  for (const Case& c : cases) {
    const Result r = RunSimucal(c.command + " --help");
    ASSERT_EQ(r.code, 0) << c.command << "\n" << r.out;
    const std::vector<HelpFlag> flags = HelpFlags(r.out);
    std::set<std::string> names;
    for (const HelpFlag& f : flags) {
      EXPECT_TRUE(names.insert(f.name).second) << c.command << " lists --" << f.name << " twice";
      listed.insert(f.name);
      if (f.name == "out") out_description[c.command] = f.description;
      // gflags' own text of a double has 17 digits (0.29999999999999999).
      if (f.type == "double") {
        EXPECT_LE(DigitsOf(f.default_value), ShortestDigits(std::strtod(f.default_value.c_str(), nullptr)))
            << c.command << " --" << f.name << " default " << f.default_value;
      }
    }
    for (const std::string& f : c.has) EXPECT_TRUE(names.count(f)) << c.command << " lacks --" << f;
    for (const std::string& f : c.lacks) EXPECT_FALSE(names.count(f)) << c.command << " lists --" << f;
  }
  // --out means something else for each command; each says what.
  EXPECT_THAT(out_description["calibrate"], HasSubstr("REPORT.json"));
  EXPECT_THAT(out_description["report"], HasSubstr("report folder"));
  EXPECT_THAT(out_description["plan make"], HasSubstr("plan.yaml"));
  EXPECT_THAT(out_description["calibrate"], ::testing::Not(HasSubstr("segments.csv")));
  // export refuses a report of several runs without --run: its help says so.
  const Result exp = RunSimucal("export --help");
  EXPECT_THAT(exp.out, HasSubstr("required when it holds several runs"));
  EXPECT_THAT(exp.out, ::testing::Not(HasSubstr("every run")));
  // Every flag the tools define belongs to some command.
  const std::regex define(R"(DEFINE_[a-z0-9]+\(([a-z_0-9]+),)");
  for (const auto& entry : fs::directory_iterator(fs::path(SIMUCAL_SOURCE_DIR) / "tools")) {
    if (entry.path().extension() != ".cc") continue;
    std::ifstream in(entry.path());
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    for (std::sregex_iterator m(text.begin(), text.end(), define), end; m != end; ++m) {
      EXPECT_TRUE(listed.count((*m)[1])) << "--" << (*m)[1] << " (" << entry.path().filename().string()
                                         << ") is in no command's --help";
    }
  }
}

TEST(CliTest, PlanAloneListsItsSubcommands) {
  for (const char* args : {"plan --help", "plan"}) {
    const Result r = RunSimucal(args);
    EXPECT_EQ(r.code, std::string(args) == "plan" ? 2 : 0) << args;
    for (const char* sub : {"evaluate", "require", "make"}) EXPECT_THAT(r.out, HasSubstr(sub)) << args;
    EXPECT_THAT(r.out, ::testing::Not(HasSubstr("unknown command")));
  }
  const Result bad = RunSimucal("plan frobnicate");
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.out, HasSubstr("unknown subcommand 'frobnicate'"));
  EXPECT_THAT(bad.out, HasSubstr("evaluate"));
}

TEST(CliTest, AFlagOfAnotherCommandIsReportedAsIgnored) {
  const Result r = RunSimucal("plan make --variant paper --unit x.yaml --out " + TempDir("plan.yaml").string());
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_THAT(r.out, HasSubstr("--unit is not a flag of plan make, ignored"));
}

// Progress into a log file: plain lines, no carriage returns (those only
// on a terminal).
TEST(CliTest, ProgressInALogFileHasNoCarriageReturns) {
  const fs::path log = TempDir("progress.log");
  const std::string commands[] = {
      "consistency --trials 2 --static_s 4 --turn_s 3 --move_s 1 --pad_s 0.2 --rate_hz 20 --threads 1",
      "study --trials 2 --roughnesses_deg 1 --methods scalar --threads 1"};
  const std::string expected[] = {"2/2 campaigns (100 %)\n", "roughness 1 deg: 2/2 campaigns\n"};
  for (int i = 0; i < 2; ++i) {
    const Result r = RunShell("{ " + std::string(SIMUCAL_BINARY) + " " + commands[i] + " 2> " + log.string() + "; }");
    ASSERT_EQ(r.code, 0) << r.out;
    std::ifstream in(log);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EQ(text.find('\r'), std::string::npos) << text;
    EXPECT_THAT(text, HasSubstr(expected[i]));
  }
}

TEST(CliTest, SimulateWritesACompleteCampaignWithTruth) {
  const fs::path dir = TempDir("campaign");
  const Result r = RunSimucal("simulate --out " + dir.string() +
                              " --runs 2 --seed 4242 --static_s 4 --turn_s 4 --move_s 2 --rate_hz 50");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_THAT(r.out, HasSubstr("truth.json"));
  const Campaign c = LoadCampaign(dir.string());
  EXPECT_EQ(c.runs.size(), 2u);
  ASSERT_TRUE(c.truth.has_value());
  EXPECT_EQ(c.truth->runs.size(), 2u);
  ASSERT_TRUE(c.plan.has_value());
  EXPECT_EQ(c.plan->steps.size(), 30u);
  ASSERT_TRUE(c.runs[0].segments.has_value());
  EXPECT_EQ(c.runs[0].segments->rows.size(), 30u);
  ASSERT_TRUE(c.config.noise.has_value());
  EXPECT_EQ(c.config.noise->arw_deg_sqrt_h, 0.005);
  ASSERT_TRUE(c.config.gravity_mps2.has_value());
  EXPECT_EQ(c.config.turntable_accuracy_deg, 1.5);
  // Writing over an existing campaign is refused and leaves it as it was.
  const auto before = fs::last_write_time(dir / "campaign.yaml");
  const Result again = RunSimucal("simulate --out " + dir.string() + " --static_s 4 --turn_s 4 --move_s 2");
  EXPECT_NE(again.code, 0);
  EXPECT_THAT(again.out, HasSubstr("already holds a campaign"));
  EXPECT_EQ(fs::last_write_time(dir / "campaign.yaml"), before);
}

// Without site.gravity_mps2 the g is normal gravity, whose departure from
// the site's own g (its anomaly) the accelerometer scale factors carry
// unseen: every run's notes say so; with the g given they do not.
TEST(CliTest, NormalGravityIsNotedInEveryRun) {
  const fs::path dir = TempDir("normal_g");
  ASSERT_EQ(RunSimucal("simulate --out " + dir.string() +
                       " --runs 2 --seed 77 --static_s 4 --turn_s 4 --move_s 2 --rate_hz 20")
                .code,
            0);
  // REPORT.json's runs[].notes (ReadReportJson does not read notes back):
  // how many hold the note.
  const auto notes_of = [&](const fs::path& report) {
    std::ifstream f(report);
    const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    int n = 0;
    for (size_t at = text.find("\"g is WGS-84 normal gravity"); at != std::string::npos;
         at = text.find("\"g is WGS-84 normal gravity", at + 1)) {
      ++n;
    }
    return n;
  };
  Result r = RunSimucal("calibrate --campaign " + dir.string() + " --out " + (dir / "given.json").string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_THAT(r.out, ::testing::Not(HasSubstr("normal gravity")));
  EXPECT_EQ(notes_of(dir / "given.json"), 0);
  // The same campaign without its gravity_mps2 line.
  std::ifstream in(dir / "campaign.yaml");
  std::string yaml, line;
  while (std::getline(in, line)) {
    if (line.find("gravity_mps2") == std::string::npos) yaml += line + "\n";
  }
  in.close();
  std::ofstream(dir / "campaign.yaml") << yaml;
  r = RunSimucal("calibrate --campaign " + dir.string() + " --out " + (dir / "normal.json").string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_THAT(r.out, HasSubstr("note: g is WGS-84 normal gravity at the site (campaign.yaml gives no "
                               "site.gravity_mps2)"));
  EXPECT_EQ(notes_of(dir / "normal.json"), 2);  // one per run

  // A handheld session with its g given and no latitude: the g is checked
  // only against every site's window, so the notes say it is unchecked.
  const fs::path hand = TempDir("unchecked_g");
  ASSERT_EQ(RunSimucal("simulate --out " + hand.string() +
                       " --seed 77 --static_s 8 --turn_s 4 --move_s 2 --rate_hz 20 --preset mems --output rate")
                .code,
            0);
  fs::remove(hand / "plan.yaml");
  fs::remove(hand / "run01" / "segments.csv");
  std::ifstream hand_in(hand / "campaign.yaml");
  yaml.clear();
  while (std::getline(hand_in, line)) {
    if (line.find("latitude_deg") == std::string::npos && line.find("height_m") == std::string::npos) {
      yaml += line + "\n";
    }
  }
  hand_in.close();
  std::ofstream(hand / "campaign.yaml") << yaml;
  r = RunSimucal("calibrate --campaign " + hand.string() + " --out " + (hand / "R.json").string());
  EXPECT_NE(r.code, 2) << r.out;
  EXPECT_THAT(r.out, HasSubstr("note: g is as given (site.gravity_mps2) with no latitude to check it against"));
}

TEST(CliTest, BadArgumentsGiveAOneLineReasonAndNoOutput) {
  const fs::path dir = TempDir("bad");
  Result r = RunSimucal("simulate");
  EXPECT_NE(r.code, 0);
  EXPECT_THAT(r.out, HasSubstr("--out is required"));
  r = RunSimucal("simulate --out " + dir.string() + " --output velocity");
  EXPECT_NE(r.code, 0);
  EXPECT_THAT(r.out, HasSubstr("--output must be increment or rate"));
  r = RunSimucal("simulate --out " + dir.string() + " --preset tactical");
  EXPECT_NE(r.code, 0);
  EXPECT_THAT(r.out, HasSubstr("unknown preset 'tactical'"));
  r = RunSimucal("simulate --out " + dir.string() + " --rate_hz -5");
  EXPECT_NE(r.code, 0);
  EXPECT_THAT(r.out, HasSubstr("--rate_hz"));
  // A g no site at the default 56.84 deg, 270 m has (calibrate would refuse the campaign).
  r = RunSimucal("simulate --out " + dir.string() + " --gravity_mps2 9.81");
  EXPECT_NE(r.code, 0);
  EXPECT_THAT(r.out, HasSubstr("--gravity_mps2 9.81 m/s^2 is 579 mGal below the WGS-84 normal gravity"));
  r = RunSimucal("simulate --out " + dir.string() + " --latitude_deg 156.84");
  EXPECT_NE(r.code, 0);
  EXPECT_THAT(r.out, HasSubstr("--latitude_deg 156.84 is not a latitude (-90 .. 90)"));
  r = RunSimucal("frobnicate");
  EXPECT_NE(r.code, 0);
  EXPECT_THAT(r.out, HasSubstr("unknown command 'frobnicate'"));
  EXPECT_FALSE(fs::exists(dir));
  // --robust_loss: nan and inf acted as 0, and the closed-form methods
  // ignored it, each without a word. Refused before any file is read.
  const fs::path report = dir.string() + ".json";
  for (const std::string& bad : {"nan", "inf", "-1"}) {
    r = RunSimucal("calibrate --campaign " + dir.string() + " --robust_loss " + bad + " --out " + report.string());
    EXPECT_EQ(r.code, 2) << bad;
    EXPECT_THAT(r.out, HasSubstr("--robust_loss must be a finite number, not negative")) << bad;
  }
  r = RunSimucal("calibrate --campaign " + dir.string() + " --method sequential --robust_loss 3 --out " +
                 report.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.out, HasSubstr("the sequential method has no residuals to weigh"));
  EXPECT_FALSE(fs::exists(report));
}

// A small simulated campaign shared by the calibrate tests.
const fs::path& SmallCampaign() {
  static const fs::path dir = [] {
    const fs::path d = TempDir("small");
    const Result r = RunSimucal("simulate --out " + d.string() +
                                " --runs 2 --seed 4242 --static_s 10 --turn_s 5 --move_s 2 --rate_hz 50");
    EXPECT_EQ(r.code, 0) << r.out;
    return d;
  }();
  return dir;
}

TEST(CliTest, CalibrateJointWritesSigmasFitAndTheCrossCheck) {
  const fs::path report = TempDir("joint.json");
  const Result r =
      RunSimucal("calibrate --campaign " + SmallCampaign().string() + " --out " + report.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_THAT(r.out, HasSubstr("+- sigma"));
  EXPECT_THAT(r.out, HasSubstr("cross-check"));
  EXPECT_THAT(r.out, HasSubstr("degrees of freedom"));
  const Report rep = ReadReportJson(report.string());
  EXPECT_EQ(rep.method, "joint");
  ASSERT_EQ(rep.runs.size(), 2u);
  for (const RunReport& run : rep.runs) {
    EXPECT_TRUE(run.iterations.empty());  // the joint method has no iterations list
    ASSERT_TRUE(run.fit.has_value());
    for (const ParamEstimate& e : run.parameters) {
      EXPECT_TRUE(e.has_sigma);
      ASSERT_TRUE(e.sigma.has_value());
      EXPECT_GT(*e.sigma, 0.0);
      EXPECT_TRUE(e.observable);
    }
  }
}

// The runs of a campaign are calibrated in parallel threads; the report
// does not depend on how many (issue 6): byte-identical for 1 and 2.
TEST(CliTest, CalibrateIsByteIdenticalForOneAndTwoThreads) {
  const fs::path one = TempDir("threads1.json"), two = TempDir("threads2.json");
  for (const auto& [threads, path] : {std::make_pair(1, one), std::make_pair(2, two)}) {
    const Result r = RunSimucal("calibrate --campaign " + SmallCampaign().string() + " --threads=" +
                                std::to_string(threads) + " --pooled --out " + path.string());
    ASSERT_EQ(r.code, 0) << r.out;
  }
  auto bytes = [](const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  const std::string a = bytes(one);
  EXPECT_GT(a.size(), 1000u);
  EXPECT_EQ(a, bytes(two));
}

TEST(CliTest, CalibrateSequentialIterationsComposeToTheParameters) {
  const fs::path report = TempDir("seq.json");
  const Result r = RunSimucal("calibrate --campaign " + SmallCampaign().string() +
                              " --method sequential --iterations 3 --out " + report.string());
  ASSERT_EQ(r.code, 0) << r.out;
  const Report rep = ReadReportJson(report.string());
  for (const RunReport& run : rep.runs) {
    ASSERT_EQ(run.iterations.size(), 3u);
    // contract.md: composing the iterations in order gives parameters.
    const Params composed = Compose(Compose(run.iterations[0], run.iterations[1]), run.iterations[2]);
    const Params values = run.Values();
    for (int i = 0; i < kNumParams; ++i) {
      EXPECT_NEAR(ParamValue(composed, i), ParamValue(values, i),
                  1e-15 + 1e-12 * std::abs(ParamValue(values, i)))
          << ParamTable()[i].name;
    }
    for (const ParamEstimate& e : run.parameters) EXPECT_FALSE(e.has_sigma);
  }
}

TEST(CliTest, CalibrateBadInputNamesTheProblemAndWritesNoReport) {
  const fs::path report = TempDir("bad.json");
  Result r = RunSimucal("calibrate --out " + report.string());
  EXPECT_NE(r.code, 0);
  EXPECT_THAT(r.out, HasSubstr("--campaign is required"));
  r = RunSimucal("calibrate --campaign /nonexistent/campaign --out " + report.string());
  EXPECT_NE(r.code, 0);
  EXPECT_THAT(r.out, HasSubstr("/nonexistent/campaign"));
  r = RunSimucal("calibrate --campaign " + SmallCampaign().string() + " --method magic --out " +
                 report.string());
  EXPECT_NE(r.code, 0);
  EXPECT_THAT(r.out, HasSubstr("--method must be joint, sequential or scalar"));
  // A run the campaign lacks: the message lists the runs it has.
  r = RunSimucal("calibrate --campaign " + SmallCampaign().string() + " --run run09 --out " + report.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.out, HasSubstr("--run 'run09': "));
  EXPECT_THAT(r.out, HasSubstr("campaign.yaml lists no such run (its runs: run01, run02)"));
  r = RunSimucal("segment --campaign " + SmallCampaign().string() + " --run run09");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.out, HasSubstr("lists no such run (its runs: run01, run02)"));
  // A campaign whose second run is broken: no partial report for the first.
  const fs::path broken = TempDir("broken");
  fs::copy(SmallCampaign(), broken, fs::copy_options::recursive);
  fs::remove(broken / "run02" / "segments.csv");
  {
    std::ofstream seg(broken / "run02" / "segments.csv");
    seg << "step,t_start,t_end\nA1,0.5,10.5\nNOPE,11,12\n";
  }
  r = RunSimucal("calibrate --campaign " + broken.string() + " --out " + report.string());
  EXPECT_NE(r.code, 0);
  EXPECT_THAT(r.out, HasSubstr("segments.csv:3"));
  EXPECT_THAT(r.out, HasSubstr("NOPE"));
  EXPECT_FALSE(fs::exists(report));
}

// Replaces line `line` (1-based) of a text file; line 0 appends.
void EditLine(const fs::path& file, int line, const std::string& text) {
  std::ifstream in(file);
  std::vector<std::string> lines;
  std::string l;
  while (std::getline(in, l)) lines.push_back(l);
  in.close();
  if (line == 0) {
    lines.push_back(text);
  } else {
    lines[line - 1] = text;
  }
  std::ofstream out(file);
  for (const std::string& x : lines) out << x << "\n";
}

TEST(CliTest, EveryBadInputNamesFileLineAndProblemAndWritesNoReport) {
  // A plain-CSV copy of a small campaign per case, broken one way.
  const fs::path base = TempDir("badbase");
  ASSERT_EQ(RunSimucal("simulate --out " + base.string() +
                       " --runs 2 --seed 5 --static_s 4 --turn_s 4 --move_s 2 --rate_hz 20")
                .code,
            0);
  struct Case {
    const char* name;
    std::function<void(const fs::path&)> broken;
    std::vector<std::string> expected;  // substrings of the one-line reason
  };
  const std::vector<Case> cases = {
      {"empty file",
       [](const fs::path& d) { std::ofstream(d / "run01" / "imu.csv"); },
       {"run01/imu.csv", "empty"}},
      {"truncated line",
       [](const fs::path& d) { EditLine(d / "run01" / "imu.csv", 50, "2.450000,1e-6,2e-6"); },
       {"run01/imu.csv:50"}},
      {"misspelt column",
       [](const fs::path& d) { EditLine(d / "run01" / "imu.csv", 1, "t,dthx,dthy,dthz,dvx,dvy,dvzz"); },
       {"run01/imu.csv:1", "dvz"}},
      {"not a number",
       [](const fs::path& d) { EditLine(d / "run01" / "imu.csv", 60, "2.950000,abc,0,0,0,0,0"); },
       {"run01/imu.csv:60", "'abc' is not a number"}},
      {"NaN",
       [](const fs::path& d) { EditLine(d / "run01" / "imu.csv", 61, "3.000000,nan,0,0,0,0,0"); },
       {"run01/imu.csv:61"}},
      {"infinity",
       [](const fs::path& d) { EditLine(d / "run01" / "imu.csv", 61, "3.000000,inf,0,0,0,0,0"); },
       {"run01/imu.csv:61"}},
      {"duplicate time",
       [](const fs::path& d) { EditLine(d / "run01" / "imu.csv", 71, "3.400000,0,0,0,0,0,0"); },
       {"run01/imu.csv:71"}},  // line 70 holds t = 3.40 (line n: sample n - 2 at 20 Hz)
      {"backward time",
       [](const fs::path& d) { EditLine(d / "run01" / "imu.csv", 71, "1.000000,0,0,0,0,0,0"); },
       {"run01/imu.csv:71"}},
      {"time gap inside a turn of increments",
       [](const fs::path& d) {
         // S1R1 turns over 68 .. 72 s; lines 1400..1405 hold t = 69.90 .. 70.15 s.
         for (int k = 0; k < 6; ++k) EditLine(d / "run01" / "imu.csv", 1400 + k, "# removed");
       },
       {"run01/imu.csv:1406", "time gap", "inside rotation 'S1R1'", "lost the angle they held"}},
      {"saturated samples",
       [](const fs::path& d) {
         // Lines 40..47 are samples inside A1 (20 Hz, A1 from 0.5 to 4.5 s):
         // gyro x pinned at a value no other sample reaches.
         std::ifstream in(d / "run01" / "imu.csv");
         std::vector<std::string> lines;
         std::string l;
         while (std::getline(in, l)) lines.push_back(l);
         in.close();
         for (int n = 40; n < 48; ++n) {
           std::string& x = lines[n - 1];
           const size_t a = x.find(','), b = x.find(',', a + 1);
           x = x.substr(0, a + 1) + "0.5" + x.substr(b);
         }
         std::ofstream out(d / "run01" / "imu.csv");
         for (const std::string& x : lines) out << x << "\n";
       },
       {"run01/imu.csv", "saturated samples in step 'A1': gyro x"}},
      {"missing run folder", [](const fs::path& d) { fs::remove_all(d / "run02"); }, {"run02"}},
      {"segment of a step the plan lacks",
       [](const fs::path& d) { EditLine(d / "run02" / "segments.csv", 0, "XX9,900,901"); },
       {"run02/segments.csv", "XX9"}},
      {"unknown output kind",
       [](const fs::path& d) {
         std::ifstream in(d / "campaign.yaml");
         std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
         in.close();
         text.replace(text.find("output: increment"), 17, "output: velocity");
         std::ofstream(d / "campaign.yaml") << text;
       },
       {"campaign.yaml", "velocity"}},
  };
  for (const Case& c : cases) {
    const fs::path dir = TempDir(std::string("bad_") + std::to_string(&c - cases.data()));
    fs::copy(base, dir, fs::copy_options::recursive);
    c.broken(dir);
    const fs::path report = dir / "report.json";
    const Result r = RunSimucal("calibrate --campaign " + dir.string() + " --out " + report.string());
    EXPECT_NE(r.code, 0) << c.name;
    for (const std::string& e : c.expected) EXPECT_THAT(r.out, HasSubstr(e)) << c.name << ": " << r.out;
    EXPECT_FALSE(fs::exists(report)) << c.name;
  }
}

TEST(CliTest, ACampaignWithoutSegmentsCalibratesAsWellAsWithThem) {
  const fs::path dir = TempDir("noseg");
  ASSERT_EQ(RunSimucal("simulate --out " + dir.string() +
                       " --runs 1 --seed 9 --static_s 20 --turn_s 10 --rate_hz 50")
                .code,
            0);
  const fs::path with = dir / "with.json", without = dir / "without.json";
  ASSERT_EQ(RunSimucal("calibrate --campaign " + dir.string() + " --out " + with.string()).code, 0);
  fs::remove(dir / "run01" / "segments.csv");
  const Result r = RunSimucal("calibrate --campaign " + dir.string() + " --out " + without.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_THAT(r.out, HasSubstr("segments found in the samples"));
  const Report a = ReadReportJson(with.string()), b = ReadReportJson(without.string());
  const Campaign c = LoadCampaign(dir.string());
  const Params& truth = c.truth->runs.at("run01").params;
  for (int i = 0; i < kNumParams; ++i) {
    // Both within 4.5 sigma of the truth; the found statics are trimmed by
    // their settling, so their sigma is at most a little larger.
    const ParamEstimate& ea = a.runs[0].parameters[i];
    const ParamEstimate& eb = b.runs[0].parameters[i];
    EXPECT_LT(std::abs(ea.value - ParamValue(truth, i)) / *ea.sigma, 4.5) << ParamTable()[i].name;
    EXPECT_LT(std::abs(eb.value - ParamValue(truth, i)) / *eb.sigma, 4.5) << ParamTable()[i].name;
    EXPECT_LT(*eb.sigma, 1.3 * *ea.sigma) << ParamTable()[i].name;
  }
}

// segment finds every step of the plan within the given segments (it trims
// settling, so each found static lies inside its given one), and a refit
// through the binary cache gives the very same numbers as from the text.
TEST(CliTest, SegmentFindsThePlanAndTheCacheChangesNoNumber) {
  const fs::path dir = TempDir("segment"), cache = TempDir("segment_cache");
  ASSERT_EQ(RunSimucal("simulate --out " + dir.string() + " --runs 1 --seed 9 --static_s 20 --turn_s 10 --rate_hz 50")
                .code,
            0);
  const Result seg = RunSimucal("segment --campaign " + dir.string() + " --cache_dir " + cache.string());
  ASSERT_EQ(seg.code, 0) << seg.out;
  EXPECT_THAT(seg.out, HasSubstr("21 statics found"));
  EXPECT_THAT(seg.out, HasSubstr("9 turns matched"));
  const Segments given = ReadSegmentsCsv((dir / "run01" / "segments.csv").string());
  const Segments found = ReadSegmentsCsv((dir / "run01" / "segments.found.csv").string());
  ASSERT_EQ(found.rows.size(), given.rows.size());
  for (size_t i = 0; i < found.rows.size(); ++i) {
    EXPECT_EQ(found.rows[i].step, given.rows[i].step);
    if (found.rows[i].step[0] == 'A') {
      EXPECT_GE(found.rows[i].t_start, given.rows[i].t_start) << found.rows[i].step;
      EXPECT_LE(found.rows[i].t_end, given.rows[i].t_end) << found.rows[i].step;
    }
  }
  ASSERT_EQ(std::distance(fs::directory_iterator(cache), fs::directory_iterator()), 1);

  const fs::path plain = dir / "plain.json", cached = dir / "cached.json";
  ASSERT_EQ(RunSimucal("calibrate --campaign " + dir.string() + " --out " + plain.string()).code, 0);
  const Result r =
      RunSimucal("calibrate --campaign " + dir.string() + " --cache_dir " + cache.string() + " --out " + cached.string());
  ASSERT_EQ(r.code, 0) << r.out;
  const Report a = ReadReportJson(plain.string()), b = ReadReportJson(cached.string());
  for (int i = 0; i < kNumParams; ++i) {
    EXPECT_EQ(a.runs[0].parameters[i].value, b.runs[0].parameters[i].value) << ParamTable()[i].name;
    EXPECT_EQ(*a.runs[0].parameters[i].sigma, *b.runs[0].parameters[i].sigma) << ParamTable()[i].name;
  }
}

std::vector<std::string> SplitComma(const std::string& line) {
  std::vector<std::string> f;
  size_t start = 0;
  for (size_t k = 0; k <= line.size(); ++k) {
    if (k == line.size() || line[k] == ',') {
      f.push_back(line.substr(start, k - start));
      start = k + 1;
    }
  }
  return f;
}

// scripts/batch: every campaign its own process under GNU parallel, a
// failed campaign (bad input, or a REPORT.json whose verdict is failed)
// named with its reason and the exit status 1, the others calibrated, and
// summary.csv holding each run's values, sigmas (natural units) and
// verdict as in its REPORT.json. The Slurm array step, run as Slurm runs it
// (SLURM_ARRAY_TASK_ID), writes the same report as the batch.
TEST(CliTest, BatchOverCampaignsAndTheSlurmArrayStep) {
  const fs::path base = TempDir("batch");
  for (const char* unit : {"unit1", "unit2"}) {
    ASSERT_EQ(RunSimucal("simulate --out " + (base / "2026-01" / unit).string() +
                         " --runs 2 --seed 5 --static_s 10 --turn_s 8 --rate_hz 50")
                  .code,
              0);
  }
  fs::create_directories(base / "2026-01" / "broken");
  std::ofstream(base / "2026-01" / "broken" / "campaign.yaml") << "site: [\n";
  // A campaign whose gyro columns gx and gy were swapped by its converter:
  // calibrated, REPORT.json written, verdict failed.
  const fs::path swapped = base / "2026-01" / "swapped";
  ASSERT_EQ(RunSimucal("simulate --out " + swapped.string() +
                       " --runs 1 --seed 6 --rate_hz 20 --static_s 10 --turn_s 5 --move_s 2 --output rate")
                .code,
            0);
  const std::string imu = (swapped / "run01" / "imu.csv").string();
  ASSERT_EQ(RunShell("awk -F, 'BEGIN{OFS=\",\"} /^[#t]/{print;next} {t=$2;$2=$3;$3=t;print}' " + imu + " > " + imu +
                     ".new && mv " + imu + ".new " + imu)
                .code,
            0);
  const std::string batch = std::string(SIMUCAL_SOURCE_DIR) + "/scripts/batch";
  const std::string env = "SIMUCAL=" + std::string(SIMUCAL_BINARY) + " ";
  const fs::path out = base / "out";
  const Result r = RunShell("cd " + base.string() + " && " + env + batch +
                            " --jobs 2 out 2026-01/unit1 2026-01/unit2 2026-01/broken 2026-01/swapped");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_THAT(r.out, HasSubstr("FAILED 2026-01/broken: simucal calibrate: error: 2026-01/broken/campaign.yaml:2:"));
  EXPECT_THAT(r.out, HasSubstr("FAILED 2026-01/swapped: simucal calibrate: verdict failed: run01: diagnosis: "));
  EXPECT_THAT(r.out, HasSubstr("gyro axes x and y look swapped"));
  EXPECT_THAT(r.out, HasSubstr("2 of 4 campaigns calibrated (3 reports written)"));
  EXPECT_FALSE(fs::exists(out / "2026-01_broken" / "REPORT.json"));
  EXPECT_TRUE(fs::exists(out / "2026-01_swapped" / "REPORT.json"));  // it says why
  EXPECT_TRUE(fs::exists(out / "joblog.tsv"));

  std::ifstream in(out / "summary.csv");
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  const std::vector<std::string> header = SplitComma(line);
  ASSERT_EQ(header.size(), 6u + 2u * kNumParams + 2u);
  EXPECT_EQ(header[6], "acc_bias_x_ug");
  EXPECT_EQ(header[7], "acc_bias_x_sigma_ug");
  EXPECT_EQ(header[6 + 2 * kNumParams], "verdict");
  EXPECT_EQ(header[7 + 2 * kNumParams], "sigma_scale");
  int rows = 0;
  std::map<std::string, std::string> verdicts;
  while (std::getline(in, line)) {
    const std::vector<std::string> f = SplitComma(line);
    ASSERT_EQ(f.size(), header.size()) << line;
    const Report rep = ReadReportJson(f[0].front() == '/' ? f[0] : (base / f[0]).string());
    const RunReport* run = rep.FindRun(f[3]);
    ASSERT_NE(run, nullptr) << line;
    ASSERT_TRUE(run->verdict) << line;
    EXPECT_EQ(f[6 + 2 * kNumParams], VerdictName(run->verdict->verdict));
    verdicts[f[1] + "/" + f[3]] = f[6 + 2 * kNumParams];
    ++rows;
    if (run->verdict->verdict == Verdict::kFailed) continue;  // its sigmas are scaled by thousands
    EXPECT_NEAR(std::stod(f[4]), run->fit->chi_square, 1e-6 * run->fit->chi_square);
    for (int i = 0; i < kNumParams; ++i) {
      const double per_si = NaturalUnitOf(ParamTable()[i]).per_si;
      const ParamEstimate& e = run->parameters[i];
      // Printed with 10 and 6 significant digits.
      EXPECT_NEAR(std::stod(f[6 + 2 * i]), e.value * per_si, 1e-9 * std::abs(e.value * per_si) + 1e-12);
      EXPECT_NEAR(std::stod(f[7 + 2 * i]), *e.sigma * per_si, 1e-5 * *e.sigma * per_si);
    }
  }
  EXPECT_EQ(rows, 5);  // 2 campaigns of 2 runs and the swapped one
  EXPECT_EQ(verdicts["2026-01/unit1/run01"], "ok");
  EXPECT_EQ(verdicts["2026-01/swapped/run01"], "failed");

  // The Slurm array step: task 2 of the list is unit2.
  std::ofstream(base / "campaigns.txt") << "2026-01/unit1\n2026-01/unit2\n";
  const Result slurm = RunShell("cd " + base.string() + " && " + env + "SLURM_ARRAY_TASK_ID=2 SLURM_SUBMIT_DIR=" +
                                SIMUCAL_SOURCE_DIR + " " + SIMUCAL_SOURCE_DIR +
                                "/scripts/slurm-calibrate.sbatch campaigns.txt slurm_out");
  ASSERT_EQ(slurm.code, 0) << slurm.out;
  const Report a = ReadReportJson((out / "2026-01_unit2" / "REPORT.json").string());
  const Report b = ReadReportJson((base / "slurm_out" / "2026-01_unit2" / "REPORT.json").string());
  ASSERT_EQ(a.runs.size(), b.runs.size());
  for (size_t k = 0; k < a.runs.size(); ++k) {
    for (int i = 0; i < kNumParams; ++i) EXPECT_EQ(a.runs[k].parameters[i].value, b.runs[k].parameters[i].value);
  }
  const Result no_task = RunShell(std::string(SIMUCAL_SOURCE_DIR) + "/scripts/slurm-calibrate.sbatch campaigns.txt x");
  EXPECT_EQ(no_task.code, 2);
  EXPECT_THAT(no_task.out, HasSubstr("usage: sbatch --array=1-N"));
}

// A thermal calibration is used only over the temperatures it was made
// over (REPORT.json thermal.range_c, soaks at -40, 10, 60 degC) and 10 degC
// either side (the larger of 5 degC and 10 % of the range): beyond, apply
// --thermal and export thermal_table refuse (exit 2, no file) naming the
// temperature, the range and the first sample's line, unless
// --allow_extrapolation. Before, 120 degC on this calibration was corrected
// with the cubic's extrapolation without a word.
TEST(CliTest, ThermalCalibrationRefusesExtrapolationUnlessAllowed) {
  const fs::path dir = TempDir("thermal_range");
  ASSERT_EQ(RunSimucal("simulate --out " + dir.string() + " --preset mems --rate_hz 20 --static_s 10 --turn_s 5 "
                       "--move_s 2 --spread_bias 0 --spread_other 0 --temperatures_c -40,10,60 --output rate")
                .code,
            0);
  const fs::path report = dir / "report.json", corrected = dir / "corrected.csv", table = dir / "table.csv";
  const Result cal = RunSimucal("calibrate --campaign " + dir.string() + " --thermal_degree 1 --quiet --out " +
                                report.string());
  ASSERT_EQ(cal.code, 0) << cal.out;
  const Report back = ReadReportJson(report.string());
  ASSERT_TRUE(back.thermal && back.thermal->range_c);
  EXPECT_NEAR((*back.thermal->range_c)[0], -40.0, 0.1);
  EXPECT_NEAR((*back.thermal->range_c)[1], 60.0, 0.1);
  // run02's log (10 degC) with one sample's thermometer set to t_c, at data line 4.
  std::ifstream in(dir / "run02" / "imu.csv");
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  size_t first = 0;
  while (first < lines.size() && !(lines[first][0] >= '0' && lines[first][0] <= '9')) ++first;
  ASSERT_LT(first + 3, lines.size());
  auto with_temperature = [&](const std::string& t_c) {
    std::vector<std::string> copy = lines;
    std::string& line = copy[first + 3];
    line = line.substr(0, line.rfind(',') + 1) + t_c;
    const fs::path path = dir / ("at_" + t_c + ".csv");
    std::ofstream out(path);
    for (const std::string& l : copy) out << l << "\n";
    return path;
  };
  const std::string apply =
      "apply --calibration " + report.string() + " --thermal --out " + corrected.string() + " --in ";
  const fs::path hot = with_temperature("120");
  const Result refused = RunSimucal(apply + hot.string());
  EXPECT_EQ(refused.code, 2) << refused.out;
  EXPECT_THAT(refused.out, HasSubstr(hot.string() + ":" + std::to_string(first + 4) + ": column 'temp_c': 120 degC "
                                     "is outside the temperatures the thermal calibration of " + report.string() +
                                     " was made over, -40."));
  EXPECT_THAT(refused.out, HasSubstr(" degC (with 10 degC either side: the larger of 5 degC and 10 % of the range): "
                                     "its polynomials would be extrapolated there, where no soak tested them (1 of "
                                     "the "));
  EXPECT_THAT(refused.out, HasSubstr("or --allow_extrapolation to correct with them anyway"));
  EXPECT_FALSE(fs::exists(corrected));
  // Within the margin (69.5 degC, the range's end about 60.0): corrected.
  EXPECT_EQ(RunSimucal(apply + with_temperature("69.5").string()).code, 0);
  EXPECT_THAT(RunSimucal(apply + with_temperature("71").string()).out, HasSubstr("71 degC is outside"));
  fs::remove(corrected);
  const Result allowed = RunSimucal(apply + hot.string() + " --allow_extrapolation");
  EXPECT_EQ(allowed.code, 0) << allowed.out;
  EXPECT_TRUE(fs::exists(corrected));
  // An older report without range_c: the runs' temperatures give it.
  std::ifstream rin(report);
  std::string text((std::istreambuf_iterator<char>(rin)), std::istreambuf_iterator<char>());
  const size_t at = text.find("\"range_c\"");
  ASSERT_NE(at, std::string::npos);
  text.erase(at, text.find('\n', text.find(']', at)) - at + 1);  // "range_c": [\n lo,\n hi\n ],\n
  const fs::path older = dir / "older.json";
  std::ofstream(older) << text;
  EXPECT_THAT(RunSimucal("apply --calibration " + older.string() + " --thermal --out " + corrected.string() +
                         " --in " + hot.string()).out,
              HasSubstr("column 'temp_c': 120 degC is outside the temperatures the thermal calibration of " +
                        older.string() + " was made over, -40."));

  const std::string exp = "export --calibration " + report.string() + " --format thermal_table --out " +
                          table.string() + " --temperatures_c 10,120";
  const Result no_table = RunSimucal(exp);
  EXPECT_EQ(no_table.code, 2) << no_table.out;
  EXPECT_THAT(no_table.out, HasSubstr("--temperatures_c: 120 degC is outside the temperatures the thermal "
                                      "calibration of " + report.string()));
  EXPECT_FALSE(fs::exists(table));
  EXPECT_EQ(RunSimucal(exp + " --allow_extrapolation").code, 0);
  EXPECT_TRUE(fs::exists(table));
}

TEST(CliTest, ApplyRoundTripCorrectedStaticsMeasureGravityAndEarthRate) {
  const fs::path dir = TempDir("apply");
  ASSERT_EQ(RunSimucal("simulate --out " + dir.string() + " --seed 17 --static_s 20 --turn_s 10 --rate_hz 50").code, 0);
  const fs::path report = dir / "report.json", corrected = dir / "corrected.csv";
  ASSERT_EQ(RunSimucal("calibrate --campaign " + dir.string() + " --out " + report.string()).code, 0);
  const Result r = RunSimucal("apply --calibration " + report.string() + " --in " + (dir / "run01" / "imu.csv").string() +
                              " --out " + corrected.string());
  ASSERT_EQ(r.code, 0) << r.out;
  const Campaign c = LoadCampaign(dir.string());
  const ImuLog fixed = ReadImuCsv(corrected.string(), OutputKind::kIncrement);
  const RunMeasurements m = ExtractMeasurements(fixed, *c.runs[0].segments, *c.plan, corrected.string());
  const double vrw = c.config.noise->vrw_mps_sqrt_s(), arw = c.config.noise->arw_rad_sqrt_s();
  for (const StaticMeasurement& s : m.statics) {
    const Mat3<double>& l = c.truth->runs.at("run01").attitudes.at(s.id);
    const Vec3<double> f = l.transpose() * c.site.SpecificForce();
    const Vec3<double> w = l.transpose() * c.site.EarthRate();
    // The corrected mean is the true vector within the noise of the mean and
    // the calibration's own error, which is of the same order (its biases
    // come from means like this one, averaged over several statics): the
    // two together stay within 5 sigma of one mean.
    for (int j = 0; j < 3; ++j) {
      EXPECT_NEAR(s.acc_mps2[j], f[j], 5.0 * vrw / std::sqrt(s.duration_s)) << s.id;
      EXPECT_NEAR(s.gyro_radps[j], w[j], 5.0 * arw / std::sqrt(s.duration_s)) << s.id;
    }
  }
  // Never over the input.
  const Result same = RunSimucal("apply --calibration " + report.string() + " --in " + corrected.string() +
                                 " --out " + corrected.string());
  EXPECT_NE(same.code, 0);
  EXPECT_THAT(same.out, HasSubstr("inputs are never modified"));

  // A run whose verdict is failed is neither applied nor exported (exit 2,
  // no file) unless --allow_failed; the same report with its verdicts set
  // to failed stands for one.
  std::ifstream in(report);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  in.close();
  const std::string ok = "\"verdict\": \"ok\"";
  ASSERT_NE(text.find(ok), std::string::npos);
  for (size_t at = text.find(ok); at != std::string::npos; at = text.find(ok, at)) {
    text.replace(at, ok.size(), "\"verdict\": \"failed\"");
  }
  const fs::path failed = dir / "failed.json", refused = dir / "refused.csv", allowed = dir / "allowed.csv";
  std::ofstream(failed) << text;
  const std::string in_log = " --in " + (dir / "run01" / "imu.csv").string();
  Result f = RunSimucal("apply --calibration " + failed.string() + in_log + " --out " + refused.string());
  EXPECT_EQ(f.code, 2) << f.out;
  EXPECT_THAT(f.out, HasSubstr(failed.string() + ": run 'run01' has verdict failed ("));
  EXPECT_THAT(f.out, HasSubstr("its parameters are not to be trusted, so they are not used"));
  EXPECT_FALSE(fs::exists(refused));
  f = RunSimucal("export --calibration " + failed.string() + " --format matrix --out " + refused.string());
  EXPECT_EQ(f.code, 2) << f.out;
  EXPECT_THAT(f.out, HasSubstr("run 'run01' has verdict failed"));
  EXPECT_FALSE(fs::exists(refused));
  f = RunSimucal("apply --allow_failed --calibration " + failed.string() + in_log + " --out " + allowed.string());
  ASSERT_EQ(f.code, 0) << f.out;
  std::ifstream a(allowed), b(corrected);
  EXPECT_EQ(std::string((std::istreambuf_iterator<char>(a)), std::istreambuf_iterator<char>()),
            std::string((std::istreambuf_iterator<char>(b)), std::istreambuf_iterator<char>()));

  // A report edited by hand: acc_scale_x written in ppm (1022.2) under an
  // ok verdict is beyond any IMU (0.2 at most) and refused by apply and
  // export; -1 in a failed run makes A singular, refused even with
  // --allow_failed.
  const auto edited = [&](double acc_scale_x, const std::string& name, const fs::path& from = {}) {
    nlohmann::json j = nlohmann::json::parse(std::ifstream(from.empty() ? report : from));
    j["runs"][0]["parameters"]["acc_scale_x"]["value"] = acc_scale_x;
    const fs::path path = dir / name;
    std::ofstream(path) << j.dump(2);
    return path.string();
  };
  const std::string ppm = edited(1022.2, "ppm.json");
  f = RunSimucal("apply --calibration " + ppm + in_log + " --out " + refused.string());
  EXPECT_EQ(f.code, 2) << f.out;
  EXPECT_THAT(f.out, HasSubstr(ppm + ": run 'run01': acc_scale_x = 1022.2 is beyond what an IMU of any grade has "
                               "(0.2 at most), yet its verdict is ok: the file was edited, or holds a value in "
                               "other units"));
  EXPECT_FALSE(fs::exists(refused));
  f = RunSimucal("export --calibration " + ppm + " --format kalibr --out " + refused.string());
  EXPECT_EQ(f.code, 2) << f.out;
  EXPECT_THAT(f.out, HasSubstr("acc_scale_x = 1022.2"));
  EXPECT_FALSE(fs::exists(refused));
  const std::string singular = edited(-1.0, "singular.json", failed);
  f = RunSimucal("export --allow_failed --calibration " + singular + " --format matrix --out " + refused.string());
  EXPECT_EQ(f.code, 2) << f.out;
  EXPECT_THAT(f.out, HasSubstr("its accelerometer parameters make A = diag(1 + k) M singular"));
  EXPECT_FALSE(fs::exists(refused));

  // Samples in other units than the calibration's (accelerometers in g
  // where the campaign logged m/s^2): |f| about 1 m/s^2 at rest, refused
  // before anything is corrected.
  ImuLog in_g = ReadImuCsv((dir / "run01" / "imu.csv").string(), OutputKind::kIncrement);
  for (auto& v : in_g.v) {
    for (int j = 3; j < 6; ++j) v[j] /= kStandardGravityMps2;
  }
  const fs::path g_log = dir / "in_g.csv";
  WriteImuCsv(in_g, g_log.string());
  f = RunSimucal("apply --calibration " + report.string() + " --in " + g_log.string() + " --out " + refused.string());
  EXPECT_EQ(f.code, 2) << f.out;
  EXPECT_THAT(f.out, HasSubstr("the samples to correct, read in the units " + report.string() +
                               " was made against (gyro rad/s, acc m/s^2), hold a specific force of 1.0"));
  EXPECT_FALSE(fs::exists(refused));
}

// plan require --temperatures_c LOW,HIGH --thermal_degree D (issue 17): the
// number of soaks as the README shows it, with its two checks, and the
// refusals of a range that is no range and of a missing degree (exit 2, the
// reason on stderr).
TEST(CliTest, PlanRequireAnswersTheNumberOfSoakTemperatures) {
  const std::string src = SIMUCAL_SOURCE_DIR;
  const std::string base = "plan require --unit " + src + "/datasets/units/nav.yaml --target " + src +
                           "/datasets/targets/nav.yaml --static_s 10 --turn_s 5 --move_s 2 ";
  const Result r = RunSimucal(base + "--temperatures_c -40,60 --thermal_degree 1");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_THAT(r.out, HasSubstr("soaks: at least 18"));
  EXPECT_THAT(r.out, HasSubstr("meets the targets;"));
  EXPECT_THAT(r.out, HasSubstr("17 soaks: plan evaluate --roughness_deg 1.5 --static_s 10"));
  EXPECT_THAT(r.out, HasSubstr("misses them"));
  const Result same = RunSimucal(base + "--temperatures_c 20,20 --thermal_degree 3");
  EXPECT_EQ(same.code, 2) << same.out;
  EXPECT_THAT(same.out, HasSubstr("the range's two ends, LOW,HIGH degC"));
  const Result no_degree = RunSimucal(base + "--temperatures_c -40,60");
  EXPECT_EQ(no_degree.code, 2) << no_degree.out;
  EXPECT_THAT(no_degree.out, HasSubstr("needs --thermal_degree 1, 2 or 3"));
}

// Soak temperatures closer than calibrate's resolution (0.25 degC for the
// simulator's thermometer) are one temperature to the plans as to
// calibrate: plan evaluate refuses the degree they cannot support, and plan
// require a range too narrow for it (ThermalRefusalTest.PlansCountTemperaturesAsCalibrateDoes).
TEST(CliTest, PlansRefuseSoaksCalibrateCannotTellApart) {
  const std::string src = SIMUCAL_SOURCE_DIR;
  const std::string bench = "--unit " + src + "/datasets/units/nav.yaml --static_s 10 --turn_s 5 --move_s 2 ";
  const Result close = RunSimucal("plan evaluate " + bench + "--temperatures_c 20,20.1,40 --thermal_degree 2");
  EXPECT_EQ(close.code, 2) << close.out;
  EXPECT_THAT(close.out, HasSubstr("2 distinct temperatures support degree 1 at most; a thermal polynomial of "
                                   "degree 2 needs 3 (temperatures within 0.25 degC count as one"));
  const Result apart = RunSimucal("plan evaluate " + bench + "--temperatures_c 20,20.5,40 --thermal_degree 2");
  EXPECT_EQ(apart.code, 0) << apart.out;
  EXPECT_THAT(apart.out, HasSubstr("the plan soaked at 20 20.5 40 degC, degree 2"));
  const Result narrow = RunSimucal("plan require " + bench + "--target " + src +
                                   "/datasets/targets/nav.yaml --temperatures_c 20,20.5 --thermal_degree 3");
  EXPECT_THAT(narrow.out, HasSubstr("calibrate tells too few of the soaks' temperatures apart for degree 3"));
}

}  // namespace
}  // namespace simucal
