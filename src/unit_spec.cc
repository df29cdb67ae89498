#include "src/unit_spec.h"

#include <cmath>

#include "src/units.h"

namespace simucal {

Site UnitSpec::MakeSite() const {
  CampaignConfig c;
  c.latitude_deg = latitude_deg;
  c.height_m = height_m;
  c.gravity_mps2 = gravity_mps2;
  return c.MakeSite();
}

double EffectiveDensity(double rw, double instability, double tau_s, double duration_s) {
  if (instability <= 0.0) return rw;
  const double r = tau_s / duration_s;
  const double var_gm = 2.0 * instability * instability * r * (1.0 - r * (1.0 - std::exp(-1.0 / r)));
  return std::sqrt(rw * rw + duration_s * var_gm);
}

std::string TargetUnitSuffix(int param) {
  const std::string name = NaturalUnitOf(ParamTable()[param]).name;
  return name == "deg/h" ? "deg_h" : name;
}

}  // namespace simucal
