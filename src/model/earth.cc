#include "src/model/earth.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "src/base/format.h"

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

std::string ImplausibleGravity(double gravity_mps2, double latitude_rad, double height_m) {
  if (std::isnan(latitude_rad)) {
    const double lo = NormalGravity(0.0, std::max(height_m, kMaxUnstatedHeightM)) - kMaxGravityAnomalyMps2;
    const double hi = NormalGravity(0.5 * kPi, std::min(height_m, 0.0)) + kMaxGravityAnomalyMps2;
    if (gravity_mps2 >= lo && gravity_mps2 <= hi) return "";
    char buf[768];
    std::snprintf(buf, sizeof(buf),
                  "%s m/s^2 is a g no site on the Earth's surface has: without a latitude it may lie anywhere in "
                  "%.5f .. %.5f m/s^2 (WGS-84 normal gravity from the equator %.0f m up to the poles, +- %.0f mGal "
                  "of gravity anomaly). A wrong g is not seen in the data: the three accelerometer scale factors "
                  "would absorb it, 1 ppm per mGal. Give the measured local g in m/s^2 (not ft/s^2, not g), or "
                  "site.latitude_deg",
                  FormatShortest(gravity_mps2).c_str(), lo, hi, std::max(height_m, kMaxUnstatedHeightM),
                  kMaxGravityAnomalyMps2 / 1e-5);
    return buf;
  }
  const double normal = NormalGravity(latitude_rad, height_m);
  const bool unstated = height_m == 0.0;
  const double lo = NormalGravity(latitude_rad, unstated ? kMaxUnstatedHeightM : height_m) - kMaxGravityAnomalyMps2;
  const double hi = normal + kMaxGravityAnomalyMps2;
  if (gravity_mps2 >= lo && gravity_mps2 <= hi) return "";
  const double off_mgal = (gravity_mps2 - normal) / 1e-5;
  char unstated_text[128] = "";
  if (unstated) {
    std::snprintf(unstated_text, sizeof(unstated_text),
                  ", and down to a height of %.0f m for height 0, which may be a height left out", kMaxUnstatedHeightM);
  }
  char buf[1024];
  std::snprintf(buf, sizeof(buf),
                "%s m/s^2 is %.0f mGal %s the WGS-84 normal gravity at latitude %.4f deg and height %.0f m "
                "(%.5f m/s^2); a site's g departs from it by its gravity anomaly, at most a few hundred mGal, so "
                "it lies within %.5f .. %.5f m/s^2 (normal gravity +- %.0f mGal%s). A g this far off is not seen "
                "in the data: the three accelerometer scale factors would absorb it, 1 ppm per mGal. Give the "
                "measured local g, or check latitude_deg and height_m, or leave gravity_mps2 out for normal "
                "gravity",
                FormatShortest(gravity_mps2).c_str(), std::abs(off_mgal), off_mgal < 0.0 ? "below" : "above", latitude_rad / kDegToRad,
                height_m, normal, lo, hi, kMaxGravityAnomalyMps2 / 1e-5,
                unstated_text);
  return buf;
}

}  // namespace simucal
