// The simucal command line as a user runs it.
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "src/io/campaign_io.h"

namespace simucal {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

struct Result {
  int code = -1;
  std::string out;  // stdout and stderr
};

Result RunSimucal(const std::string& args) {
  Result r;
  const std::string cmd = std::string(SIMUCAL_BINARY) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof(buf), p)) > 0) r.out.append(buf, n);
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

fs::path TempDir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("simucal_cli_test_" + std::to_string(getpid())) / name;
  fs::remove_all(p);
  fs::create_directories(p.parent_path());
  return p;
}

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
  r = RunSimucal("frobnicate");
  EXPECT_NE(r.code, 0);
  EXPECT_THAT(r.out, HasSubstr("unknown command 'frobnicate'"));
  EXPECT_FALSE(fs::exists(dir));
}

}  // namespace
}  // namespace simucal
