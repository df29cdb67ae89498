// Natural units for people, at the edges only (SI inside): micro-g for
// accelerometer biases, ppm for scale factors, arcsec for angles, deg/h for
// gyro biases.
#pragma once

#include "src/model/earth.h"
#include "src/model/extended_params.h"
#include "src/model/params.h"

namespace simucal {

struct NaturalUnit {
  const char* name;
  double per_si;  // natural value = SI value * per_si
};

inline NaturalUnit NaturalUnitOf(const ParamInfo& info) {
  switch (info.field) {
    case Field::kBias:
      return info.sensor == Sensor::kAcc ? NaturalUnit{"ug", 1.0 / (1e-6 * kStandardGravityMps2)}
                                         : NaturalUnit{"deg/h", 3600.0 / kDegToRad};
    case Field::kScale:
      return {"ppm", 1e6};
    case Field::kMisalign:
      break;
  }
  return {"arcsec", 3600.0 / kDegToRad};
}

// The extended terms (issue 16): g-sensitivity in deg/h per g, second-order
// scale in ug/g^2, lever arms in mm, time offset in ms.
inline NaturalUnit NaturalUnitOf(ExtGroup g) {
  switch (g) {
    case ExtGroup::kGyroGSens:
      return {"dph/g", 3600.0 / kDegToRad * kStandardGravityMps2};
    case ExtGroup::kAccK2:
      return {"ug/g2", 1e6 * kStandardGravityMps2};
    case ExtGroup::kAccLever:
      return {"mm", 1e3};
    case ExtGroup::kTimeOffset:
      break;
  }
  return {"ms", 1e3};
}

inline const char* SiUnitOf(const ParamInfo& info) {
  switch (info.field) {
    case Field::kBias:
      return info.sensor == Sensor::kAcc ? "m/s^2" : "rad/s";
    case Field::kScale:
      return "1";
    case Field::kMisalign:
      break;
  }
  return "rad";
}

}  // namespace simucal
