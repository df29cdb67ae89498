// Raw sensor units (contract.md campaign.yaml imu.gyro_unit, acc_unit,
// nominal): the conversion of a log to SI, and plausibility checks that
// catch a wrong unit early with a hint. The calibration then estimates the
// deviations from the nominal conversion.
#pragma once

#include <string>

#include "src/data/campaign.h"
#include "src/data/measurements.h"
#include "src/model/params.h"

namespace simucal {

// Converts every sample in place to SI (rad/s, m/s^2; for increments rad,
// m/s): for counts si = (raw - offset) / scale (increments: (raw - offset
// dt) / scale), deg/s, deg/h and g by their factors. A no-op for SI units.
void ConvertLogToSi(const CampaignConfig& config, ImuLog* log);

// Corrects an SI log with a calibration (simucal apply), per triad with
// y = A x + b, A = diag(1 + k) M:
//   rate:       x = A^-1 (y - b)
//   increment:  integral(x dt) = A^-1 (dy - b dt),  dt = t - t_previous
// (the first sample, which has no interval, uses the next sample's dt).
void CorrectLog(const Params& calibration, OutputKind kind, ImuLog* log);

// The same with the extended terms (src/model/extended_model.h): with none
// modelled exactly the above; otherwise the extended inverse
// (CorrectStretch) over the whole log, taken in overlapping chunks so that
// memory stays that of the log. Gyro and accelerometer samples both come
// out on the accelerometers' time base (the time offset removed). A
// calibration whose inverse does not exist for a sample (a second-order
// scale beyond any unit) is an InputError naming calibration_path.
void CorrectLog(const Params& calibration, const Extended& extended, OutputKind kind, ImuLog* log,
                const std::string& calibration_path);

// Throws InputError with a hint when the statics' specific force is not
// near g (g units? counts?) or a turn integrates to about 180/pi times its
// programmed angle (degrees?). plan may be null (handheld session).
void CheckPlausibleUnits(const RunMeasurements& m, const Plan* plan, const Site& site,
                         const std::string& imu_path);

}  // namespace simucal
