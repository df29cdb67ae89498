// REPORT.json (contract.md): per run the final estimate of each of the 21
// parameters (value, sigma where the method gives one, observability), and
// of each extended term modelled, and for iterative methods what each
// iteration found.
#pragma once

#include <array>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "src/data/campaign.h"
#include "src/model/extended_params.h"
#include "src/model/params.h"
#include "src/report/verdict.h"

namespace simucal {

struct ParamEstimate {
  double value = 0.0;
  bool has_sigma = false;           // the method gives a sigma
  std::optional<double> sigma;      // null where rank-deficient
  bool observable = true;
  // Observable, but the attitude priors give most of its information
  // (extension, REPORT.json "weakly_observed": true with the reason).
  bool weakly_observed = false;
  std::string reason;               // why not observable, or why weakly observed
};

// Goodness of fit of a least-squares method (extension of the contract).
struct FitStats {
  double chi_square = 0.0;  // twice the final cost of the whitened problem
  int degrees_of_freedom = 0;
  int residuals = 0;
  std::string noise;  // where the whitening noise came from
  // The white-noise levels used for whitening, SI (0: not known).
  double arw_rad_sqrt_s = 0.0;
  double vrw_mps_sqrt_s = 0.0;
  // What the sigmas cover: white noise only, or with the bias instability
  // (REPORT.json fit.sigma_model; empty: not said).
  std::string sigma_model;
  // What the solver said (empty termination: not recorded): its
  // termination ("CONVERGENCE", "NO_CONVERGENCE", ...), iterations (summed
  // over the solves between re-integrations of the turns), the max-norm of
  // the gradient at the solution, the brief report of the last solve.
  std::string termination;
  int iterations = 0;
  double final_gradient = 0.0;
  std::string solver_report;
};

// One static mean or turn of a joint fit and its residual over its noise
// sigma, per component (extension: the report's residual figure).
struct MeasurementFit {
  std::string id;    // the plan step
  std::string type;  // "static accelerometers", "static gyros", "turn"
  std::array<double, 3> whitened{};
};

// The closed-form estimates after each iteration (composed), per method.
struct IterationTrack {
  std::string method;
  std::vector<Params> composed;  // after 1, 2, ... iterations
};

// What the model selection (issue 16, problems/model_selection.h) decided
// for one group of extended terms.
struct ModelGroupTest {
  std::string group;             // ExtGroupName
  bool observable = false;       // some term of it observable with this plan
  std::string reason;            // when not: the measurement that would observe it
  bool tested = false;           // the likelihood-ratio test ran (auto)
  int dof = 0;                   // its observable terms
  double chi_square_drop = 0.0;  // chi-square without the group minus with it
  double scale = 1.0;            // the misfit scale the drop was divided by
  double p_value = 1.0;
  bool kept = false;             // estimated in the final fit
};

struct RunReport {
  std::string name;
  std::optional<FitStats> fit;
  // May the run be trusted (src/report/verdict.h); REPORT.json fit.verdict,
  // fit.reasons, fit.sigma_scale. The sigmas of `parameters` are already
  // multiplied by sigma_scale.
  std::optional<VerdictResult> verdict;
  std::vector<std::string> notes;  // extension: what the method decided and why
  std::array<ParamEstimate, kNumParams> parameters;
  // The extended terms (contract.md "Extensions"), in the flat layout of
  // src/model/extended_params.h; only the groups in extended_modelled are
  // written, after the 21 in "parameters".
  std::array<ParamEstimate, kNumExtParams> extended_parameters;
  unsigned extended_modelled = 0;
  std::vector<ModelGroupTest> model_tests;  // written as "model_selection"
  std::vector<Params> iterations;  // iterative methods only
  // Extensions, written when present (the joint method fills them):
  double sample_rate_hz = 0.0;  // of the log (0: not recorded)
  // Correlation of the 21 parameters from the joint covariance, row-major
  // in ParamTable() order; NaN where a sigma is null. Empty: none.
  std::vector<double> correlation;
  std::vector<MeasurementFit> residuals;
  // The cross-check: each closed-form method after 1, 2, ... iterations.
  std::vector<IterationTrack> closed_form;

  Params Values() const;
  void SetValues(const Params& p);
  Extended ExtendedValues() const;
  void SetExtendedValues(const Extended& e);  // values and the modelled groups
  // The covariance of the 21 parameters, row-major in ParamTable() order,
  // from the correlation and the sigmas (sigma_i sigma_k rho_ik); NaN
  // where a sigma is null. Empty when there is no correlation.
  std::vector<double> Covariance() const;
};

// Run-to-run statistics of one parameter over a campaign's runs.
struct ParamRunStats {
  double mean = 0.0, std_dev = 0.0, min = 0.0, max = 0.0;
  // With sigmas: the inverse-variance weighted mean and the chi-square of
  // the runs about it, (n - 1) degrees of freedom; `differs` when its
  // upper-tail probability is below 0.1 %: the runs differ beyond their
  // error bars.
  bool has_sigma = false;
  double weighted_mean = 0.0;
  double chi_square = 0.0;
  int degrees_of_freedom = 0;
  double p_value = 1.0;
  bool differs = false;
};

// Extension (issue 17): the thermal model fitted over a campaign's runs
// (problems/thermal_calibration.h), REPORT.json "thermal".
struct ThermalRunTemperature {
  std::string run;
  double gyro_c = 0.0, acc_c = 0.0;  // the temperature each triad's parameters are taken at
  std::string source;                // where it came from
  double statics_span_c = 0.0;       // the range of its statics' temperatures (drift inside the run)
  // The lowest and highest temperature of its statics, either triad (NaN:
  // not known, a report read back or a fit of given temperatures).
  double lowest_c = std::nan(""), highest_c = std::nan("");
  // The temperatures it was calibrated over, [lowest, highest]: both
  // triads', and its statics' extremes where known.
  std::array<double, 2> SpanC() const;
};
// The likelihood-ratio test of a degree against the one below it.
struct ThermalDegreeTest {
  int degree = 0;
  double chi_square = 0.0;  // of the fit at this degree
  int degrees_of_freedom = 0;
  double delta_chi_square = 0.0;  // against degree - 1 (degree >= 1)
  int delta_degrees_of_freedom = 0;
  double p_value = 1.0;  // upper tail of delta_chi_square
};
struct ThermalReport {
  double reference_c = 0.0;  // T0, degC
  int degree = 0;
  bool auto_degree = false;  // chosen by the tests (--thermal_degree auto)
  // Parameter i of ParamTable() and power k (0: the value at T0) at
  // Index(i, k): the coefficient with its sigma (SI per degC^k).
  std::vector<ParamEstimate> coefficients;
  // Correlation of the coefficients, row-major in Index order; NaN where
  // a sigma is null.
  std::vector<double> correlation;
  std::vector<ThermalRunTemperature> runs;
  double chi_square = 0.0;  // the runs' estimates about the polynomials
  int degrees_of_freedom = 0;
  double p_value = 1.0;
  std::vector<ThermalDegreeTest> degree_tests;  // with auto_degree
  std::vector<std::string> notes;
  // How it was estimated: "runs" (the weighted least squares over the runs'
  // estimates) or "joint" (one problem over every static and turn of every
  // run, each at its own temperature).
  std::string route = "runs";
  // The degree of each ThermalGroup when the user (or auto) chose one per
  // group (empty: every group at `degree`); a coefficient above its group's
  // degree is 0 with sigma null ("not modelled").
  std::vector<int> group_degree;
  // With the rate term: gyro_bias_x_tdot, _y, _z (rad/s per degC/s).
  std::vector<ParamEstimate> gyro_bias_tdot;
  // The joint route's solve (the runs' route has none: a linear fit): did
  // Ceres converge, and did the turns settle within the re-integration cap.
  bool converged = true;
  std::string termination;
  int iterations = 0;
  bool relinearization_cap_hit = false;

  // The temperatures the fit was made over, [lowest, highest], read back
  // from REPORT.json "range_c" (absent: CalibratedRangeC takes the runs').
  std::optional<std::array<double, 2>> range_c;

  int Index(int param, int k) const { return param * (degree + 1) + k; }
  // range_c, else the lowest and highest of the runs' temperatures (both
  // triads, and their statics' where known); absent without runs.
  std::optional<std::array<double, 2>> CalibratedRangeC() const;
  // The degree of group g: its own (group_degree), else `degree`.
  int GroupDegree(ThermalGroup g) const { return group_degree.empty() ? degree : group_degree[static_cast<int>(g)]; }
  ThermalParams Values() const;
  // The 1-sigma of parameter `param` at temperature temp_c, from the
  // coefficients' covariance: sqrt(g^T C g), g the powers of T - T0; absent
  // where a coefficient's sigma is null.
  std::optional<double> SigmaAt(int param, double temp_c) const;
};

struct Report {
  std::string method;
  std::string campaign;  // extension: the campaign folder
  // Extension: the worst of the runs' verdicts (REPORT.json "verdict").
  std::optional<Verdict> verdict;
  // Extension: the units of the campaign's samples the calibration was made
  // against ("units": output, gyro_unit, acc_unit and, when given, the
  // nominal conversion); absent in reports written before it was recorded.
  std::optional<SensorUnits> units;
  std::vector<RunReport> runs;
  // Extension: with two runs or more, the spread of the estimates.
  std::optional<std::array<ParamRunStats, kNumParams>> run_to_run;
  // Extension: the pooled refit (scale factors and angles shared by all
  // runs, biases per run), one entry per run.
  std::vector<RunReport> pooled;
  // Extension: the pooled refit's fit, of the whole problem (REPORT.json
  // pooled.fit), its sharing test against the runs' own fits
  // (pooled.fit.sharing) and its verdict (pooled.fit.verdict, reasons,
  // sigma_scale; the sigmas of `pooled` are already multiplied by
  // sigma_scale). Not part of the top-level verdict, the worst of the
  // runs'; calibrate's exit status counts it as a run's.
  std::optional<FitStats> pooled_fit;
  std::optional<SharingEvidence> pooled_sharing;
  std::optional<VerdictResult> pooled_verdict;
  // Extension (issue 17): with calibrate --thermal_degree.
  std::optional<ThermalReport> thermal;

  const RunReport* FindRun(const std::string& name) const;
};

// The run called `name` of a report read from `path`; with name empty the
// only run (InputError when there are several, or no such run).
const RunReport& SelectRun(const Report& report, const std::string& path, const std::string& name);
// Refuses (InputError naming path) a calibration whose verdict is failed,
// the run's or (run null: a thermal calibration) the report's: its numbers
// are not to be trusted, so nothing applies or exports them unless
// `allow` (override: how the caller says so, "--allow_failed"). A run is
// also refused, allowed or not, when its A = diag(1 + k) M is singular (no
// correction exists), and, when its verdict is not failed, when a value is
// beyond what an IMU of any grade has (the file was edited, or holds ppm or
// deg/h where it holds SI).
void RequireNotFailed(const Report& report, const RunReport* run, const std::string& path, bool allow,
                      const std::string& override);

// How far beyond the calibrated temperatures (ThermalReport::
// CalibratedRangeC) a thermal calibration is still used without asking:
// the larger of 5 degC and a tenth of the range. The range's ends are
// means (each soak's statics' mean temperature), and the samples of the
// calibration's own soaks scatter about them by the thermometer's noise and
// the chamber's settling: a margin keeps those, and a neighbouring
// temperature a polynomial barely moves over, from being refused.
constexpr double kThermalMarginC = 5.0;
constexpr double kThermalMarginFraction = 0.1;
double ThermalMarginC(const std::array<double, 2>& range_c);
// Inside the range, the gaps between soaks that no soak tested: the runs'
// temperatures (each run its lowest to highest, either triad) merged, and
// a gap between neighbours wider than kThermalGapFactor times their median
// gap (three neighbours or more) and than twice the margin; each returned
// as its interior, the margin in from either soak. Soaks at 20, 22, 25, 29
// and 85 degC leave 35.5 .. 78.5; evenly spaced soaks leave none. The
// polynomial there is the fit's continuation between two far soaks, which
// nothing tested: the soaks on one side fix a degree their spread cannot
// tell from a higher one (one campaign so chose degree 2 for a cubic unit,
// 25 sigma off at 50 degC).
constexpr double kThermalGapFactor = 3.0;
std::vector<std::array<double, 2>> UntestedThermalGapsC(const ThermalReport& thermal);
// Empty when temp_c is within the calibrated range and its margin (or the
// report records no range) and in no untested gap; else "120 degC is
// outside the temperatures the thermal calibration of PATH was made over,
// -40 .. 60 degC ..." or "50 degC lies between soaks ... 35.5 .. 78.5".
std::string OutsideThermalRange(const ThermalReport& thermal, double temp_c, const std::string& calibration_path);
// Refuses (InputError) a log with a sample whose thermometer (either) is
// outside the calibrated range, naming its column, the first such sample
// (log_path's line; log_path empty: "samples: row N", the Python module's
// array) and how many are, unless `allow` (override: how the caller says
// so, "--allow_extrapolation").
void RequireWithinThermalRange(const ThermalReport& thermal, const ImuLog& log, const std::string& log_path,
                               const std::string& calibration_path, bool allow, const std::string& override);

// The natural unit of every parameter, for tables and figure axes:
// "parameter,sensor,field,unit,per_si,si_unit", a row per parameter.
std::string NaturalUnitsCsv();

// REPORT.json's text; WriteReportJson writes it atomically (no partial
// file on failure).
std::string ReportJsonText(const Report& report);
void WriteReportJson(const Report& report, const std::string& path);
// ReadReportJson parses the file with ParseReportJson; path names the
// text's origin in errors.
Report ReadReportJson(const std::string& path);
Report ParseReportJson(const std::string& text, const std::string& path);

// The readable table of one run on stdout-ready text: natural units, the
// iterations side by side, and the truth with the error when given.
std::string FormatRunTable(const RunReport& run, const Params* truth,
                           const Extended* truth_extended = nullptr);

// The cross-check of methods (the paper's Table 1 layout): the joint value
// with its sigma beside each closed-form value (null: not available) and
// its difference from the joint one in sigma units and in %.
std::string FormatCrossCheck(const RunReport& joint, const Params* sequential, const Params* scalar);

// How the closed-form iterations approach the joint solution: per
// parameter and iteration, (closed-form - joint) / joint sigma. Text table,
// and CSV rows "run,method,iteration,parameter,distance_sigma" appended to csv.
std::string FormatConvergence(const RunReport& joint, const std::vector<IterationTrack>& tracks,
                              std::string* csv);

}  // namespace simucal
