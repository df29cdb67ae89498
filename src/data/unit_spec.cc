#include "src/data/unit_spec.h"

#include <cmath>

#include "src/model/units.h"

namespace simucal {

Site UnitSpec::MakeSite() const {
  CampaignConfig c;
  c.latitude_deg = latitude_deg;
  c.height_m = height_m;
  c.gravity_mps2 = gravity_mps2;
  return c.MakeSite();
}

GaussMarkovBias UnitSpec::BiasInstability() const {
  return {bias_instability_acc_mps2, bias_instability_gyro_radps, bias_tau_s};
}

std::string TargetUnitSuffix(int param) {
  const std::string name = NaturalUnitOf(ParamTable()[param]).name;
  return name == "deg/h" ? "deg_h" : name;
}

}  // namespace simucal
