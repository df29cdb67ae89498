// Grades of inertial unit: what a unit of each grade typically is (white
// noise, 1-sigma magnitudes of the 21 parameters) and what no working unit
// of the grade is (the plausibility limits). The simulator's presets, the
// default expected magnitudes of the observability judgement (when
// campaign.yaml has no imu.expected) and the verdict's plausibility check
// all read this one table.
//
// The parameters are the deviations from the nominal conversion that the
// navigation software already applies (method.md 1; for raw counts, from
// campaign.yaml imu.nominal), so the magnitudes are those of the residual
// errors, not of the raw sensor.
#pragma once

#include <string>
#include <vector>

#include "src/data/campaign.h"
#include "src/model/extended_params.h"

namespace simucal {

enum class UnitGrade {
  kNavigation,  // FOG / navigation grade: ARW ~0.005 deg/sqrt(h), biases ~0.3 deg/h, 100 ug
  kMems,        // tactical / industrial MEMS: ARW ~0.3 deg/sqrt(h), biases ~200 deg/h, 5 mg
  kConsumer,    // consumer MEMS read in raw counts with a datasheet conversion (e.g. the Xsens log)
};

// "nav", "mems", "consumer".
const char* UnitGradeName(UnitGrade grade);
// The grade of that name; InputError naming the known grades otherwise.
UnitGrade ParseUnitGrade(const std::string& name);

struct GradePreset {
  NoiseSpec noise;                 // typical white noise
  ExpectedMagnitudes magnitudes;   // typical 1-sigma of each parameter group
};

GradePreset GradeDefaults(UnitGrade grade);
// GradeDefaults of the grade called `name` (the simulator's --preset).
GradePreset Preset(const std::string& name);

// The grade a unit's gyro white noise suggests, for the defaults when
// campaign.yaml names none: ARW up to 0.05 deg/sqrt(h) is navigation grade
// (ten times the nav preset: FOGs and the best MEMS), up to 1 deg/sqrt(h)
// MEMS, above it consumer.
UnitGrade InferGrade(double arw_rad_sqrt_s);

// The unit's grade, one rule for the default magnitudes and the verdict:
// campaign.yaml imu.grade, else InferGrade of the white noise used for
// whitening (arw_rad_sqrt_s); source (optional) says which, for the
// reasons: "from imu.grade" or "inferred from the gyro white noise, ...".
UnitGrade GradeOf(const CampaignConfig& config, double arw_rad_sqrt_s, std::string* source = nullptr);

// The grade of one unit measured in several runs, each with its own white
// noise: imu.grade, else the lowest grade any run's noise infers (a guard
// that distrusts MEMS results must not pass a campaign because one run,
// the first say, came out quieter). Navigation grade for no runs.
UnitGrade LowestGradeOf(const CampaignConfig& config, const std::vector<double>& arw_rad_sqrt_s);

// The largest |value| of parameter i (ParamTable() order) a working unit of
// this grade can have: 30 times its typical magnitude (a 30-sigma value of
// a unit the grade describes), capped where no sensor of any grade goes
// (scale factor 0.2, axis angle 0.1 rad, accelerometer bias 3 m/s^2, gyro
// bias 0.35 rad/s = 20 deg/s, all after the nominal conversion). An
// estimate beyond it is a wrong model or wrong input, not a unit.
double PlausibleLimit(UnitGrade grade, int param_index);

// The same for the extended terms (issue 16), per group, SI: 30 times the
// grade's typical magnitude, capped where no sensor goes. Typical gyro
// g-sensitivity: navigation 3 deg/h/g (FOGs and RLGs stay below about
// 1 deg/h/g), MEMS 0.01 (deg/s)/g (tactical MEMS datasheets give
// 0.004-0.01), consumer 0.1 (deg/s)/g (consumer MEMS gyro datasheets, up
// to about 0.1-0.2); cap 1 (deg/s)/g. Typical second-order scale:
// navigation 30 ug/g^2, MEMS 100, consumer 300; cap 1e-3 1/(m/s^2)
// (about 10 mg/g^2). Lever arms and the time offset are not graded: 0.1 m
// and 0.1 s for every grade (kExtBeyondAnyUnit). The observability
// judgement keeps kExtBeyondAnyUnit for the sigmas: a sigma above it is
// of no use for any unit.
double PlausibleExtLimit(UnitGrade grade, ExtGroup group);

}  // namespace simucal
