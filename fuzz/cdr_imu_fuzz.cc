// DecodeCdrImu (ROS 2 bags) on arbitrary bytes, read in place from an
// exact-size copy so that AddressSanitizer sees any read past the end; what
// it accepts must keep the decoder's promises.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include <glog/logging.h>

#include "src/data/io/imu_bag.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace simucal;
  const std::unique_ptr<uint8_t[]> copy(new uint8_t[size]);
  std::copy(data, data + size, copy.get());
  BagImuMessage m;
  std::string frame_id, problem;
  if (DecodeCdrImu(copy.get(), size, &m, &frame_id, &problem)) {
    CHECK(problem.empty()) << problem;
    // 4 header bytes, the stamp, the string's length and bytes with its
    // NUL, 37 float64; at most 7 bytes of alignment before the first and
    // 7 of end padding.
    const size_t least = 4 + 8 + 4 + frame_id.size() + 1 + 37 * 8;
    CHECK_GE(size, least);
    CHECK_LE(size, least + 14);
  } else {
    CHECK(!problem.empty());
  }
  return 0;
}
