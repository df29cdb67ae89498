// ReadImuCsv on arbitrary bytes, for both output kinds: as imu.csv.gz when
// they start with the gzip magic, else as imu.csv. A log it returns must
// keep the reader's promises.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include <glog/logging.h>

#include "fuzz/fuzz_util.h"
#include "src/data/io/campaign_io.h"

namespace simucal {
namespace {

void CheckLog(const ImuLog& log, OutputKind kind) {
  CHECK(log.kind == kind);
  CHECK_GE(log.size(), 2u);
  CHECK_EQ(log.v.size(), log.size());
  CHECK_EQ(log.line.size(), log.size());
  for (size_t i = 0; i < log.size(); ++i) {
    CHECK(std::isfinite(log.t[i])) << "sample " << i;
    for (double x : log.v[i]) CHECK(std::isfinite(x)) << "sample " << i;
    if (i > 0) {
      CHECK_GT(log.t[i], log.t[i - 1]) << "sample " << i;
      CHECK_GT(log.line[i], log.line[i - 1]) << "sample " << i;
    }
  }
}

}  // namespace
}  // namespace simucal

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace simucal;
  ScanCsv(data, size);
  const bool gzip = size >= 2 && data[0] == 0x1f && data[1] == 0x8b;
  const std::string path = WriteInput(data, size, gzip ? "imu.csv.gz" : "imu.csv");
  for (OutputKind kind : {OutputKind::kRate, OutputKind::kIncrement}) {
    ReadOrReject([&] { CheckLog(ReadImuCsv(path, kind), kind); });
  }
  return 0;
}
