// simucal import-bag: a campaign of one run (run01) from the sensor_msgs/Imu
// messages of one topic of a ROS 1 or ROS 2 bag (docs/formats.md "ROS bags").
#include <cstdio>
#include <string>

#include <gflags/gflags.h>

#include "src/base/error.h"
#include "src/data/io/bag_campaign.h"
#include "src/data/io/imu_bag.h"
#include "tools/commands.h"

DEFINE_string(bag, "",
              "the bag: a ROS 1 .bag, a ROS 2 .db3 (sqlite3) or a ROS 2 bag folder (metadata.yaml); MCAP is "
              "not read");
DEFINE_string(topic, "", "the topic of sensor_msgs/Imu messages (angular_velocity rad/s, linear_acceleration m/s^2)");
DECLARE_string(out);
DECLARE_string(plan);  // the plan.yaml the bench ran; absent: a handheld session
DECLARE_double(latitude_deg);  // the site, shared with simulate: give one or both
DECLARE_double(gravity_mps2);
DECLARE_double(height_m);

namespace simucal::tools {

int RunImportBag() {
  if (FLAGS_bag.empty()) throw InputError("--bag is required (a ROS 1 .bag, a ROS 2 .db3 or its folder)");
  if (FLAGS_topic.empty()) throw InputError("--topic is required (the sensor_msgs/Imu topic, e.g. /imu/data)");
  if (FLAGS_out.empty()) throw InputError("--out is required (the campaign folder to write)");
  CampaignConfig config = SiteFromFlags(/*latitude_always=*/false);
  if (FLAGS_plan.empty() && !config.latitude_deg && !config.gravity_mps2) {
    throw InputError("give the site: --gravity_mps2 (measured local g) or --latitude_deg (a handheld session, "
                     "no --plan); with --plan, --latitude_deg");
  }
  if (!FLAGS_plan.empty() && !config.latitude_deg) {
    throw InputError("--plan (a turntable campaign) needs the site's --latitude_deg");
  }
  const BagImu bag = ReadImuBag(FLAGS_bag, FLAGS_topic);
  const BagStampCheck check = CheckBagStamps(bag);
  for (const std::string& w : check.warnings) std::fprintf(stderr, "warning: %s: %s\n", FLAGS_bag.c_str(), w.c_str());
  WriteBagCampaign(bag, config, FLAGS_plan, FLAGS_out);
  const double span_s = static_cast<double>(bag.messages.back().stamp_ns - bag.messages.front().stamp_ns) * 1e-9;
  std::printf("read %s (%s): topic %s, %s, frame_id '%s': %zu messages over %.3f s, median interval %.6g s "
              "(%.6g Hz), %d gap(s); receive time minus header stamp: median %.3g s, %.3g .. %.3g s\n",
              FLAGS_bag.c_str(), bag.format.c_str(), bag.topic.c_str(), bag.type.c_str(), bag.frame_id.c_str(),
              bag.messages.size(), span_s, check.median_dt_s, 1.0 / check.median_dt_s, check.gaps,
              check.latency_median_s, check.latency_min_s, check.latency_max_s);
  std::printf("wrote %s: %s, run01/imu.csv (t = header stamp - %lld s)\n", FLAGS_out.c_str(),
              FLAGS_plan.empty() ? "a handheld session (no plan.yaml)" : "plan.yaml copied",
              static_cast<long long>(BagTimeOrigin(bag) / 1000000000));
  return 0;
}

}  // namespace simucal::tools
