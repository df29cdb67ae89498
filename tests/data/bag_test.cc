// The pieces of the bag import that need no bag: the CDR decoder of
// sensor_msgs/msg/Imu on hand-built bytes, and the checks of header stamps
// against receive times. Whole bags, written by Debian's rosbag and by
// sqlite3, are in tests/tools/import_bag_test.cc.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "src/base/error.h"
#include "src/data/io/bag_campaign.h"
#include "src/data/io/imu_bag.h"

namespace simucal {
namespace {

using ::testing::HasSubstr;

// XCDR1 little-endian sensor_msgs/msg/Imu with an empty frame_id: after the
// 4-byte header, sec and nanosec (8 bytes), the string length and its NUL
// (5 bytes) end at 13, so the first float64 is padded to 16.
std::vector<uint8_t> ImuBytes(int32_t sec, uint32_t nanosec, const double (&v)[6]) {
  std::vector<uint8_t> b = {0, 1, 0, 0};
  const auto put = [&b](const void* p, size_t n) {
    const auto* c = static_cast<const uint8_t*>(p);
    b.insert(b.end(), c, c + n);
  };
  const uint32_t length = 1;
  put(&sec, 4);
  put(&nanosec, 4);
  put(&length, 4);
  b.push_back(0);
  b.insert(b.end(), 3, 0);  // alignment of the next float64
  std::vector<double> doubles(4 + 9, 0.0);
  doubles.insert(doubles.end(), v, v + 3);
  doubles.insert(doubles.end(), 9, 0.0);
  doubles.insert(doubles.end(), v + 3, v + 6);
  doubles.insert(doubles.end(), 9, 0.0);
  for (double d : doubles) put(&d, 8);
  return b;
}

TEST(CdrImuTest, DecodesAlignedMembersAndRefusesOtherBytes) {
  const double v[6] = {1e-4, -2e-4, 3e-4, 0.1, -0.2, 9.81};
  const std::vector<uint8_t> bytes = ImuBytes(1700000000, 123456789, v);
  ASSERT_EQ(bytes.size(), 4u + 16u + 37u * 8u);
  BagImuMessage m;
  std::string frame, problem;
  ASSERT_TRUE(DecodeCdrImu(bytes.data(), bytes.size(), &m, &frame, &problem)) << problem;
  EXPECT_EQ(m.stamp_ns, 1700000000123456789LL);
  EXPECT_EQ(frame, "");
  for (int i = 0; i < 6; ++i) EXPECT_EQ(m.v[i], v[i]) << i;  // bit for bit
  EXPECT_EQ(m.gyro_covariance0, 0.0);

  // Every truncation is refused, naming where it ends.
  for (size_t n = 0; n < bytes.size(); ++n) {
    EXPECT_FALSE(DecodeCdrImu(bytes.data(), n, &m, &frame, &problem)) << n;
  }
  DecodeCdrImu(bytes.data(), bytes.size() - 1, &m, &frame, &problem);
  EXPECT_THAT(problem, HasSubstr("ends inside linear_acceleration_covariance"));
  // A longer message (another type) and another encapsulation are refused.
  std::vector<uint8_t> longer = bytes;
  longer.insert(longer.end(), 8, 0);
  EXPECT_FALSE(DecodeCdrImu(longer.data(), longer.size(), &m, &frame, &problem));
  EXPECT_THAT(problem, HasSubstr("8 bytes left after the last member"));
  std::vector<uint8_t> pl_cdr = bytes;
  pl_cdr[1] = 3;  // PL_CDR_LE: members with parameter headers
  EXPECT_FALSE(DecodeCdrImu(pl_cdr.data(), pl_cdr.size(), &m, &frame, &problem));
  EXPECT_THAT(problem, HasSubstr("CDR encapsulation id 3"));
  std::vector<uint8_t> bad_ns = ImuBytes(1, 1000000000u, v);
  EXPECT_FALSE(DecodeCdrImu(bad_ns.data(), bad_ns.size(), &m, &frame, &problem));
  EXPECT_THAT(problem, HasSubstr("nanosec 1000000000"));
}

// n messages at 100 Hz from 1700000000.5 s, received 1 ms after their stamps.
BagImu Regular(int n) {
  BagImu bag;
  bag.path = "x.bag";
  bag.topic = "/imu";
  for (int i = 0; i < n; ++i) {
    BagImuMessage m;
    m.stamp_ns = 1700000000500000000LL + 10000000LL * i;
    m.receive_ns = m.stamp_ns + 1000000;
    m.v = {0, 0, 0, 0, 0, 9.81};
    bag.messages.push_back(m);
  }
  return bag;
}

std::string ErrorOf(const BagImu& bag) {
  try {
    CheckBagStamps(bag);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(BagStampsTest, RegularStampsPassWithTheirRateAndLatency) {
  const BagImu bag = Regular(100);
  const BagStampCheck c = CheckBagStamps(bag);
  EXPECT_NEAR(c.median_dt_s, 0.01, 1e-15);
  EXPECT_NEAR(c.latency_median_s, 1e-3, 1e-15);
  EXPECT_EQ(c.gaps, 0);
  EXPECT_EQ(c.jittered, 0);
  EXPECT_TRUE(c.warnings.empty());
  // The run's time origin is the whole second before the first stamp.
  EXPECT_EQ(BagTimeOrigin(bag), 1700000000000000000LL);
}

TEST(BagStampsTest, ReorderedAndDuplicateStampsNameTheMessage) {
  BagImu reordered = Regular(100);
  std::swap(reordered.messages[40].stamp_ns, reordered.messages[41].stamp_ns);
  EXPECT_THAT(ErrorOf(reordered),
              HasSubstr("x.bag: topic '/imu': message 42 of 100 (header stamp 1700000000.900000000 s, received "
                        "1700000000.911000000 s) is stamped before message 41 (1700000000.910000000 s"));
  EXPECT_THAT(ErrorOf(reordered), HasSubstr("reordered; 1 stamp(s) go back and 0 repeat"));
  BagImu duplicate = Regular(100);
  duplicate.messages[71].stamp_ns = duplicate.messages[70].stamp_ns;
  duplicate.messages[90].stamp_ns = duplicate.messages[89].stamp_ns;
  EXPECT_THAT(ErrorOf(duplicate), HasSubstr("message 72 of 100 (header stamp 1700000001.200000000 s"));
  EXPECT_THAT(ErrorOf(duplicate), HasSubstr("has the same header stamp as message 71: a duplicate; 0 stamp(s) "
                                            "go back and 2 repeat"));
}

TEST(BagStampsTest, UnstampedMissingOrNonFiniteMessagesAreRefused) {
  BagImu zero = Regular(10);
  for (BagImuMessage& m : zero.messages) m.stamp_ns = 0;
  EXPECT_THAT(ErrorOf(zero), HasSubstr("header stamps are zero"));
  BagImu no_gyro = Regular(10);
  no_gyro.messages[3].gyro_covariance0 = -1.0;
  EXPECT_THAT(ErrorOf(no_gyro), HasSubstr("message 4 says it has no angular velocity"));
  BagImu nan = Regular(10);
  nan.messages[5].v[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(ErrorOf(nan), HasSubstr("message 6 (stamp 1700000000.550000000 s) has a value that is not finite"));
  EXPECT_THAT(ErrorOf(Regular(1)), HasSubstr("1 message(s); at least two are needed"));
}

TEST(BagStampsTest, GapsJitterAndEarlyReceiptAreWarnings) {
  BagImu bag = Regular(100);
  // Three samples lost after message 50: its successor comes 4 intervals later.
  bag.messages.erase(bag.messages.begin() + 50, bag.messages.begin() + 53);
  // One message stamped (and received) 4 ms late, 40 % of the interval:
  // jitter, not a gap.
  bag.messages[20].stamp_ns += 4000000;
  bag.messages[20].receive_ns += 4000000;
  // One message received 2 ms before its stamp.
  bag.messages[80].receive_ns = bag.messages[80].stamp_ns - 2000000;
  const BagStampCheck c = CheckBagStamps(bag);
  EXPECT_EQ(c.gaps, 1);
  EXPECT_EQ(c.jittered, 2);  // the late stamp lengthens one interval and shortens the next
  ASSERT_EQ(c.warnings.size(), 3u);
  EXPECT_THAT(c.warnings[0], HasSubstr("1 gap(s)"));
  EXPECT_THAT(c.warnings[0], HasSubstr("message 51 at 1700000001.030000000 s after 0.04 s (4.0 intervals)"));
  EXPECT_THAT(c.warnings[1], HasSubstr("2 interval(s) between header stamps differ from the median 0.01 s"));
  EXPECT_THAT(c.warnings[1], HasSubstr("message 21 at 1700000000.704000000 s, 0.014 s after message 20"));
  EXPECT_THAT(c.warnings[2], HasSubstr("message 81 was received 0.002 s before its header stamp"));
  EXPECT_NEAR(c.latency_min_s, -2e-3, 1e-12);
  EXPECT_NEAR(c.latency_max_s, 1e-3, 1e-12);
}

}  // namespace
}  // namespace simucal
