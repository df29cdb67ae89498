// simucal import-imutk: a campaign (handheld session, no plan) from imu_tk's
// two-file logs, raw counts with nominal conversions.
#include <cstdio>
#include <filesystem>

#include <gflags/gflags.h>

#include "src/base/error.h"
#include "src/data/io/campaign_io.h"
#include "src/data/io/imutk_import.h"
#include "tools/commands.h"

DEFINE_string(acc, "", "imu_tk accelerometer file (t x y z, raw counts)");
DEFINE_string(gyro, "", "imu_tk gyro file (t x y z, raw counts, same time stamps)");
DEFINE_double(acc_counts_per_mps2, 414.0, "nominal accelerometer scale, counts per m/s^2");
DEFINE_double(gyro_counts_per_radps, 4770.0, "nominal gyro scale, counts per rad/s");
DEFINE_double(offset_counts, 32768.0, "nominal zero of every axis, counts");
DECLARE_string(out);
DECLARE_double(latitude_deg);  // the site, shared with simulate: give one or both
DECLARE_double(gravity_mps2);

namespace simucal::tools {

int RunImportImuTk() {
  if (FLAGS_acc.empty() || FLAGS_gyro.empty()) throw InputError("--acc and --gyro are required");
  if (FLAGS_out.empty()) throw InputError("--out is required (the campaign folder to write)");
  CampaignConfig c = SiteFromFlags(/*latitude_always=*/false);
  if (!c.gravity_mps2 && !c.latitude_deg) {
    throw InputError("give the site: --gravity_mps2 (measured local g; imu_tk's test data: 9.81744) or "
                     "--latitude_deg");
  }
  namespace fs = std::filesystem;
  if (fs::exists(fs::path(FLAGS_out) / "campaign.yaml")) {
    throw InputError(FLAGS_out, 0, "already holds a campaign (campaign.yaml); choose another --out");
  }
  const ImuLog log = ReadImuTk(FLAGS_acc, FLAGS_gyro);
  c.output = OutputKind::kRate;
  c.gyro_unit = "counts";
  c.acc_unit = "counts";
  NominalConversion n;
  n.gyro_offset = n.acc_offset = {FLAGS_offset_counts, FLAGS_offset_counts, FLAGS_offset_counts};
  n.gyro_scale = {FLAGS_gyro_counts_per_radps, FLAGS_gyro_counts_per_radps, FLAGS_gyro_counts_per_radps};
  n.acc_scale = {FLAGS_acc_counts_per_mps2, FLAGS_acc_counts_per_mps2, FLAGS_acc_counts_per_mps2};
  c.nominal = n;
  c.runs = {"run01"};
  c.simulation["imported_from"] = "imu_tk: " + FLAGS_acc + " + " + FLAGS_gyro;
  // Built beside the target and renamed: no partial campaign on failure.
  WriteCampaignFolder(FLAGS_out, [&](const std::string& tmp) {
    fs::create_directories(fs::path(tmp) / "run01");
    WriteCampaignYaml(c, (fs::path(tmp) / "campaign.yaml").string());
    WriteImuCsv(log, (fs::path(tmp) / "run01" / "imu.csv").string());
  });
  std::printf("wrote %s: a handheld session (no plan.yaml), %zu samples over %.1f s, raw counts with nominal "
              "conversions\n",
              FLAGS_out.c_str(), log.size(), log.t.back() - log.t.front());
  return 0;
}

}  // namespace simucal::tools
