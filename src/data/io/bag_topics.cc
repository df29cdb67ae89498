// DescribeBagTopics, on its own: both the ROS 2 reader (in simucal) and the
// ROS 1 reader (in the module libsimucal_ros1.so) name the topics a bag has.
#include <string>
#include <vector>

#include "src/data/io/imu_bag.h"

namespace simucal {

std::string DescribeBagTopics(const std::vector<BagTopicInfo>& topics) {
  if (topics.empty()) return "the bag has no topics";
  std::string s = "topics in the bag:";
  for (size_t i = 0; i < topics.size(); ++i) {
    s += (i ? ", " : " ") + topics[i].name + " (" + topics[i].type + ", " + std::to_string(topics[i].messages) +
         " messages)";
  }
  return s;
}

}  // namespace simucal
