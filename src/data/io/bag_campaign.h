// A campaign of one run from the IMU messages of a bag (simucal import-bag,
// docs/formats.md "ROS bags").
#pragma once

#include <string>

#include "src/data/campaign.h"
#include "src/data/io/imu_bag.h"

namespace simucal {

// The time origin of the run: the whole second at or before the first
// header stamp, so that t = stamp - origin keeps every nanosecond.
int64_t BagTimeOrigin(const BagImu& bag);

// Writes dir/campaign.yaml (site the config's; output rate, rad/s and
// m/s^2, runs [run01], the bag and the time origin under simulation:),
// dir/run01/imu.csv (t the header stamp minus BagTimeOrigin, exact to the
// nanosecond; values the shortest text that reads back as the message's
// doubles) and, when plan_path is not empty, a copy of plan.yaml (read and
// validated first; a plan needs config.latitude_deg). Written by
// WriteCampaignFolder after LoadCampaign has read it back: on any failure
// nothing is left. bag's stamps must ascend (CheckBagStamps).
void WriteBagCampaign(const BagImu& bag, CampaignConfig config, const std::string& plan_path,
                      const std::string& dir);

}  // namespace simucal
