#include "src/data/grade.h"

#include <algorithm>
#include <cstdio>

#include "src/base/enum_names.h"
#include "src/base/error.h"
#include "src/model/earth.h"

namespace simucal {

namespace {

constexpr double kArcsec = kDegToRad / 3600.0;
constexpr double kDegPerHour = kDegToRad / 3600.0;
constexpr const char* kGradeNames[] = {"nav", "mems", "consumer"};  // UnitGrade order

}  // namespace

const char* UnitGradeName(UnitGrade grade) { return EnumName(grade, kGradeNames); }

UnitGrade ParseUnitGrade(const std::string& name) {
  UnitGrade grade;
  if (!EnumFromName(name, kGradeNames, &grade)) {
    throw InputError("unknown grade '" + name + "' (known: nav, mems, consumer)");
  }
  return grade;
}

GradePreset GradeDefaults(UnitGrade grade) {
  // Per grade: white noise {ARW deg/sqrt(h), VRW m/s/sqrt(h)}, then the
  // magnitudes {acc bias m/s^2, acc scale, acc angle rad, gyro bias rad/s,
  // gyro scale, gyro angle rad}, in UnitGrade order.
  static const GradePreset kPresets[] = {
      // navigation grade (the simulator's nav preset, issue 2's table)
      {{0.005, 0.01}, {1e-3, 3e-4, 30 * kArcsec, 0.3 * kDegPerHour, 1e-4, 15 * kArcsec}},
      // MEMS (the simulator's mems preset)
      {{0.3, 0.1}, {0.05, 5e-3, 0.3 * kDegToRad, 200 * kDegPerHour, 5e-3, 0.3 * kDegToRad}},
      // consumer: the Xsens log of shared/datasets read with its datasheet
      // counts, offsets a few hundred counts off (about 1 m/s^2, a few
      // deg/s), scale factors and axes off by a few tenths of a percent
      {{2.0, 0.05}, {0.5, 1e-2, 0.5 * kDegToRad, 3.0 * kDegToRad, 1e-2, 0.5 * kDegToRad}},
  };
  return kPresets[static_cast<int>(grade)];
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

UnitGrade GradeOf(const CampaignConfig& config, double arw_rad_sqrt_s, std::string* source) {
  if (config.grade) {
    if (source != nullptr) *source = "from imu.grade";
    return *config.grade;
  }
  if (source != nullptr) {
    char buf[160];
    std::snprintf(buf, sizeof(buf), "inferred from the gyro white noise, ARW %.3g deg/sqrt(h); imu.grade sets it",
                  arw_rad_sqrt_s * 60.0 / kDegToRad);
    *source = buf;
  }
  return InferGrade(arw_rad_sqrt_s);
}

UnitGrade LowestGradeOf(const CampaignConfig& config, const std::vector<double>& arw_rad_sqrt_s) {
  if (config.grade) return *config.grade;
  UnitGrade lowest = UnitGrade::kNavigation;  // UnitGrade runs from the best grade to the lowest
  for (double arw : arw_rad_sqrt_s) lowest = std::max(lowest, InferGrade(arw));
  return lowest;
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


double PlausibleExtLimit(UnitGrade grade, ExtGroup group) {
  constexpr double kG = kStandardGravityMps2;        // m/s^2 per g, for the datasheets' units
  constexpr double kDegPerSecond = kDegToRad;        // rad/s per deg/s
  constexpr double kMicroG = 1e-6 * kG;              // m/s^2 per ug
  // Typical magnitudes per grade (UnitGrade order), SI, of the two graded groups.
  constexpr double kTypicalGSens[] = {3.0 * kDegPerHour / kG, 0.01 * kDegPerSecond / kG,
                                      0.1 * kDegPerSecond / kG};
  constexpr double kTypicalK2[] = {30.0 * kMicroG / (kG * kG), 100.0 * kMicroG / (kG * kG),
                                   300.0 * kMicroG / (kG * kG)};
  const int g = static_cast<int>(grade);
  switch (group) {
    case ExtGroup::kGyroGSens:
      return std::min(30.0 * kTypicalGSens[g], 1.0 * kDegPerSecond / kG);
    case ExtGroup::kAccK2:
      return std::min(30.0 * kTypicalK2[g], 1e-3);
    case ExtGroup::kAccLever:
    case ExtGroup::kTimeOffset:
      break;
  }
  return kExtBeyondAnyUnit[static_cast<int>(group)];
}

}  // namespace simucal
