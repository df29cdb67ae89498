// simucal import-bag's campaign (src/data/io/bag_campaign.h).
#include "src/data/io/bag_campaign.h"

#include <cinttypes>
#include <cstdio>
#include <filesystem>
#include <string>

#include <glog/logging.h>

#include "src/base/error.h"
#include "src/data/io/campaign_io.h"
#include "src/data/io/file_util.h"

namespace simucal {

namespace {

namespace fs = std::filesystem;

constexpr int64_t kNsPerS = 1000000000;

// imu.csv text of the messages, t relative to origin_ns.
std::string ImuCsvText(const BagImu& bag, int64_t origin_ns) {
  std::string out = "t,gx,gy,gz,ax,ay,az\n";
  out.reserve(out.size() + bag.messages.size() * 140);
  char buf[48];
  for (const BagImuMessage& m : bag.messages) {
    const int64_t t = m.stamp_ns - origin_ns;
    CHECK_GE(t, 0) << "stamps ascend from the origin";
    std::snprintf(buf, sizeof(buf), "%" PRId64 ".%09" PRId64, t / kNsPerS, t % kNsPerS);
    out += buf;
    for (double x : m.v) {
      out += ',';
      out += FormatShortest(x);
    }
    out += '\n';
  }
  return out;
}

}  // namespace

int64_t BagTimeOrigin(const BagImu& bag) {
  CHECK(!bag.messages.empty());
  const int64_t s = bag.messages.front().stamp_ns;
  return (s >= 0 ? s / kNsPerS : -((-s + kNsPerS - 1) / kNsPerS)) * kNsPerS;
}

void WriteBagCampaign(const BagImu& bag, CampaignConfig config, const std::string& plan_path,
                      const std::string& dir) {
  if (!plan_path.empty()) {
    ReadPlanYaml(plan_path);  // validated before anything is written
    if (!config.latitude_deg) {
      throw InputError(plan_path, 0, "a campaign with a plan (a turntable) needs the site's latitude: give --latitude_deg");
    }
  } else if (!config.latitude_deg && !config.gravity_mps2) {
    throw InputError("a handheld session (no --plan) needs the site: --gravity_mps2 (measured local g) or --latitude_deg");
  }
  const int64_t origin = BagTimeOrigin(bag);
  config.output = OutputKind::kRate;
  config.gyro_unit = "rad/s";
  config.acc_unit = "m/s^2";
  config.nominal.reset();
  config.runs = {"run01"};
  config.simulation["imported_from"] = bag.format + " " + bag.path + ", topic " + bag.topic + " (" + bag.type +
                                       ", frame_id '" + bag.frame_id + "')";
  config.simulation["time_origin_s"] = std::to_string(origin / kNsPerS);
  config.simulation["time_source"] = "header.stamp; t = stamp - time_origin_s";

  WriteCampaignFolder(dir, [&](const std::string& tmp) {
    fs::create_directories(fs::path(tmp) / "run01");
    WriteCampaignYaml(config, JoinPath(tmp, "campaign.yaml"));
    if (!plan_path.empty()) fs::copy_file(plan_path, JoinPath(tmp, "plan.yaml"));
    WriteFileAtomic(JoinPath(tmp, "run01/imu.csv"), ImuCsvText(bag, origin));
    LoadCampaign(tmp);  // what calibrate will read: fail here, not there
  });
}

}  // namespace simucal
