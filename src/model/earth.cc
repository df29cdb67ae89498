#include "src/model/earth.h"

#include <cmath>

namespace simucal {

double NormalGravity(double latitude_rad, double height_m) {
  // WGS-84: gamma_e, Somigliana's constant k, first eccentricity squared.
  constexpr double kGammaEquator = 9.7803253359;
  constexpr double kSomigliana = 0.00193185265241;
  constexpr double kE2 = 0.00669437999013;
  constexpr double kFreeAirPerM = 3.086e-6;
  const double s2 = std::sin(latitude_rad) * std::sin(latitude_rad);
  const double g0 = kGammaEquator * (1.0 + kSomigliana * s2) / std::sqrt(1.0 - kE2 * s2);
  return g0 - kFreeAirPerM * height_m;
}

}  // namespace simucal
