// ReadCampaignYaml on arbitrary bytes; the configuration it returns must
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

void CheckConfig(const CampaignConfig& c) {
  CHECK(c.latitude_deg || c.gravity_mps2);
  if (c.latitude_deg) CHECK(std::abs(*c.latitude_deg) <= 90.0);
  if (c.gravity_mps2) CHECK(std::isfinite(*c.gravity_mps2) && *c.gravity_mps2 > 0.0);
  CHECK(std::isfinite(c.height_m));
  CHECK(std::isfinite(c.turntable_accuracy_deg) && c.turntable_accuracy_deg >= 0.0);
  if (c.noise) CHECK(c.noise->arw_deg_sqrt_h >= 0.0 && c.noise->vrw_mps_sqrt_h >= 0.0);
  if (c.nominal) {
    for (const auto* v : {&c.nominal->gyro_offset, &c.nominal->gyro_scale,
                          &c.nominal->acc_offset, &c.nominal->acc_scale}) {
      for (double x : *v) CHECK(std::isfinite(x));
    }
    for (int i = 0; i < 3; ++i) CHECK(c.nominal->gyro_scale[i] != 0 && c.nominal->acc_scale[i] != 0);
  }
  if (c.expected) {
    for (int i = 0; i < kNumParams; ++i) {
      const double m = c.expected->ForParam(i);
      CHECK(std::isfinite(m) && m >= 0.0);
    }
  }
  CHECK(!c.runs.empty());
  for (const std::string& run : c.runs) {
    CHECK(!run.empty() && run != "." && run != ".." && run.find('/') == std::string::npos);
  }
  // The site the model uses must be usable.
  const Site site = c.MakeSite();
  CHECK(std::isfinite(site.latitude_rad) && std::isfinite(site.gravity_mps2));
}

}  // namespace
}  // namespace simucal

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace simucal;
  const std::string path = WriteInput(data, size, "campaign.yaml");
  ReadOrReject([&] { CheckConfig(ReadCampaignYaml(path)); });
  return 0;
}
