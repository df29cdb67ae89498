// A thermal fit on streamed logs (issue 17, long logs): calibrate
// --thermal_degree with every log streamed (--stream_min_mb 0) gives the
// thermal model of the route that reads the logs (--stream_min_mb -1), bit
// for bit, on both thermal routes: the streamed passes sum the same
// thermometer numbers in the same order (src/data/log_temperature.h); the
// refusals are the same messages.
#include <filesystem>
#include <fstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/cli_helpers.h"

namespace simucal {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

fs::path TempDir(const std::string& name) { return testing_cli::TempPath("simucal_thermal_stream_test", name); }

// A simulated campaign (README "Thermal calibration": 20 Hz, 10 s statics).
fs::path SimulateCampaign(const std::string& name, const std::string& args) {
  const fs::path dir = TempDir(name);
  const testing_cli::Result r = testing_cli::RunSimucal(
      "simulate --out " + dir.string() + " --preset nav --rate_hz 20 --static_s 10 --turn_s 5 --move_s 2 " +
      "--spread_bias 0 --spread_other 0 --seed 31 " + args);
  EXPECT_EQ(r.code, 0) << r.out;
  return dir;
}

struct Calibrated {
  testing_cli::Result result;
  nlohmann::json report;
};
Calibrated Calibrate(const fs::path& dir, const std::string& args, int stream_min_mb) {
  const fs::path out = TempDir("report_" + std::to_string(stream_min_mb) + ".json");
  Calibrated c;
  c.result = testing_cli::RunSimucal("calibrate --quiet --campaign " + dir.string() + " --stream_min_mb " +
                                     std::to_string(stream_min_mb) + " --out " + out.string() + " " + args);
  if (fs::exists(out)) c.report = nlohmann::json::parse(std::ifstream(out));
  return c;
}

// Two nav runs ramping across -40 .. +60 degC: the thermal model of the
// runs' route (--thermal_degree 1) and of the joint route (auto) equal
// with and without streaming, coefficients, sigmas, correlations, the
// chi-square and the degree tests: the tolerance is zero, as the inputs
// are the same bits.
TEST(ThermalStreamTest, RampCampaignGivesTheSameThermalModelStreamed) {
  const fs::path dir = SimulateCampaign("ramps", "--temperatures_c -40,60 --ramp_c_per_min 20,-20");
  for (const std::string name : {"runs", "joint"}) {
    const std::string route =
        "--thermal_route " + name + (name == std::string("runs") ? " --thermal_degree 1" : " --thermal_degree auto");
    SCOPED_TRACE(route);
    const Calibrated read = Calibrate(dir, route, -1), streamed = Calibrate(dir, route, 0);
    EXPECT_EQ(read.result.code, streamed.result.code) << read.result.out << streamed.result.out;
    ASSERT_TRUE(read.report.contains("thermal")) << read.result.out;
    ASSERT_TRUE(streamed.report.contains("thermal")) << streamed.result.out;
    EXPECT_THAT(streamed.report["runs"][0]["notes"].dump(), HasSubstr("log streamed"));
    EXPECT_THAT(read.report["runs"][0]["notes"].dump(), ::testing::Not(HasSubstr("log streamed")));
    const nlohmann::json& a = read.report["thermal"];
    const nlohmann::json& b = streamed.report["thermal"];
    EXPECT_EQ(a.contains("route"), name == std::string("joint"));  // the runs' route is the default of the format
    EXPECT_GE(a["parameters"].size(), 42u);  // 21 parameters, at T0 and their slopes at least
    EXPECT_EQ(a, b);
    EXPECT_EQ(read.report["verdict"], streamed.report["verdict"]);
  }
}

// The error a command printed (the streamed route refuses after the runs'
// measurements, whose passes sum the thermometers: its console has their
// progress lines before).
std::string ErrorLine(const std::string& out) {
  const size_t at = out.find("simucal calibrate: error: ");
  return at == std::string::npos ? "no error" : out.substr(at);
}

// The refusals on the streamed route, with the same messages: two soaks at
// one temperature (a constant column) and a degree two soaks cannot support.
TEST(ThermalStreamTest, RefusalsAreTheSameStreamed) {
  struct Case {
    std::string name, temperatures, degree, message;
  };
  for (const Case& k : {Case{"constant", "25,25", "1",
                             "--thermal_degree 1: the temperature is constant over the runs (run01 25."},
                        Case{"two", "-20,40", "2",
                             "a polynomial of degree 2 needs 3 distinct temperatures, the runs have 2"}}) {
    SCOPED_TRACE(k.name);
    const fs::path dir = SimulateCampaign(k.name, "--temperatures_c " + k.temperatures);
    const Calibrated read = Calibrate(dir, "--thermal_degree " + k.degree, -1);
    const Calibrated streamed = Calibrate(dir, "--thermal_degree " + k.degree, 0);
    EXPECT_NE(read.result.code, 0);
    EXPECT_THAT(read.result.out, HasSubstr(k.message));
    EXPECT_EQ(ErrorLine(read.result.out), ErrorLine(streamed.result.out));
    EXPECT_EQ(read.result.code, streamed.result.code);
  }
}

}  // namespace
}  // namespace simucal
