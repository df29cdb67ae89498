// ReadSegmentsCsv on arbitrary bytes; the rows it returns must keep the
// reader's promises.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <set>
#include <string>

#include <glog/logging.h>

#include "fuzz/fuzz_util.h"
#include "src/data/io/campaign_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace simucal;
  ScanCsv(data, size);
  const std::string path = WriteInput(data, size, "segments.csv");
  ReadOrReject([&] {
    const Segments segments = ReadSegmentsCsv(path);
    std::set<std::string> steps;
    for (const Segment& s : segments.rows) {
      CHECK(!s.step.empty());
      CHECK(steps.insert(s.step).second) << "duplicate step " << s.step;
      CHECK(std::isfinite(s.t_start) && std::isfinite(s.t_end)) << s.step;
      CHECK_GT(s.t_end, s.t_start) << s.step;
      CHECK_GT(s.line, 0) << s.step;
    }
  });
  return 0;
}
