// sensor_msgs/Imu messages of one topic from a ROS bag (docs/formats.md
// "ROS bags"): a ROS 1 .bag through Debian's rosbag_storage, a ROS 2 bag
// (sqlite3 .db3, CDR-serialised messages) through sqlite3 and our own CDR
// decoder. MCAP is refused: Debian 12 packages no reader for it.
// Every reader throws InputError naming the bag and the problem; a topic
// missing or of another type lists the topics and types the bag has.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace simucal {

// One message as the bag holds it. Times in integer nanoseconds, so that
// stamps of 1.7e9 s keep their last digit.
struct BagImuMessage {
  int64_t stamp_ns = 0;    // header.stamp
  int64_t receive_ns = 0;  // when the recorder got it (ROS 1 record time, ROS 2 messages.timestamp)
  // angular_velocity x y z (rad/s), linear_acceleration x y z (m/s^2),
  // in the message's frame as sensor_msgs/Imu defines them.
  std::array<double, 6> v{};
  // Element 0 of angular_velocity_covariance and linear_acceleration_covariance:
  // -1 means "this quantity is not provided" (sensor_msgs/Imu).
  double gyro_covariance0 = 0.0;
  double acc_covariance0 = 0.0;
};

struct BagImu {
  std::string path;    // the bag as given
  std::string format;  // "ROS 1 bag", "ROS 2 bag (sqlite3)"
  std::string topic;
  std::string type;      // the topic's message type as the bag names it
  std::string frame_id;  // header.frame_id of the first message
  std::vector<BagImuMessage> messages;  // in the order the recorder received them
};

// Why message `index` (1-based) of `topic`, with header.frame_id `frame`,
// cannot join the messages before it whose frame was `first`, or empty: one
// topic carrying two frames is two sensors interleaved (two IMUs published
// on one topic), and a calibration of their mixed samples is neither's.
inline std::string FrameChange(const std::string& first, const std::string& frame, size_t index,
                               const std::string& topic) {
  if (frame == first) return "";
  return "topic '" + topic + "', message " + std::to_string(index) + ": header.frame_id '" + frame +
         "' where the messages before it have '" + first +
         "': two sensors publish on this topic, and one calibration of their samples interleaved would be neither's; "
         "record each IMU on its own topic (or import one frame's messages only)";
}

// A .bag, a .db3 (with the other files of a split bag when a metadata.yaml
// beside it lists them), or a ROS 2 bag folder (metadata.yaml, or one .db3).
// The format is told by the file's first bytes, not its name.
BagImu ReadImuBag(const std::string& path, const std::string& topic);

// The format readers behind ReadImuBag.
BagImu ReadRos1ImuBag(const std::string& path, const std::string& topic);
// files: the .db3 files of one bag, in order; path names the bag in messages.
BagImu ReadRos2ImuBag(const std::string& path, const std::vector<std::string>& files,
                      const std::string& topic);

// A CDR-serialised sensor_msgs/msg/Imu (encapsulation header, then XCDR1
// or plain XCDR2, either byte order) into *message's stamp and values and
// *frame_id; false with *problem set when the bytes are not one.
bool DecodeCdrImu(const uint8_t* data, size_t size, BagImuMessage* message, std::string* frame_id,
                  std::string* problem);

// "topics in the bag: /a (type, N messages), ..." for error messages.
struct BagTopicInfo {
  std::string name;
  std::string type;
  int64_t messages = 0;
};
std::string DescribeBagTopics(const std::vector<BagTopicInfo>& topics);

// Header stamps against receive times. Throws InputError, naming the
// message (1-based, in receive order) and its times, for stamps that go
// back (reordered) or repeat (duplicates), stamps all zero, fewer than two
// messages, a value not finite or a quantity the message says it lacks.
// Returns what is worth a warning: gaps (an interval over 1.5 median
// intervals, contract.md), jitter (intervals off the median by more than
// 25 %), messages received before their stamp; and the latency summary.
struct BagStampCheck {
  double median_dt_s = 0.0;
  double latency_median_s = 0.0;  // receive time minus header stamp
  double latency_min_s = 0.0;
  double latency_max_s = 0.0;
  int gaps = 0;
  int jittered = 0;
  std::vector<std::string> warnings;
};
BagStampCheck CheckBagStamps(const BagImu& bag);

}  // namespace simucal
