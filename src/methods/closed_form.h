// The paper's closed-form calibration (method.md section 5): the
// sequential vector method (stages 1-4), the scalar method for the
// accelerometers (with stages 3-4 for the gyros), and their iterations.
//
// Every stage works on data already corrected by the composed estimate of
// the previous iterations and returns a residual model; iteration k's
// result is the residual model of the data corrected by iterations
// 1..k-1, and the final parameters are their exact composition (5.6).
//
// Which statics a stage uses is decided by programmed geometry, not ids:
// stages 1 and 3 the up/down set-up statics (up = +-E_p within 1 deg),
// stage 2 the symmetric-pair set-up statics, the scalar method the
// set-up statics of both kinds; stage 4 the statics around each turn.
// Statics that belong to a rotation series (next to a turn) join the
// direct stages only with `series_in_direct`.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "src/model/earth.h"
#include "src/data/measurements.h"
#include "src/plan/plan.h"

namespace simucal {

enum class ClosedFormMethod { kSequential, kScalar };
const char* ClosedFormMethodName(ClosedFormMethod method);

struct ClosedFormOptions {
  int iterations = 2;
  // Scalar method: every static of the campaign instead of the set-ups.
  bool scalar_all_statics = false;
  // Scalar method: coefficients from the programmed attitudes instead of
  // the accelerometers' own measured direction.
  bool scalar_programmed = false;
  // Stages 3-4: north from the programmed azimuth instead of the gyros'
  // Earth-rate reading (for units whose gyros cannot sense Earth rate).
  bool programmed_azimuth = false;
  // The statics of the rotation series join stages 1 and 3 (and scalar).
  bool series_in_direct = false;
  // A stage whose input the plan lacks (stage 2 without the symmetric
  // pairs, stage 4 without turns or with too few) leaves its parameters at
  // zero instead of throwing; ClosedFormGaps names them (plan evaluation).
  bool skip_stages_without_input = false;
  // Stage 4's per-sample rotations by ExpSO3Small instead of ExpSO3: the
  // same estimates to rounding (1e-15 of the turns' increments), for
  // trials whose numbers are not printed to their last digit (consistency,
  // issue 18); calibrate keeps ExpSO3, byte for byte.
  bool series_rotations = false;
};

// Whether two options run the same stages on the same statics, i.e. agree
// in everything but the number of iterations (so that the first iteration
// of one is the first of the other). Keep it in step with the fields above.
inline bool SameIterationOptions(const ClosedFormOptions& a, const ClosedFormOptions& b) {
  return a.scalar_all_statics == b.scalar_all_statics && a.scalar_programmed == b.scalar_programmed &&
         a.programmed_azimuth == b.programmed_azimuth && a.series_in_direct == b.series_in_direct &&
         a.skip_stages_without_input == b.skip_stages_without_input && a.series_rotations == b.series_rotations;
}

struct ClosedFormResult {
  Params parameters;             // composition of all iterations
  std::vector<Params> iterations;  // residual model found by each iteration
};

// Runs `options.iterations` iterations of a method on one run's raw
// measurements. Throws InputError when the plan lacks what a stage needs.
ClosedFormResult CalibrateClosedForm(ClosedFormMethod method, const RunMeasurements& raw,
                                     const Plan& plan, const Site& site,
                                     const ClosedFormOptions& options);

// Per parameter, why the method cannot estimate it on this data and plan
// (the stage's own message: the missing statics or turns), empty where it
// can. Stages that fail leave later stages running, as with
// skip_stages_without_input.
std::array<std::string, kNumParams> ClosedFormGaps(ClosedFormMethod method, const RunMeasurements& data,
                                                   const Plan& plan, const Site& site,
                                                   const ClosedFormOptions& options);

// The data corrected by a calibration: static means x = A^-1 (y - b),
// turn increments A^-1 (dy - b dt).
RunMeasurements ApplyCalibration(const RunMeasurements& raw, const Params& calibration);

// One iteration of a method on (corrected) data: the residual model.
// `iteration` counts from 1 (the north of stage 3 comes from the gyros
// from the second iteration on, method.md 5.5a).
Params ClosedFormIteration(ClosedFormMethod method, const RunMeasurements& data, const Plan& plan,
                           const Site& site, const ClosedFormOptions& options, int iteration);

// The stages, each using the ones before it (exposed for tests and for the
// analytic error relations).

// The axes of the three symmetric pairs: 0 = (x', y'), 1 = (x', z'),
// 2 = (y', z').
inline constexpr int kPairAxes[3][2] = {{0, 1}, {0, 2}, {1, 2}};

struct StaticSelection {
  // For axis p: the statics (indices into RunMeasurements::statics) with up
  // +E_p and -E_p.
  std::vector<int> up[3], down[3];
  // Symmetric pairs: index k holds the statics of the axes kPairAxes[k].
  std::vector<int> pair[3];
  // Every static the scalar method uses.
  std::vector<int> scalar;
};
StaticSelection SelectStatics(const RunMeasurements& data, const Plan& plan,
                              const ClosedFormOptions& options);

// Stage 1: accelerometer biases and scale factors by (P4) with cos phi from
// the measured vertical. Fills acc.bias and acc.scale.
void Stage1AccBiasScale(const RunMeasurements& data, const StaticSelection& sel, const Site& site,
                        Triad* acc);
// Stage 2: accelerometer angles by (P10) from stage-1-corrected readings.
void Stage2AccAngles(const RunMeasurements& data, const StaticSelection& sel, const Site& site,
                     Triad* acc);
// Stage 2's last step: the accelerometer angles (misalign, xy, xz, yz zero)
// from the angles theta_k between the axes of the pairs kPairAxes[k], by
//   theta_x'y' = pi/2 - a_yx,   theta_x'z' = pi/2 - a_zx,
//   cos theta_y'z' = sin a_yx sin a_zx + cos a_yx cos a_zx sin a_zy.
Eigen::Matrix<double, 6, 1> AccAnglesFromPairAngles(const Vec3<double>& theta_rad);
// The scalar method's unknowns X = (kA_x, kA_y, kA_z, a_yx, a_zx, a_zy,
// dw_x, dw_y, dw_z) and its row (P12) for an up direction u:
//   h(u) = (u1^2, u2^2, u3^2, u1 u2, u1 u3, u2 u3, u1/g, u2/g, u3/g),
// dz = (|w|^2 - g^2) / (2 g^2) = h(u) X to first order.
Eigen::Matrix<double, 1, 9> ScalarRow(const Vec3<double>& u, double g);
Eigen::Matrix<double, 9, 1> ScalarVector(const Triad& acc);
Triad TriadFromScalar(const Eigen::Matrix<double, 9, 1>& x);

// Stage 4's unknowns theta = (kG_x, kG_y, kG_z, gam_xy, gam_xz, gam_yx,
// gam_yz, gam_zx, gam_zy) and the first-order change of the gyro reading of
// a body rate (or increment) v: D(v) theta (method.md (P1)).
Eigen::Matrix<double, 3, 9> GyroSensitivity(const Vec3<double>& v);
// *sum += m D(v), the same numbers as m * GyroSensitivity(v) without the
// products with its zeros (stage 4 does this once per turn sample).
void AddTimesGyroSensitivity(const Mat3<double>& m, const Vec3<double>& v, Eigen::Matrix<double, 3, 9>* sum);

// Scalar method (P12)-(P13): all nine accelerometer parameters.
void ScalarAcc(const RunMeasurements& data, const StaticSelection& sel, const Plan& plan,
               const Site& site, bool programmed, Triad* acc);
// Stage 3: gyro biases by the vector method with TRIAD alignment.
void Stage3GyroBias(const RunMeasurements& data, const StaticSelection& sel, const Plan& plan,
                    const Site& site, const Triad& acc, bool gyro_north, Triad* gyro);
// Stage 4: gyro scale factors and angles by the indirect method.
void Stage4GyroIndirect(const RunMeasurements& data, const Plan& plan, const Site& site,
                        const Triad& acc, bool gyro_north, Triad* gyro);

}  // namespace simucal
