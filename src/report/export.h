// Exports of a calibration (one run of REPORT.json) to the formats other
// tools read: a Kalibr-style IMU YAML and a plain matrix-and-vector file.
// Both hold the same model as `simucal apply`: per triad y = A x + b,
// A = diag(1 + k) M (rows of M the unit sensitive axes, method.md (P1)),
// corrected by x = A^-1 (y - b); SI units.
#pragma once

#include <string>
#include <vector>

#include "src/model/params.h"
#include "src/report/report.h"

namespace simucal {

// A = L Q with L lower triangular (positive diagonal) and Q a rotation:
// Gram-Schmidt on the rows of A in the order x, y, z. Kalibr's
// scale-misalignment gyro model is y = M C_gyro_i w + ... with M lower
// triangular, so M = L and C_gyro_i = Q. Throws InputError for a matrix
// that is singular or a mirror (det A <= 0).
void LowerTimesRotation(const Mat3<double>& a, Mat3<double>* l, Mat3<double>* q);

struct KalibrExportOptions {
  std::string rostopic = "/imu0";
  // Sample rate; 0: the run's sample_rate_hz from REPORT.json.
  double update_rate_hz = 0.0;
  // Bias random walks (Kalibr's *_random_walk), which simucal does not
  // estimate: negative means not given and is written as .nan.
  double acc_random_walk = -1.0;   // m/s^3/sqrt(Hz)
  double gyro_random_walk = -1.0;  // rad/s^2/sqrt(Hz)
  // White noise densities in place of the report's whitening noise
  // (negative: the report's).
  double acc_noise_density = -1.0;   // m/s^2/sqrt(Hz)
  double gyro_noise_density = -1.0;  // rad/s/sqrt(Hz)
  // Where given numbers come from (e.g. a NOISE.json), a comment line.
  std::string noise_source;
};

// The Kalibr-style imu.yaml of one run: Kalibr's noise keys, its
// scale-misalignment intrinsics (accelerometers.M, gyroscopes.M, A,
// C_gyro_i) and, under `simucal:`, what Kalibr has no key for (the biases,
// the 21 parameters with sigmas). Numbers with 17 significant digits; a
// comment block says how the models differ. `source` names REPORT.json.
// `missing` (optional) receives what could not be filled (written .nan).
std::string KalibrImuYaml(const RunReport& run, const std::string& source, const KalibrExportOptions& options,
                          std::string* missing);

// The plain-text matrix file of one run: A, A^-1 and b of each triad, the
// equation and units in a header comment; 17 significant digits. With
// units other than SI (counts, deg/s, g ...), a block follows with the
// nominal conversion from raw samples to SI that comes first
// (gyro_nominal_offset, gyro_nominal_scale, acc_nominal_offset,
// acc_nominal_scale: si = (raw - offset) / scale). units may be null
// (a report that records none).
std::string CalibrationMatrixText(const RunReport& run, const std::string& source, const SensorUnits* units);

// The compensation table of a thermal calibration (REPORT.json "thermal",
// issue 17): a CSV row per temperature with the 21 parameters at it,
// p(T) = sum_k dT^k c_k (src/model/thermal.h), each with its 1-sigma from
// the coefficients' covariance, sqrt(g^T C g), g the powers of dT (empty
// where a coefficient's sigma is null); 17 significant digits, SI. The
// header comment names the source, T0 and the degree.
std::string ThermalCompensationCsv(const ThermalReport& thermal, const std::vector<double>& temps_c,
                                   const std::string& source);

}  // namespace simucal
