#include "src/data/grade.h"

#include <algorithm>

#include "src/base/error.h"
#include "src/model/earth.h"

namespace simucal {

namespace {

constexpr double kArcsec = kDegToRad / 3600.0;
constexpr double kDegPerHour = kDegToRad / 3600.0;

}  // namespace

const char* UnitGradeName(UnitGrade grade) {
  switch (grade) {
    case UnitGrade::kNavigation:
      return "nav";
    case UnitGrade::kMems:
      return "mems";
    case UnitGrade::kConsumer:
      break;
  }
  return "consumer";
}

UnitGrade ParseUnitGrade(const std::string& name) {
  for (UnitGrade g : {UnitGrade::kNavigation, UnitGrade::kMems, UnitGrade::kConsumer}) {
    if (name == UnitGradeName(g)) return g;
  }
  throw InputError("unknown grade '" + name + "' (known: nav, mems, consumer)");
}

GradePreset GradeDefaults(UnitGrade grade) {
  GradePreset p;
  ExpectedMagnitudes& m = p.magnitudes;
  switch (grade) {
    case UnitGrade::kNavigation:
      p.noise.arw_deg_sqrt_h = 0.005;
      p.noise.vrw_mps_sqrt_h = 0.01;
      m.acc_bias_mps2 = 1e-3;
      m.acc_scale = 3e-4;
      m.acc_misalign_rad = 30 * kArcsec;
      m.gyro_bias_radps = 0.3 * kDegPerHour;
      m.gyro_scale = 1e-4;
      m.gyro_misalign_rad = 15 * kArcsec;
      break;
    case UnitGrade::kMems:
      p.noise.arw_deg_sqrt_h = 0.3;
      p.noise.vrw_mps_sqrt_h = 0.1;
      m.acc_bias_mps2 = 0.05;
      m.acc_scale = 5e-3;
      m.acc_misalign_rad = 0.3 * kDegToRad;
      m.gyro_bias_radps = 200 * kDegPerHour;
      m.gyro_scale = 5e-3;
      m.gyro_misalign_rad = 0.3 * kDegToRad;
      break;
    case UnitGrade::kConsumer:
      // The Xsens log of shared/datasets read with its datasheet counts:
      // offsets a few hundred counts off (about 1 m/s^2, a few deg/s),
      // scale factors and axes off by a few tenths of a percent.
      p.noise.arw_deg_sqrt_h = 2.0;
      p.noise.vrw_mps_sqrt_h = 0.05;
      m.acc_bias_mps2 = 0.5;
      m.acc_scale = 1e-2;
      m.acc_misalign_rad = 0.5 * kDegToRad;
      m.gyro_bias_radps = 3.0 * kDegToRad;
      m.gyro_scale = 1e-2;
      m.gyro_misalign_rad = 0.5 * kDegToRad;
      break;
  }
  return p;
}

GradePreset Preset(const std::string& name) {
  try {
    return GradeDefaults(ParseUnitGrade(name));
  } catch (const InputError&) {
    throw InputError("unknown preset '" + name + "' (known: nav, mems, consumer)");
  }
}

UnitGrade InferGrade(double arw_rad_sqrt_s) {
  const double arw_deg_sqrt_h = arw_rad_sqrt_s * 60.0 / kDegToRad;
  if (arw_deg_sqrt_h <= 0.05) return UnitGrade::kNavigation;
  if (arw_deg_sqrt_h <= 1.0) return UnitGrade::kMems;
  return UnitGrade::kConsumer;
}

double PlausibleLimit(UnitGrade grade, int param_index) {
  const ParamInfo& info = ParamTable().at(param_index);
  double cap = 0.0;
  switch (info.field) {
    case Field::kBias:
      cap = info.sensor == Sensor::kAcc ? 3.0 : 0.35;
      break;
    case Field::kScale:
      cap = 0.2;
      break;
    case Field::kMisalign:
      cap = 0.1;
      break;
  }
  return std::min(30.0 * GradeDefaults(grade).magnitudes.ForParam(param_index), cap);
}

}  // namespace simucal
