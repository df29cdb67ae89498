// What the Monte Carlo studies of the joint estimator show (issue 4):
// `simucal consistency` (are the joint sigmas honest, is the joint method
// better than the closed-form ones, how do their iterations approach it)
// and the check of a plan's prediction by simulated campaigns (`simucal
// plan evaluate --monte_carlo N`). The statistics, and their tables and
// CSV in natural units; the trials come from RunJointStudy.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "problems/joint_study.h"
#include "problems/plan_evaluate.h"
#include "src/model/params.h"

namespace simucal {

struct JointStudySummary {
  int trials = 0;
  int closed_form_iterations = 0;  // the trials' sequential and scalar entries
  // The ratio RMS error / mean sigma of a consistent estimator is 1 within
  // 3 / sqrt(2N) (the relative sampling error of an RMS over N is 1/sqrt(2N)).
  double band = 0.0;
  struct Parameter {
    double rms_error = 0.0;   // joint - truth, RMS over the trials, SI
    double mean_sigma = 0.0;  // the joint sigma, mean over the trials, SI
    double ratio = 0.0;       // rms_error / mean_sigma
    bool in_band = true;      // |ratio - 1| <= band
    // RMS of closed-form - truth after rms_iteration iterations, SI.
    double rms_sequential = 0.0, rms_scalar = 0.0;
    // Per closed-form iteration 1..closed_form_iterations: RMS over the
    // trials of (closed-form - joint) / joint sigma.
    std::vector<double> distance_sequential, distance_scalar;
  };
  std::array<Parameter, kNumParams> parameters;
  int outside_band = 0;  // parameters not in_band
  // The extended terms estimated and observable in every trial (the
  // extended model): rms_error, mean_sigma, ratio, in_band as above.
  std::array<Parameter, kNumExtParams> extended;
  std::array<bool, kNumExtParams> extended_present{};
  int extended_outside_band = 0;
  // The mean NEES (e^T C^-1 e over the 21 parameters) of N trials is
  // 21 +- 1.96 sqrt(42 / N) at 95 %.
  double mean_nees = 0.0;
  double nees_band = 0.0;
  double mean_chi_square = 0.0;          // of the fits
  double mean_degrees_of_freedom = 0.0;
  int rms_iteration = 0;  // min(2, closed_form_iterations)
  // Every trial's (joint - truth) / joint sigma, per parameter.
  std::vector<std::array<double, kNumParams>> normalized_errors;
};

// trials non-empty, each with closed_form_iterations closed-form entries.
JointStudySummary SummarizeJointStudy(const std::vector<JointTrial>& trials, int closed_form_iterations);

// The tables of `simucal consistency` (after its header line), natural units.
std::string FormatJointStudySummary(const JointStudySummary& s);

// The same as CSV, "section,parameter,unit,column,value": sections
// consistency, nees, normalized_error (a row per trial and parameter, the
// histograms of `simucal report --consistency_csv`), fit, rms_error,
// convergence_sequential, convergence_scalar.
std::string JointStudySummaryCsv(const JointStudySummary& s);

// A plan's predicted sigmas against the RMS errors of N noisy simulated
// campaigns of its bench and unit: joint, sequential it1/it2, scalar it1/it2.
struct PlanMonteCarlo {
  static constexpr int kColumns = 5;
  static const char* const kColumnNames[kColumns];  // "joint", "sequential it1", ...
  int trials = 0;
  double band = 0.0;  // 3 / sqrt(2N), for the joint column
  struct Cell {
    // The prediction without its knowledge-of-g part (the simulated
    // campaigns know g exactly), SI; NaN when the method was not predicted.
    double predicted = 0.0;
    double rms_error = 0.0;  // SI
    double ratio = 0.0;      // rms_error / predicted
  };
  std::array<std::array<Cell, kColumns>, kNumParams> cells;
  int joint_outside_band = 0;
};

// Simulates `trials` noisy campaigns of the bench and unit (seeded from
// seed, in threads; progress(done, total) from worker threads, serialised)
// and compares them with the evaluation.
PlanMonteCarlo CheckPlanByMonteCarlo(const PlanEvaluation& evaluation, const BenchSettings& bench,
                                     const UnitSpec& unit, int trials, int threads, uint64_t seed,
                                     const std::function<void(int, int)>& progress);

std::string FormatPlanMonteCarlo(const PlanMonteCarlo& mc);

}  // namespace simucal
