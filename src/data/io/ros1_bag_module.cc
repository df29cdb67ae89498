// The entry point of libsimucal_ros1.so, the module that holds the ROS 1
// reader (ros1_bag.cc) and is the only code linking Debian's ROS libraries:
// loading them (rosbag_storage pulls roslib, rospack, boost, Python ...)
// cost every simucal command 15 ms of start-up, so simucal loads the module
// only when it reads a ROS 1 bag (ros1_bag_loader.cc).
#include <string>

#include "src/data/io/imu_bag.h"

extern "C" __attribute__((visibility("default"))) void SimucalReadRos1ImuBag(const std::string& path,
                                                                             const std::string& topic,
                                                                             simucal::BagImu* out) {
  *out = simucal::ReadRos1ImuBag(path, topic);  // its InputError reaches the caller
}
