// ReadTruthJson on arbitrary bytes; the truth it returns must be finite.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include <glog/logging.h>

#include "fuzz/fuzz_util.h"
#include "src/data/io/campaign_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace simucal;
  const std::string path = WriteInput(data, size, "truth.json");
  ReadOrReject([&] {
    for (const auto& [run, rt] : ReadTruthJson(path).runs) {
      for (int i = 0; i < kNumParams; ++i) CHECK(std::isfinite(ParamValue(rt.params, i))) << run;
      for (const auto& [step, l] : rt.attitudes) CHECK(l.allFinite()) << run << " " << step;
    }
  });
  return 0;
}
