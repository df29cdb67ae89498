// The inverse problem (issue: designing a campaign, item 2): for target
// 1-sigma accuracies, the largest table roughness, the shortest statics
// and the range of turn durations with which a plan meets them, per
// method, each with the constraint that binds it. Every answer comes from
// the forward prediction (problems/plan_evaluate.h), searched:
//
// 1. roughness: the largest value of a grid at which roughness and the
//    knowledge of g alone use at most half of every target's variance (the
//    other half is left to the noise), with grid_cf_trials table draws;
// 2. statics: at that roughness and the given turns, the shortest static
//    duration that meets every target, by bisection to 1e-3 and rounded up
//    to three significant digits, on exactly what plan evaluate computes
//    there (the same parts, ClosedFormParts, with the same options): plan
//    evaluate at the answer meets the targets and at 5 % shorter misses
//    them, and both are printed (`check`, `shorter`);
// 3. turns: at those statics, the shortest and the longest turn that still
//    meet (turn noise grows as ARW sqrt(T); for the joint method a turn
//    also measures the gyro biases, so shorter turns can miss). Closed
//    form: the noise model and table part of the given turns, the noise of
//    each duration (the model's dependence on the turn duration, Earth
//    rate during the turn, is of order Omega T, 1e-3).
#pragma once

#include <string>
#include <vector>

#include "problems/plan_evaluate.h"
#include "src/data/unit_spec.h"

namespace simucal {

struct RequireOptions {
  // The answer's evaluation: plan evaluate's options, so that plan evaluate
  // prints at the answer what the search found.
  EvaluateOptions evaluate;
  int grid_cf_trials = 40;  // table draws of the roughness search (11 % sampling error), which evaluates the grid
  std::vector<double> roughness_grid_deg = {0.05, 0.1, 0.2, 0.3, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0};
  double min_static_s = 2.0, max_static_s = 1800.0;
  double min_turn_s = 5.0, max_turn_s = 120.0;
  double move_s = 10.0;  // moves between set-ups (the bias instability's timeline)
};

struct MethodRequirement {
  std::string method;  // joint, sequential, scalar
  int iteration = 0;
  bool feasible = false;
  std::string why_not;  // when infeasible: the binding constraint
  double roughness_deg = 0.0;
  std::string roughness_binding;
  // The shortest statics with turns of turn_s (the given turns), and what
  // binds at 5 % shorter.
  double turn_s = 0.0;
  double static_s = 0.0;
  std::string static_binding;
  // With those statics, the turns that still meet.
  double turn_min_s = 0.0, turn_max_s = 0.0;
  std::string turn_min_binding, turn_max_binding;
  // The forward prediction at the answer (worst sigma / target) and at
  // statics 5 % shorter (rounded down to three digits).
  double shorter_static_s = 0.0;
  double check_ratio = 0.0, shorter_ratio = 0.0;
  std::string check_parameter, shorter_parameter;
};

// The worst ratio sigma / target over the targeted parameters (infinite
// for one the method cannot estimate), its parameter and what dominates
// its sigma ("noise", "bias instability", "table roughness", "knowledge of
// local g", or the reason it is not estimable).
struct TargetCheck {
  double ratio = 0.0;
  int param = -1;
  std::string binding;
};
TargetCheck CheckTargets(const MethodPrediction& prediction, const TargetSpec& target);

// Plan fixed; turn_s is the turn duration of the static search.
std::vector<MethodRequirement> RequireBench(const Plan& plan, const UnitSpec& unit, const TargetSpec& target,
                                            double turn_s, const RequireOptions& options,
                                            const Progress& progress = {});

std::string FormatRequirements(const std::vector<MethodRequirement>& requirements, const TargetSpec& target);
std::string RequirementsJson(const std::vector<MethodRequirement>& requirements);

}  // namespace simucal
