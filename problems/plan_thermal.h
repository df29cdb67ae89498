// Designing a thermal campaign (issue 17, "Plans"): the predicted 1-sigma
// of the thermal coefficients for a plan run at several temperatures, soaked
// or ramping (plan evaluate --temperatures_c [--ramp_c_per_min]), and the
// smallest number of equally spaced soak temperatures over a range that
// meets 1-sigma targets (plan require --temperatures_c LOW,HIGH).
//
// Both are white-noise predictions, as calibrate --thermal_degree reports
// sigmas: the information of noise-free data at the truth, whitened with
// the unit's ARW and VRW (the bias instability and the knowledge of g,
// which the thermal problems do not model, are left out).
//
// * Soaks: every soak's covariance is the joint CRB of the plan (to first
//   order the same at every temperature), combined as the runs' route
//   combines the runs (FitThermal): what calibrate --thermal_route runs
//   reports.
// * Ramps: a noise-free simulated campaign of the bench, one run a start
//   temperature ramping at its rate (simulate --temperatures_c
//   --ramp_c_per_min), every static and turn at its own mean temperature
//   along the ramp, solved by the joint thermal problem
//   (problems/thermal_joint.h) from the truth: its covariance is what
//   calibrate --thermal_route joint reports. The degree is checked first by
//   calibrate's own check (CheckThermalSupport) on that campaign, whose
//   thermometer has the simulator's noise (0.05 degC), so a swing too small
//   for the degree is refused with calibrate's message.
#pragma once

#include <string>
#include <vector>

#include "problems/plan_evaluate.h"
#include "src/data/unit_spec.h"
#include "src/report/report.h"

namespace simucal {

// Table draws of a ramp prediction's spread (each one joint thermal solve).
constexpr int kThermalTableDraws = 5;

struct ThermalPrediction {
  ThermalReport thermal;  // coefficients with sigmas (values 0), T0, the runs' temperatures
  std::string setting;    // "soaked at -40 10 60 degC", "ramping from -40 degC at 20 degC/min, ..."
  // The temperatures the statics span (soaks: the lowest and highest
  // soak): the range over which the worst sigma of p(T) is given.
  double low_c = 0.0, high_c = 0.0;
  // Ramps: per coefficient (Index order) its largest sigma over
  // table_draws table draws over its smallest (soaks: empty, 1 draw).
  int table_draws = 1;
  std::vector<double> draw_spread;
};

// The soaks' prediction from the plan's joint CRB (SoakCrb) at `degree` (1 .. 3; the caller
// checks that the distinct temperatures support it).
ThermalPrediction PredictSoaks(const RunReport& crb, const std::vector<double>& temperatures_c, int degree);

// Runs starting at start_c[r] and ramping at ramp_c_per_min (one rate for
// every run, or one a run; the simulator's meaning), at `degree` (0: the
// highest the campaign supports), on the table draw of options.seed (the
// set-up attitudes of simulate --seed); the same on table_draws - 1 further
// draws (seed + 1, ...) for the sigmas' spread over the table. InputError
// where the temperatures cannot support the degree, with calibrate's reason.
ThermalPrediction PredictRamps(const BenchSettings& bench, const UnitSpec& unit, const EvaluateOptions& options,
                               const std::vector<double>& start_c, const std::vector<double>& ramp_c_per_min,
                               int degree, int table_draws = kThermalTableDraws);

// The sample temperatures of a range at which p(T)'s sigma is checked.
constexpr int kThermalCheckPoints = 201;

// The worst sigma of p(T) / its target over the targeted parameters and
// kThermalCheckPoints temperatures evenly over [low_c, high_c]: the ratio
// (infinite where a coefficient has no sigma), the parameter, the
// temperature, and for an infinite ratio the reason.
struct ThermalTargetCheck {
  double ratio = 0.0;
  int param = -1;
  double at_c = 0.0;
  std::string reason;
};
ThermalTargetCheck CheckThermalTargets(const ThermalReport& thermal, const TargetSpec& target, double low_c,
                                       double high_c);

// plan require --temperatures_c LOW,HIGH --thermal_degree D: the smallest
// number N (D + 1 .. max_soaks) of soaks equally spaced over the range,
// ends included, whose predicted sigma of every targeted p(T) is within its
// target at every temperature of the range, with the check at N and at
// N - 1 (at D soaks: refused, a degree-D polynomial needs D + 1
// temperatures).
struct TemperatureRequirement {
  double low_c = 0.0, high_c = 0.0;
  int degree = 0;
  int max_soaks = 0;
  bool feasible = false;
  std::string why_not;  // not feasible: the binding parameter at max_soaks
  int soaks = 0;
  ThermalTargetCheck check, fewer;  // at soaks and soaks - 1 (fewer: when soaks - 1 > degree)
  // soaks - 1 evenly over the range that calibrate counts too few distinct
  // temperatures in (PlanThermalResolutionC) for the degree: their number,
  // else -1. Such soak counts are skipped: calibrate refuses them.
  int fewer_distinct = -1;
};
// Soak counts plan require tries at most: each soak is one run of the whole plan.
constexpr int kMaxThermalSoaks = 50;
TemperatureRequirement RequireTemperatures(const RunReport& crb, const TargetSpec& target, double low_c,
                                           double high_c, int degree, int max_soaks = kMaxThermalSoaks);

// The temperature resolution of the plans: that of calibrate
// (ThermalResolutionC) for the simulator's thermometer
// (SimulatorOptions::thermometer_noise_c, 0.05 degC: 0.25 degC), the one
// plan evaluate --ramp_c_per_min simulates. Planned temperatures closer than
// this are one temperature to calibrate.
double PlanThermalResolutionC();
// The messages' words for it: "temperatures within 0.25 degC count as one,
// as calibrate counts them for a thermometer of 0.05 degC noise".
std::string PlanThermalResolutionNote();

// n temperatures evenly over [low_c, high_c], ends included (n >= 2).
std::vector<double> EvenTemperatures(double low_c, double high_c, int n);

// The readable tables: every coefficient's predicted sigma in natural
// units per degC^k and the worst sigma of p(T) over the range; the answer
// of plan require with its two checks.
std::string FormatThermalPrediction(const ThermalPrediction& prediction);
// bench_flags: the bench as plan evaluate's flags, for the check lines.
std::string FormatTemperatureRequirement(const TemperatureRequirement& requirement, const TargetSpec& target,
                                         const std::string& bench_flags = "");

}  // namespace simucal
