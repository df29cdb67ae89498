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

#include <array>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "src/data/io/campaign_io.h"
#include "problems/thermal_joint.h"
#include "src/data/measurements.h"
#include "src/model/thermal.h"
#include "src/report/report.h"

namespace simucal {

// How the coefficients are estimated: from the runs' estimates (each run
// at one temperature), in one joint problem over every static and turn at
// its own temperature (problems/thermal_joint.h), or auto: joint when some
// run's statics span more than kThermalDriftC or the rate term is asked.
enum class ThermalRoute { kAuto, kRuns, kJoint };
constexpr double kThermalDriftC = 1.0;

struct ThermalOptions {
  int degree = 0;            // 0: no thermal model; 1 .. kMaxThermalDegree (per group: the highest given)
  bool auto_degree = false;  // choose 0 .. the supported degree by likelihood-ratio tests (per group: any auto)
  std::string flag = "--thermal_degree";  // names the request in messages
  std::string text;                       // the request as given ("3", "acc_bias=3,other=1")
  // Per ThermalGroup (the flag named groups): its degree, -1 auto.
  std::optional<std::array<int, kNumThermalGroups>> group_degree;
  ThermalRoute route = ThermalRoute::kAuto;
  bool gyro_bias_tdot = false;  // estimate gyro_bias_i_tdot (joint route)
};

// "0", "1", "2", "3" or "auto" (calibrate --thermal_degree, the Python
// module's thermal_degree), or a degree per group, "acc_bias=3,gyro_bias=auto,
// other=1" (groups of ThermalGroupName; "other" every group not named, else
// 0), into options; InputError naming `flag` otherwise.
void ParseThermalDegree(const std::string& text, const std::string& flag, ThermalOptions* options);
// "auto", "runs" or "joint" (calibrate --thermal_route).
ThermalRoute ParseThermalRoute(const std::string& text, const std::string& flag);

// Two run temperatures closer than this many times the thermometer's
// sample noise (or 0.01 degC) are one temperature; a campaign whose runs
// span no more is at a constant temperature.
constexpr double kThermalResolutionNoise = 5.0;
constexpr double kThermalResolutionFloorC = 0.01;
// That resolution for a thermometer of this sample noise (degC).
double ThermalResolutionC(double thermometer_noise_c);
// How many distinct temperatures calibrate counts among temps_c at that
// resolution: sorted, each new one more than resolution_c above the first
// of the one before. The one rule for calibrate's refusals
// (CheckThermalSupport) and for the plans plan evaluate and plan require
// propose, so that a plan they accept is one calibrate accepts.
int DistinctTemperatures(std::vector<double> temps_c, double resolution_c);
// --thermal_degree auto keeps a degree when its likelihood-ratio test
// against the degree below has an upper-tail probability below this.
constexpr double kThermalDegreeTestP = 1e-3;

// What CheckThermalSupport counted: the resolution and each triad's
// distinct temperatures (their thermometers', temp_gyro_c and temp_acc_c;
// one thermometer: both the same count).
struct ThermalSupport {
  double resolution_c = 0.0;
  int distinct_gyro = 0, distinct_acc = 0;
};

// The refusals, before any run is calibrated (a campaign with a streamed
// run: after its measurements, whose passes sum the thermometers): a run
// without a temperature (no column, no campaign.yaml temperature_c), a
// campaign at a constant temperature, a degree its distinct temperatures
// cannot support, each an InputError naming the run's log or the campaign and the degree the
// campaign supports; with two thermometers the same per triad (a
// thermometer constant over the runs while the other varies is refused by
// its column's name: stuck or unconnected). Returns the highest degree the
// temperatures support (at most kMaxThermalDegree; support, when given,
// receives what was counted). The thermometers (LogTemperature, the
// thermometer noise from the differences of consecutive samples) are each
// log's or, for a streamed run, those of its measurements (measured, one
// per run: RunMeasurements::temperature; empty when no run is streamed).
int CheckThermalSupport(const Campaign& campaign, const std::vector<const RunData*>& runs,
                        const ThermalOptions& options, const std::vector<const RunMeasurements*>& measured = {},
                        ThermalSupport* support = nullptr);

// The temperature a run's parameters are taken at: its statics' mean
// (measurements), else campaign.yaml's temperature_c.
ThermalRunTemperature RunTemperatureOf(const Campaign& campaign, const RunData& run, const RunMeasurements& m);

// The weighted least-squares polynomials of one degree over the runs'
// reports (each with its correlation: the joint method) at their
// temperatures, T0 = ThermalReferenceC of the runs' mean temperatures.
ThermalReport FitThermal(const std::vector<RunReport>& runs, const std::vector<ThermalRunTemperature>& temps,
                         int degree);
// The same with a degree per ThermalGroup: the coefficients above a
// group's degree are not modelled (0, sigma null).
ThermalReport FitThermalGroups(const std::vector<RunReport>& runs, const std::vector<ThermalRunTemperature>& temps,
                               const std::array<int, kNumThermalGroups>& group_degree);

// Per group marked -1 (auto), in group order, the highest degree up to
// max_degree whose likelihood-ratio test against the one below is
// significant, the other auto groups not yet chosen at max_degree; `fit`
// returns the fit at given group degrees. The chosen fit with its tests
// (ThermalDegreeTest::degree counts per group, in the notes).
ThermalReport ChooseGroupDegrees(const std::function<ThermalReport(const std::array<int, kNumThermalGroups>&)>& fit,
                                 std::array<int, kNumThermalGroups> group_degree, int max_degree);

// A run for the joint route: each static's and turn's mean temperature
// (the statics' and turns' own, else the run's from campaign.yaml) and
// temperature rate (the least-squares slope of the thermometer over its
// samples; 0 without a column), and its joint input.
ThermalJointRun ThermalJointRunOf(const Campaign& campaign, const RunData& run, const RunMeasurements& m,
                                  JointInput input);

// The joint route's refusal of the rate term: no static changes
// temperature faster than its rate's noise (soaks), or all change at one
// rate (one ramp: the term is the bias again). InputError naming the campaign.
void CheckThermalRate(const Campaign& campaign, const std::vector<ThermalJointRun>& runs, const ThermalOptions& options);

// The joint route: SolveThermalJoint at options' degree (per group, auto
// by ChooseGroupDegrees or, for the whole model, by the tests of
// CalibrateThermal), T0 and the start from the runs' route at degree 0
// (the run estimates' weighted mean); `temps` the runs' temperatures for
// the report.
ThermalReport CalibrateThermalJoint(const std::vector<ThermalJointRun>& runs, const std::vector<RunReport>& reports,
                                    const std::vector<ThermalRunTemperature>& temps, const ThermalOptions& options,
                                    int max_degree, const JointOptions& joint_options);

// The note of a degree the temperatures leave untested (in thermal's
// notes): a group at degree d >= 1 whose triad has d + 1 distinct
// temperatures only is determined by them exactly, so nothing checks that
// the unit's parameters are polynomials of that degree while the sigmas
// assume they are. Counted on the runs' route from the runs' temperatures
// (at support's resolution), on the joint route as support counted them (a
// drifting run's tenths too). Not a verdict reason: the verdict says
// whether the data contradict the model, and these data cannot.
void NoteUntestedDegree(const ThermalSupport& support, ThermalReport* thermal);

// The note of each gap between soaks that no soak tested
// (UntestedThermalGapsC), where apply, export and the Python module refuse
// temperatures unless told to extrapolate.
void NoteUntestedGaps(ThermalReport* thermal);

// Whether some run's temperature drifts inside it: its statics span more
// than kThermalDriftC.
bool TemperatureDriftsInsideRuns(const std::vector<ThermalRunTemperature>& temps);

// Whether the joint route is used: route joint, or auto with some run
// drifting (TemperatureDriftsInsideRuns) or the rate term asked.
bool UseThermalJoint(const ThermalOptions& options, const std::vector<ThermalRunTemperature>& temps);

// FitThermal at options.degree, or with auto_degree at the highest degree
// up to max_degree whose likelihood-ratio test against the one below is
// significant (kThermalDegreeTestP; 0 when none is).
ThermalReport CalibrateThermal(const std::vector<RunReport>& runs, const std::vector<ThermalRunTemperature>& temps,
                               const ThermalOptions& options, int max_degree);

// The console table: every coefficient in natural units per degC^k with
// its sigma, and against the truth's polynomials when given.
std::string FormatThermal(const ThermalReport& thermal, const ThermalParams* truth);

}  // namespace simucal
