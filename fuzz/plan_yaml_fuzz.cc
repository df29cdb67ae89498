// ReadPlanYaml (with ValidatePlan) on arbitrary bytes; the plan it returns
// must give finite attitudes and turns.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include <glog/logging.h>

#include "fuzz/fuzz_util.h"
#include "src/data/io/campaign_io.h"

namespace simucal {
namespace {

void CheckPlan(const Plan& plan) {
  CHECK(!plan.steps.empty());
  for (const Step& s : plan.steps) {
    CHECK(!s.id.empty());
    CHECK_EQ(plan.Find(s.id), &s - plan.steps.data()) << "duplicate id " << s.id;
    if (s.is_static()) {
      CHECK_LT(std::abs(s.up_b.norm() - 1.0), 1e-9) << s.id;
      CHECK_LT(std::abs(s.north_b.norm() - 1.0), 1e-9) << s.id;
      CHECK(s.Attitude().allFinite()) << s.id;
    } else {
      CHECK(std::isfinite(s.angle_rad)) << s.id;
      CHECK(s.Turn().allFinite()) << s.id;
    }
  }
}

}  // namespace
}  // namespace simucal

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace simucal;
  const std::string path = WriteInput(data, size, "plan.yaml");
  ReadOrReject([&] { CheckPlan(ReadPlanYaml(path)); });
  return 0;
}
