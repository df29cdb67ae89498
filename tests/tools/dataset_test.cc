// The bundled campaign: regenerates byte for byte from its documented
// command, and the joint refit recovers its truth within the error bars.
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "problems/joint_calibration.h"
#include "src/data/io/campaign_io.h"
#include "src/sim/simulator.h"

namespace simucal {
namespace {

namespace fs = std::filesystem;

const fs::path kDataset = fs::path(SIMUCAL_SOURCE_DIR) / "datasets" / "nav_1p5deg";

std::string Bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(DatasetTest, RegeneratesByteForByteFromItsCommand) {
  // datasets/README.md: simulate --runs 3 --seed 2019 --rate_hz 50 --gzip.
  SimulatorOptions o;
  o.runs = 3;
  o.seed = 2019;
  o.rate_hz = 50.0;
  const fs::path out = fs::temp_directory_path() / ("simucal_dataset_" + std::to_string(getpid()));
  fs::remove_all(out);
  WriteSimulatedCampaign(Simulate(o), out.string(), /*gzip=*/true);
  for (const auto& entry : fs::recursive_directory_iterator(out)) {
    if (!entry.is_regular_file()) continue;
    const fs::path rel = fs::relative(entry.path(), out);
    EXPECT_EQ(Bytes(entry.path()), Bytes(kDataset / rel)) << rel;
  }
  fs::remove_all(out);
}

TEST(DatasetTest, JointRefitRecoversTheTruthWithinTheErrorBars) {
  const Campaign c = LoadCampaign(kDataset.string());
  ASSERT_TRUE(c.truth.has_value());
  ASSERT_EQ(c.runs.size(), 3u);
  for (const RunData& run : c.runs) {
    const RunMeasurements m = ExtractMeasurements(run.log, *run.segments, *c.plan, run.imu_path);
    const JointRun r = CalibrateJoint(m, &*c.plan, c.config, c.site, JointOptions{});
    const Params& truth = c.truth->runs.at(run.name).params;
    for (int i = 0; i < kNumParams; ++i) {
      // 63 normalised errors: all within 4.5 sigma (a 7e-6 two-sided tail each).
      const double z = (ParamValue(r.result.params, i) - ParamValue(truth, i)) / r.result.sigma[i];
      EXPECT_LT(std::abs(z), 4.5) << run.name << " " << ParamTable()[i].name;
    }
    const double dof = r.result.degrees_of_freedom;
    EXPECT_NEAR(2.0 * r.result.final_cost, dof, 4.0 * std::sqrt(2.0 * dof)) << run.name;
  }
}

}  // namespace
}  // namespace simucal
