// CDR decoding of sensor_msgs/msg/Imu (ROS 2), by hand: Debian 12 has
// the sqlite3 library but none of ROS 2's serialisation libraries.
//
// The message (rosidl, all members "final", so no member headers):
//   std_msgs/Header header        builtin_interfaces/Time stamp {int32 sec; uint32 nanosec}
//                                 string frame_id
//   geometry_msgs/Quaternion orientation         4 float64
//   float64[9] orientation_covariance
//   geometry_msgs/Vector3 angular_velocity       3 float64
//   float64[9] angular_velocity_covariance
//   geometry_msgs/Vector3 linear_acceleration    3 float64
//   float64[9] linear_acceleration_covariance
// Serialised: a 4-byte encapsulation header {0x00, id, options(2)}, then
// the members in order. A string is a uint32 length counting its
// terminating NUL, then the bytes with the NUL; fixed arrays have no
// length. Every primitive is aligned to its size, counted from the end of
// the encapsulation header, capped at 8 (XCDR1: ids 0 big-endian, 1 little-
// endian) or at 4 (plain XCDR2: ids 6 and 7).
#include <cmath>
#include <cstring>
#include <string>

#include "src/data/io/imu_bag.h"

namespace simucal {

namespace {

class CdrReader {
 public:
  CdrReader(const uint8_t* data, size_t size, bool little_endian, size_t max_align)
      : data_(data), size_(size), little_endian_(little_endian), max_align_(max_align) {}

  bool Align(size_t n) {
    n = n < max_align_ ? n : max_align_;
    const size_t rel = pos_ - kHeader;
    const size_t padded = (rel + n - 1) / n * n;
    return Skip(padded - rel);
  }
  bool Skip(size_t n) {
    if (size_ - pos_ < n) return false;
    pos_ += n;
    return true;
  }
  bool U32(uint32_t* x) {
    uint8_t b[4];
    if (!Align(4) || !Bytes(b, 4)) return false;
    *x = little_endian_ ? (uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 | uint32_t(b[3]) << 24)
                        : (uint32_t(b[3]) | uint32_t(b[2]) << 8 | uint32_t(b[1]) << 16 | uint32_t(b[0]) << 24);
    return true;
  }
  bool F64(double* x) {
    uint8_t b[8];
    if (!Align(8) || !Bytes(b, 8)) return false;
    uint64_t u = 0;
    for (int i = 0; i < 8; ++i) u |= uint64_t(b[little_endian_ ? i : 7 - i]) << (8 * i);
    std::memcpy(x, &u, 8);
    return true;
  }
  bool Bytes(uint8_t* out, size_t n) {
    if (size_ - pos_ < n) return false;
    std::memcpy(out, data_ + pos_, n);
    pos_ += n;
    return true;
  }
  const uint8_t* here() const { return data_ + pos_; }
  size_t pos() const { return pos_; }
  size_t left() const { return size_ - pos_; }

  static constexpr size_t kHeader = 4;

 private:
  const uint8_t* data_;
  size_t size_;
  bool little_endian_;
  size_t max_align_;
  size_t pos_ = kHeader;
};

}  // namespace

bool DecodeCdrImu(const uint8_t* data, size_t size, BagImuMessage* message, std::string* frame_id,
                  std::string* problem) {
  if (size < CdrReader::kHeader) {
    *problem = std::to_string(size) + " bytes, shorter than the CDR encapsulation header";
    return false;
  }
  if (data[0] != 0) {
    *problem = "encapsulation header starts with byte " + std::to_string(data[0]) + ", not 0 (not CDR)";
    return false;
  }
  bool little = false;
  size_t max_align = 8;
  switch (data[1]) {
    case 0: little = false, max_align = 8; break;  // CDR_BE (XCDR1)
    case 1: little = true, max_align = 8; break;   // CDR_LE (XCDR1)
    case 6: little = false, max_align = 4; break;  // PLAIN_CDR2_BE
    case 7: little = true, max_align = 4; break;   // PLAIN_CDR2_LE
    default:
      *problem = "CDR encapsulation id " + std::to_string(data[1]) +
                 " (only plain CDR is read: ids 0 and 1, XCDR1; 6 and 7, XCDR2)";
      return false;
  }
  CdrReader r(data, size, little, max_align);
  const auto truncated = [&](const char* member) {
    *problem = std::string("message of ") + std::to_string(size) + " bytes ends inside " + member +
               " (at byte " + std::to_string(r.pos()) + "): not a sensor_msgs/msg/Imu";
    return false;
  };
  uint32_t sec = 0, nanosec = 0, length = 0;
  if (!r.U32(&sec) || !r.U32(&nanosec)) return truncated("header.stamp");
  if (nanosec >= 1000000000u) {
    *problem = "header.stamp.nanosec " + std::to_string(nanosec) + " is not below 1e9";
    return false;
  }
  message->stamp_ns = int64_t(int32_t(sec)) * 1000000000 + int64_t(nanosec);
  if (!r.U32(&length)) return truncated("header.frame_id");
  if (length == 0 || length > r.left()) {
    *problem = "header.frame_id of length " + std::to_string(length) + " with " + std::to_string(r.left()) +
               " bytes left: not a sensor_msgs/msg/Imu";
    return false;
  }
  const char* text = reinterpret_cast<const char*>(r.here());
  if (text[length - 1] != '\0') {
    *problem = "header.frame_id is not NUL-terminated: not a sensor_msgs/msg/Imu";
    return false;
  }
  frame_id->assign(text, length - 1);
  r.Skip(length);
  double ignored = 0.0;
  for (int i = 0; i < 4 + 9; ++i) {
    if (!r.F64(&ignored)) return truncated("orientation");
  }
  double cov[9];
  for (int i = 0; i < 3; ++i) {
    if (!r.F64(&message->v[i])) return truncated("angular_velocity");
  }
  for (double& c : cov) {
    if (!r.F64(&c)) return truncated("angular_velocity_covariance");
  }
  message->gyro_covariance0 = cov[0];
  for (int i = 3; i < 6; ++i) {
    if (!r.F64(&message->v[i])) return truncated("linear_acceleration");
  }
  for (double& c : cov) {
    if (!r.F64(&c)) return truncated("linear_acceleration_covariance");
  }
  message->acc_covariance0 = cov[0];
  // Serialisers may pad the end to their alignment; more is another type.
  if (r.left() >= 8) {
    *problem = std::to_string(r.left()) + " bytes left after the last member: not a sensor_msgs/msg/Imu";
    return false;
  }
  return true;
}

}  // namespace simucal
