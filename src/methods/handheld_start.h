// The start of a handheld refit (issue 18): closed-form first guesses, so
// that the joint solve begins near its solution instead of at the nominal
// conversion (on the Xsens log of imu_tk: accelerometer biases of 1 m/s^2,
// axis angles of 1-2 degrees, which the nominal start left to 85 solver
// iterations and 3 re-integrations of the motions).
//
//   1. The accelerometer triad: the scalar relation (P12) of every static,
//      |A^-1 (y - b)| = g linearised about the current estimate (ScalarRow
//      with the measured direction), solved and composed, four times.
//   2. The gyro biases: the mean of the statics' mean rates weighted by
//      their durations (with Earth rate in the model that mean holds some of
//      it: the start keeps zero biases then, the motions use the mean).
//   3. The gyro scale factors and angles: each motion carries the measured
//      up of the static before it to the static after it; with the motion's
//      integrated body rotation B and the sensitivity S = sum_k B_k D(v_k)
//      (stage 4's, B_k the body factor at the middle of sample k), the up
//      after is u_b = B^T u_a - B^T [u_a]x S theta to first order in the
//      residual gyro model theta. Least squares over the motions, composed,
//      twice (each integrates the motions again, and once more for step 4).
//   4. The attitudes: up from the corrected accelerometer mean, north from
//      the previous static carried through the motion by the corrected
//      gyros (the first static's azimuth is arbitrary: the yaw gauge or
//      Earth rate fixes it), as before.
#pragma once

#include <vector>

#include "src/data/measurements.h"
#include "src/model/earth.h"
#include "src/model/params.h"

namespace simucal {

struct HandheldStart {
  Params params;
  std::vector<Mat3<double>> attitudes;  // one per static, L = C_b^n
};

// m: the statics and the motions between them (ExtractHandheld), at least
// nine statics. model_earth_rate: whether the joint problem models Earth
// rate (then the gyro biases start at zero). A step whose least squares
// is rank-deficient (statics in too few attitudes, motions about too few
// axes) is left out: its parameters stay nominal.
HandheldStart StartHandheld(const RunMeasurements& m, const Site& site, bool model_earth_rate);

}  // namespace simucal
