// Raw sensor units (contract.md campaign.yaml imu.gyro_unit, acc_unit,
// nominal): the conversion of a log to SI, and plausibility checks that
// catch a wrong unit early with a hint. The calibration then estimates the
// deviations from the nominal conversion.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "src/data/campaign.h"
#include "src/data/measurements.h"
#include "src/model/params.h"

namespace simucal {

// The unit names (rate spelling, and the spelling times seconds for
// output: increment, nullptr where there is none), in the order messages
// list them: gyros rad/s, deg/s, deg/h, counts; accelerometers m/s^2, g,
// counts.
struct UnitName {
  const char* name;
  const char* increment;
};
const std::vector<UnitName>& GyroUnitNames();
const std::vector<UnitName>& AccUnitNames();

// The conversion of one sample between the log's units and SI, both ways
// (the step ConvertLogToSi / ConvertLogFromSi apply to every sample;
// streaming readers apply it per sample).
class SiConversion {
 public:
  SiConversion(const SensorUnits& units, OutputKind kind);
  // True when the log is in SI already (rad/s, m/s^2 and their increments).
  bool identity() const { return identity_; }
  // v in the file's units to SI in place; dt_s the sample's interval (used
  // for increments in counts, whose offset accrues over it).
  void Apply(double dt_s, std::array<double, 6>* v) const { Convert(true, dt_s, v); }
  // The inverse: v in SI to the file's units.
  void Unapply(double dt_s, std::array<double, 6>* v) const { Convert(false, dt_s, v); }

 private:
  void Convert(bool to_si, double dt_s, std::array<double, 6>* v) const;
  bool identity_ = true, increment_ = false, gyro_counts_ = false, acc_counts_ = false;
  double gyro_factor_ = 1.0, acc_factor_ = 1.0;
  NominalConversion nominal_;
};

// Converts every sample in place to SI (rad/s, m/s^2; for increments rad,
// m/s): for counts si = (raw - offset) / scale (increments: (raw - offset
// dt) / scale), deg/s, deg/h and g by their factors. A no-op for SI units.
// The log's own kind (rate or increment) decides the form.
void ConvertLogToSi(const SensorUnits& units, ImuLog* log);
inline void ConvertLogToSi(const CampaignConfig& config, ImuLog* log) { ConvertLogToSi(config.Units(), log); }
// The inverse: SI samples in place to the units (raw = si scale + offset,
// increments raw = si scale + offset dt).
void ConvertLogFromSi(const SensorUnits& units, ImuLog* log);

// Per triad the raw units per SI unit and the raw offset of a rate
// (si = (raw - offset) / scale): the nominal conversion for counts, the
// unit's factor otherwise (deg/s: scale 180/pi, offset 0).
struct AffineConversion {
  std::array<double, 3> gyro_offset, gyro_scale, acc_offset, acc_scale;
};
AffineConversion AffineOf(const SensorUnits& units);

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

// Refuses (InputError naming calibration_path) samples that, converted to
// SI from `units` (the calibration's), show no IMU at work: a median
// specific force of 1 s means outside 0.8 .. 1.25 g, or turns beyond any
// gyro's range (the wrong unit's samples, or SI samples read as counts).
// Called by ApplyCalibration and ApplyThermalCalibration before they
// correct.
void CheckAppliedUnits(const ImuLog& si_log, const SensorUnits& units, const std::string& calibration_path);

// A calibration applied to a log in `units` (raw counts, deg/s, g ... or
// SI), as simucal apply does it: to SI (ConvertLogToSi), corrected
// (CorrectLog, by the log's kind), and with to_input_units back to the
// units (ConvertLogFromSi). The log needs 2 samples or more. With extended
// terms, their inverse too (the CorrectLog above; calibration_path names
// the calibration in its error).
void ApplyCalibration(const Params& calibration, const SensorUnits& units, bool to_input_units, ImuLog* log,
                      const Extended& extended = Extended{}, const std::string& calibration_path = "");

// The same with a thermal calibration (issue 17): each sample corrected
// with the parameters at its own temperature, the gyros' at temp_gyro_c,
// the accelerometers' at temp_acc_c (one thermometer: temp_c for both).
// The log must have its temperature column.
void CorrectLogThermal(const ThermalParams& calibration, OutputKind kind, ImuLog* log);
// calibration_path: named in the refusal of a calibration holding the
// rate term gyro_bias_i_tdot, which needs each sample's temperature rate.
void ApplyThermalCalibration(const ThermalParams& calibration, const SensorUnits& units, bool to_input_units,
                             ImuLog* log, const std::string& calibration_path);

// Whether a specific force of f_mps2 (a static's mean, a log's median of
// 1 s means) reads as g_mps2, the one bound every units check holds it to:
// within 0.8 .. 1.25 g. A unit wrong by a factor (g for m/s^2 is 9.8,
// counts far more) falls outside; noise, a slow turn's centripetal part or
// a site's g do not come near the bound.
inline bool ReadsAsGravity(double f_mps2, double g_mps2) { return f_mps2 > 0.8 * g_mps2 && f_mps2 < 1.25 * g_mps2; }

// Throws InputError with a hint when the statics' specific force is not
// near g (g units? counts?) or a turn integrates to about 180/pi times its
// programmed angle (degrees?). plan may be null (handheld session).
// units: as for CheckPlausibleLogUnits (swapped or repeated sensor data).
void CheckPlausibleUnits(const RunMeasurements& m, const Plan* plan, const Site& site,
                         const std::string& imu_path, const SensorUnits& units = {});

// The same on the whole log, before any segmentation (whose thresholds are
// in SI, so a log in other units finds no statics or none that match the
// plan): the median specific force of 1 s means must be near g, the gyros'
// fastest motion within any gyro's range, and, with a plan that turns, the
// motion they integrate within 1/20 to 20 times the programmed turns (the
// free moves between set-ups add up to a few times them). InputError with
// the hint otherwise. plan may be null (handheld session). units: those
// the log was converted to SI from (campaign.yaml's), for the check that
// the gyro columns do not hold accelerometer data (swapped, or one file
// given twice): read back to raw and through the accelerometers'
// conversion they would give g, at a rest level no gyro has.
void CheckPlausibleLogUnits(const ImuLog& log, const Plan* plan, const Site& site, const std::string& imu_path,
                            const SensorUnits& units = {});

}  // namespace simucal
