#include "src/model/thermal.h"

#include <cmath>
#include <numeric>

#include <glog/logging.h>

namespace simucal {

Params ThermalParams::At(double temp_c, double rate_c_per_s) const {
  CHECK(degree >= 0 && degree <= kMaxThermalDegree) << degree;
  const std::array<double, kMaxThermalDegree + 1> powers = ThermalPowers(temp_c - reference_c, degree);
  Params p;
  for (int i = 0; i < kNumParams; ++i) {
    std::array<double, kMaxThermalDegree + 1> c{};
    c[0] = ParamValue(p0, i);
    for (int k = 1; k <= degree; ++k) c[k] = ParamValue(tc[k - 1], i);
    ParamRef(p, i) = ThermalValue(powers, c);
  }
  p.gyro.bias += gyro_bias_tdot * rate_c_per_s;
  return p;
}

const char* ThermalGroupName(ThermalGroup g) {
  static constexpr const char* kNames[] = {"acc_bias",  "acc_scale",  "acc_misalign",
                                           "gyro_bias", "gyro_scale", "gyro_misalign"};
  return kNames[static_cast<int>(g)];
}

ThermalGroup ThermalGroupOf(int param) {
  const ParamInfo& info = ParamTable()[param];
  const int field = static_cast<int>(info.field);  // kBias, kScale, kMisalign
  return kThermalGroups[(info.sensor == Sensor::kAcc ? 0 : 3) + field];
}

ThermalParams ThermalParams::About(double new_reference_c) const {
  const double shift = new_reference_c - reference_c;
  static constexpr double kBinomial[kMaxThermalDegree + 1][kMaxThermalDegree + 1] = {
      {1, 0, 0, 0}, {1, 1, 0, 0}, {1, 2, 1, 0}, {1, 3, 3, 1}};
  ThermalParams out = *this;
  out.reference_c = new_reference_c;
  for (int i = 0; i < kNumParams; ++i) {
    for (int j = 0; j <= degree; ++j) {
      double c = 0.0;
      for (int k = j; k <= degree; ++k) {
        const double ck = k == 0 ? ParamValue(p0, i) : ParamValue(tc[k - 1], i);
        c += kBinomial[k][j] * std::pow(shift, k - j) * ck;
      }
      ParamRef(j == 0 ? out.p0 : out.tc[j - 1], i) = c;
    }
  }
  return out;
}

std::string ThermalCoefficientName(int param, int k) {
  CHECK(k >= 0 && k <= kMaxThermalDegree) << k;
  const std::string name = ParamTable()[param].name;
  return k == 0 ? name : name + "_tc" + std::to_string(k);
}

std::string ThermalTdotName(int axis) {
  CHECK(axis >= 0 && axis < 3) << axis;
  return std::string("gyro_bias_") + "xyz"[axis] + "_tdot";
}

double ThermalReferenceC(const std::vector<double>& temps_c) {
  CHECK(!temps_c.empty());
  return std::round(std::accumulate(temps_c.begin(), temps_c.end(), 0.0) / static_cast<double>(temps_c.size()));
}

}  // namespace simucal
