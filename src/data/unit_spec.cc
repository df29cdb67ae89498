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

double GaussMarkovMeanCovariance(double sigma, double tau_s, double a1, double b1, double a2, double b2) {
  auto psi = [tau_s](double x) {
    const double u = std::abs(x);
    return tau_s * u + tau_s * tau_s * std::expm1(-u / tau_s);
  };
  const double integral = psi(b1 - a2) - psi(a1 - a2) - psi(b1 - b2) + psi(a1 - b2);
  return sigma * sigma * integral / ((b1 - a1) * (b2 - a2));
}

std::string TargetUnitSuffix(int param) {
  const std::string name = NaturalUnitOf(ParamTable()[param]).name;
  return name == "deg/h" ? "deg_h" : name;
}

}  // namespace simucal
