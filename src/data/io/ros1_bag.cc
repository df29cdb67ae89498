// ROS 1 bags through Debian's rosbag_storage (librosbag-storage-dev) and
// the generated sensor_msgs/Imu.h (libsensor-msgs-dev): the bag's index
// gives every connection's topic, type and MD5, rosbag::View the messages
// of a topic in record-time order, roscpp_serialization decodes them.
// Chunks compressed with bz2 or lz4 are read by the library.
#include <map>
#include <set>
#include <string>

#include <glog/logging.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/Imu.h>

#include "src/base/error.h"
#include "src/data/io/imu_bag.h"

namespace simucal {

namespace {

constexpr char kImuType[] = "sensor_msgs/Imu";

}  // namespace

BagImu ReadRos1ImuBag(const std::string& path, const std::string& topic) {
  BagImu out;
  out.path = path;
  out.format = "ROS 1 bag";
  out.topic = topic;
  rosbag::Bag bag;
  try {
    bag.open(path, rosbag::bagmode::Read);
  } catch (const std::exception& e) {
    throw InputError(path, 0, std::string("cannot read the ROS 1 bag: ") + e.what());
  }
  std::map<std::string, std::set<std::string>> types;  // topic -> its connections' types
  std::map<std::string, std::string> md5;              // topic -> MD5 of an Imu connection
  {
    rosbag::View all(bag);
    for (const rosbag::ConnectionInfo* c : all.getConnections()) {
      types[c->topic].insert(c->datatype);
      if (c->datatype == kImuType) md5[c->topic] = c->md5sum;
    }
  }
  std::vector<BagTopicInfo> topics;
  for (const auto& [name, set] : types) {
    std::string joined;
    for (const std::string& t : set) joined += (joined.empty() ? "" : " + ") + t;
    rosbag::View v(bag, rosbag::TopicQuery(name));
    topics.push_back({name, joined, static_cast<int64_t>(v.size())});
  }
  const auto it = types.find(topic);
  if (it == types.end()) {
    throw InputError(path, 0, "no topic '" + topic + "'; " + DescribeBagTopics(topics));
  }
  if (it->second != std::set<std::string>{kImuType}) {
    std::string joined;
    for (const std::string& t : it->second) joined += (joined.empty() ? "" : " + ") + t;
    throw InputError(path, 0, "topic '" + topic + "' holds " + joined + ", not " + kImuType + "; " +
                                  DescribeBagTopics(topics));
  }
  const std::string ours = ros::message_traits::MD5Sum<sensor_msgs::Imu>::value();
  if (md5[topic] != ours) {
    throw InputError(path, 0, "topic '" + topic + "': sensor_msgs/Imu of MD5 " + md5[topic] +
                                  ", not the standard definition's " + ours);
  }
  out.type = kImuType;
  rosbag::View view(bag, rosbag::TopicQuery(topic));
  out.messages.reserve(view.size());
  size_t index = 0;
  try {
    for (const rosbag::MessageInstance& m : view) {
      ++index;
      const sensor_msgs::Imu::ConstPtr imu = m.instantiate<sensor_msgs::Imu>();
      CHECK(imu != nullptr) << "type and MD5 were checked";
      if (index == 1) out.frame_id = imu->header.frame_id;
      const std::string change = FrameChange(out.frame_id, imu->header.frame_id, index, topic);
      if (!change.empty()) throw InputError(path, 0, change);
      BagImuMessage msg;
      msg.stamp_ns = static_cast<int64_t>(imu->header.stamp.toNSec());
      msg.receive_ns = static_cast<int64_t>(m.getTime().toNSec());
      msg.v = {imu->angular_velocity.x,    imu->angular_velocity.y,    imu->angular_velocity.z,
               imu->linear_acceleration.x, imu->linear_acceleration.y, imu->linear_acceleration.z};
      msg.gyro_covariance0 = imu->angular_velocity_covariance[0];
      msg.acc_covariance0 = imu->linear_acceleration_covariance[0];
      out.messages.push_back(msg);
    }
  } catch (const InputError&) {
    throw;  // ours, already naming the bag and the message
  } catch (const std::exception& e) {
    throw InputError(path, 0, "topic '" + topic + "': cannot read message " + std::to_string(index) + ": " +
                                  e.what());
  }
  return out;
}

}  // namespace simucal
