// The thermal calibration of a campaign (issue 17): the runs, soaked at
// different temperatures, share each parameter's polynomial in temperature
// (src/model/thermal.h), estimated jointly from all of them with its full
// covariance.
//
// Every run is first calibrated by its own joint problem (its attitudes
// are its own); its 21 estimates p_r with their full covariance C_r are
// then the run's measurement of the parameters at its temperature T_r,
//   p_r = sum_k dT_r^k c_k + e_r,   e_r ~ N(0, C_r),   dT_r = T_r - T0,
// and the coefficients c_0 (the values at T0), c_1, ... are the weighted
// least-squares solution over the runs (rows whitened by C_r^-1/2, the
// covariance and the undetermined directions from the same SVD as the joint
// problem's, problems/jacobian_covariance.h). Because each run's attitudes
// and turn links touch no other run, eliminating them (the Schur
// complement) leaves exactly this: to first order it is the one problem
// over all runs' measurements with shared coefficients, and its
// chi-square is the likelihood-ratio statistic of the degree. The
// accelerometer parameters are taken at the accelerometers' temperature,
// the gyros' at the gyros' (temp_acc_c, temp_gyro_c; one thermometer: the
// same). A run's temperature is the dt-weighted mean of its statics'
// (the statics carry the parameters' information; a drift inside a run is
// reported, not modelled).
#pragma once

#include <string>
#include <vector>

#include "src/data/io/campaign_io.h"
#include "src/data/measurements.h"
#include "src/model/thermal.h"
#include "src/report/report.h"

namespace simucal {

struct ThermalOptions {
  int degree = 0;            // 0: no thermal model; 1 .. kMaxThermalDegree
  bool auto_degree = false;  // choose 0 .. the supported degree by likelihood-ratio tests
  std::string flag = "--thermal_degree";  // names the request in messages
};

// "0", "1", "2", "3" or "auto" (calibrate --thermal_degree, the Python
// module's thermal_degree) into options; InputError naming `flag` otherwise.
void ParseThermalDegree(const std::string& text, const std::string& flag, ThermalOptions* options);

// Two run temperatures closer than this many times the thermometer's
// sample noise (or 0.01 degC) are one temperature; a campaign whose runs
// span no more is at a constant temperature.
constexpr double kThermalResolutionNoise = 5.0;
constexpr double kThermalResolutionFloorC = 0.01;
// --thermal_degree auto keeps a degree when its likelihood-ratio test
// against the degree below has an upper-tail probability below this.
constexpr double kThermalDegreeTestP = 1e-3;

// The thermometer noise of a log (1-sigma of one sample, degC), from the
// differences of consecutive samples (robust: 1.4826 times their median
// absolute value over sqrt 2); 0 without a temperature column.
double ThermometerNoiseC(const ImuLog& log);

// The refusals, before any run is calibrated: a run without a temperature
// (no column, no campaign.yaml temperature_c), a campaign at a constant
// temperature, a degree its distinct temperatures cannot support, each an
// InputError naming the run's log or the campaign and the degree the
// campaign supports. Returns the highest degree the temperatures support
// (at most kMaxThermalDegree).
int CheckThermalSupport(const Campaign& campaign, const std::vector<const RunData*>& runs,
                        const ThermalOptions& options);

// The temperature a run's parameters are taken at: its statics' mean
// (measurements), else campaign.yaml's temperature_c.
ThermalRunTemperature RunTemperatureOf(const Campaign& campaign, const RunData& run, const RunMeasurements& m);

// The weighted least-squares polynomials of one degree over the runs'
// reports (each with its correlation: the joint method) at their
// temperatures, T0 = ThermalReferenceC of the runs' mean temperatures.
ThermalReport FitThermal(const std::vector<RunReport>& runs, const std::vector<ThermalRunTemperature>& temps,
                         int degree);

// FitThermal at options.degree, or with auto_degree at the highest degree
// up to max_degree whose likelihood-ratio test against the one below is
// significant (kThermalDegreeTestP; 0 when none is).
ThermalReport CalibrateThermal(const std::vector<RunReport>& runs, const std::vector<ThermalRunTemperature>& temps,
                               const ThermalOptions& options, int max_degree);

// The console table: every coefficient in natural units per degC^k with
// its sigma, and against the truth's polynomials when given.
std::string FormatThermal(const ThermalReport& thermal, const ThermalParams* truth);

}  // namespace simucal
