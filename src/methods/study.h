// The accuracy study of the closed-form methods (issue 3, item 6): the
// relative error of every parameter after iterations 1 and 2 of each
// method against the table's roughness, over a seeded Monte Carlo of
// simulated campaigns, with the analytic prediction (src/methods/analytic_errors.h)
// beside it. Relative error = RMS error over the campaigns / RMS true value
// over the same campaigns (method.md 1).
//
// Trial t of every roughness simulates the campaign seeded from (seed, t):
// the same unit and the same directions of the table's errors, scaled by
// the roughness. Trials run on several threads and are reduced in trial
// order, so results are bit-identical for any thread count.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "src/methods/analytic_errors.h"
#include "src/methods/closed_form.h"
#include "src/sim/simulator.h"

namespace simucal {

struct StudyMethod {
  std::string name;  // sequential, scalar, scalar_programmed
  ClosedFormMethod method = ClosedFormMethod::kSequential;
  bool scalar_programmed = false;
};
// Throws InputError for a name other than the three above.
StudyMethod StudyMethodByName(const std::string& name);

struct AccuracyStudyOptions {
  std::string preset = "nav";  // parameter magnitudes, and the noise with `noise`
  std::vector<double> roughness_deg = {0.25, 0.5, 1.0, 2.0, 3.0};  // per-axis 1-sigma
  std::vector<StudyMethod> methods = {StudyMethodByName("sequential"), StudyMethodByName("scalar"),
                                      StudyMethodByName("scalar_programmed")};
  int trials = 200;  // campaigns per roughness
  bool noise = false;
  uint64_t seed = 1;
  int threads = 2;
  // Plan evaluation (problems/plan_evaluate.h): another plan, unit
  // magnitudes and site than the paper's; the turn duration; stages
  // without input skipped (their parameters have no prediction).
  std::optional<Plan> plan;
  std::optional<ExpectedMagnitudes> magnitudes;
  std::optional<double> latitude_deg;
  double turn_s = 20.0;
  bool skip_stages_without_input = false;
  // Plan evaluation: samples only where no relation gives the error. With
  // simulated_trials > 0 a method whose relations are first order in every
  // parameter of both iterations is never run (its simulated sums stay
  // zero), the others only on the first simulated_trials trials, and a
  // trial that runs no method draws its truth and table without samples
  // (SimulatorOptions::truth_only: the same draws). 0: every method on
  // every trial.
  int simulated_trials = 0;
};

// Throws InputError for options out of range.
void ValidateStudyOptions(const AccuracyStudyOptions& options);

// The campaign of one trial. Noise-free: 50 Hz, 1 s statics, 20 s turns,
// 1 s moves (noise-free results do not depend on the static length); with
// noise the simulator's defaults (100 Hz, 60 s statics, 20 s turns) and the
// preset's noise.
SimulatorOptions StudySimulatorOptions(const AccuracyStudyOptions& options, double roughness_deg, int trial);

// Sums over the campaigns of one roughness and one method.
struct StudyMethodSums {
  // [iteration 0, 1][parameter]: squared simulated error and squared
  // predicted error (or bound) of the composed calibration.
  std::array<std::array<double, kNumParams>, 2> simulated2{}, predicted2{};
  std::array<std::array<Relation, kNumParams>, 2> relation{};
  // Squared change of each parameter by iteration 1 and by iteration 2,
  // simulated and predicted.
  std::array<std::array<double, kNumParams>, 2> change2{}, predicted_change2{};
  int simulated = 0;  // trials in simulated2 and change2 (the others: predicted only)
};

struct StudyRoughness {
  double roughness_deg = 0.0;
  int trials = 0;
  std::array<double, kNumParams> truth2{};  // sum of squared true values, over every trial
  std::vector<StudyMethodSums> methods;     // in options.methods order
};

struct AccuracyStudy {
  AccuracyStudyOptions options;
  std::vector<StudyRoughness> rows;
};

// progress(roughness_deg, done, total) is called from worker threads, serialised.
AccuracyStudy RunAccuracyStudy(const AccuracyStudyOptions& options,
                               const std::function<void(double, int, int)>& progress);

// The readable table: per method, iterations 1 and 2, per parameter group
// (or per parameter), simulated / predicted relative error in % against the
// roughness; then the orders of magnitude by which the second iteration
// changes the estimates less than the first.
std::string FormatAccuracyStudy(const AccuracyStudy& study, bool by_parameter);

// CSV: one row per roughness x method x iteration x parameter:
// roughness_deg,method,iteration,parameter,relation,simulated,predicted,change_orders
// (relative errors as fractions; predicted empty without a relation, the
// bound for relation "bound"; change_orders on the iteration-2 rows).
std::string AccuracyStudyCsv(const AccuracyStudy& study);

}  // namespace simucal
