#include "problems/model_selection.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "src/base/statistics.h"

namespace simucal {

namespace {

// The number of terms of group g the fit observes.
int ObservableTerms(const JointResult& r, ExtGroup g) {
  int n = 0;
  for (int i = ExtGroupOffset(g); i < ExtGroupOffset(g) + ExtGroupSize(g); ++i) n += r.extended_observable[i];
  return n;
}

// The first reason a term of group g is not observable (the lever arm of
// accelerometer x', the gauge, has its own reason and is skipped).
std::string GroupReason(const JointResult& r, ExtGroup g) {
  const int first = ExtGroupOffset(g) + (g == ExtGroup::kAccLever ? 3 : 0);
  for (int i = first; i < ExtGroupOffset(g) + ExtGroupSize(g); ++i) {
    if (!r.extended_observable[i] && !r.extended_reason[i].empty()) return r.extended_reason[i];
  }
  return "";
}

// The input started from a solution (warm start), estimating `groups`;
// the groups left out are held at zero.
JointInput From(const JointInput& base, const JointResult& at, unsigned groups) {
  JointInput in = base;
  in.extended.active = true;
  in.extended.groups = groups;
  in.initial = at.params;
  in.initial_attitudes = at.attitudes;
  in.extended.initial = at.extended;
  for (ExtGroup g : kExtGroups) {
    if (groups & ExtGroupBit(g)) continue;
    for (int i = ExtGroupOffset(g); i < ExtGroupOffset(g) + ExtGroupSize(g); ++i) in.extended.initial.At(i) = 0.0;
  }
  in.extended.initial.modelled = groups;
  return in;
}

}  // namespace

JointResult SolveWithModel(const JointInput& input, const JointOptions& options) {
  if (options.model == ModelChoice::kPaper) return SolveJoint(input, options);
  JointInput in = input;
  in.extended.active = true;
  in.extended.groups = options.model_groups & kAllExtGroups;
  JointResult full = SolveJoint(in, options);
  // Groups the plan cannot observe at all are not modelled.
  unsigned observable = 0;
  std::vector<ModelGroupTest> tests;
  for (ExtGroup g : kExtGroups) {
    if (!(in.extended.groups & ExtGroupBit(g))) continue;
    ModelGroupTest t;
    t.group = ExtGroupName(g);
    t.dof = ObservableTerms(full, g);
    t.observable = t.dof > 0;
    if (t.observable) {
      observable |= ExtGroupBit(g);
    } else {
      t.reason = GroupReason(full, g);
    }
    tests.push_back(t);
  }
  if (observable != in.extended.groups) full = SolveJoint(From(input, full, observable), options);
  if (options.model == ModelChoice::kExtended) {
    for (ModelGroupTest& t : tests) t.kept = t.observable;
    full.model_tests = tests;
    return full;
  }
  // auto: a likelihood-ratio test of each observable group against the fit
  // with all of them.
  const double chi2_full = 2.0 * full.final_cost;
  const double scale =
      full.degrees_of_freedom > 0 ? std::max(1.0, chi2_full / full.degrees_of_freedom) : 1.0;
  JointOptions reduced_options = options;
  reduced_options.covariance = false;
  unsigned kept = 0;
  size_t k = 0;
  for (ExtGroup g : kExtGroups) {
    if (!(in.extended.groups & ExtGroupBit(g))) continue;
    ModelGroupTest& t = tests[k++];
    if (!t.observable) continue;
    const JointResult reduced = SolveJoint(From(input, full, observable & ~ExtGroupBit(g)), reduced_options);
    t.tested = true;
    t.chi_square_drop = 2.0 * reduced.final_cost - chi2_full;
    t.scale = scale;
    t.p_value = ChiSquareUpperTail(std::max(t.chi_square_drop, 0.0) / scale, t.dof);
    t.kept = t.p_value < options.model_false_alarm;
    if (t.kept) kept |= ExtGroupBit(g);
  }
  JointResult final_fit = kept == observable ? full : SolveJoint(From(input, full, kept), options);
  final_fit.model_tests = tests;
  return final_fit;
}

std::string FormatModelTest(const ModelGroupTest& t) {
  char buf[160];
  if (!t.observable) return t.group + ": not estimated, " + t.reason;
  if (!t.tested) {
    std::snprintf(buf, sizeof(buf), ": estimated (%d observable terms)", t.dof);
    return t.group + buf;
  }
  std::snprintf(buf, sizeof(buf), ": chi-square drop %.1f for %d dof", t.chi_square_drop, t.dof);
  std::string out = t.group + buf;
  if (t.scale > 1.0) {
    std::snprintf(buf, sizeof(buf), " (%.1f over the misfit scale %.2f)", t.chi_square_drop / t.scale, t.scale);
    out += buf;
  }
  std::snprintf(buf, sizeof(buf), ", p = %.2g, %s", t.p_value, t.kept ? "kept" : "left out");
  return out + buf;
}

}  // namespace simucal
