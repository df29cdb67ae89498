// The inverse problem (issue: designing a campaign, item 2): for target
// 1-sigma accuracies, the largest table roughness, the shortest statics
// and the longest turns with which a plan meets them, per method, each
// with the constraint that binds it. Every answer comes from the forward
// prediction (problems/plan_evaluate.h), searched:
//
// 1. roughness: the largest value of a grid at which roughness and the
//    knowledge of g alone use at most half of every target's variance (the
//    other half is left to the noise);
// 2. statics: at that roughness, the shortest static duration (bisection in
//    log T) at which every target is met; the answer is `margin` times it;
// 3. turns: at those, the longest turn (turn noise grows as ARW sqrt(T)).
// The answer is then evaluated once more (`check`), so a plan built from it
// is known to meet the targets.
#pragma once

#include <string>
#include <vector>

#include "problems/plan_evaluate.h"
#include "src/data/unit_spec.h"

namespace simucal {

struct RequireOptions {
  EvaluateOptions evaluate;
  std::vector<double> roughness_grid_deg = {0.05, 0.1, 0.2, 0.3, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0};
  double min_static_s = 2.0, max_static_s = 1800.0;
  double min_turn_s = 5.0, max_turn_s = 120.0;
  double margin = 1.2;  // static duration answered = margin x the shortest that meets
  double move_s = 10.0;  // moves between set-ups (the bias instability's timeline)
};

struct MethodRequirement {
  std::string method;  // joint, sequential, scalar
  int iteration = 0;
  bool feasible = false;
  std::string why_not;  // when infeasible: the binding constraint
  double roughness_deg = 0.0;
  std::string roughness_binding;
  double static_s = 0.0;
  std::string static_binding;
  double turn_s = 0.0;
  std::string turn_binding;
  // The forward prediction at the answer: worst sigma / target.
  double check_ratio = 0.0;
  std::string check_parameter;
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
