#include "problems/plan_require.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <limits>
#include <optional>

#include <nlohmann/json.hpp>

#include "src/model/units.h"

namespace simucal {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Geometric bisection: the smallest x in [lo, hi] with ok(x) (ok monotone,
// false below, true above), to `tol` relative in x; hi when even hi fails
// (caller checks).
double SmallestThatMeets(double lo, double hi, double tol, const std::function<bool(double)>& ok) {
  if (ok(lo)) return lo;
  for (int k = 0; k < 60 && hi / lo > 1.0 + tol; ++k) {
    const double mid = std::sqrt(lo * hi);
    (ok(mid) ? hi : lo) = mid;
  }
  return hi;
}

// The largest x in [lo, hi] with ok(x) (true below, false above).
double LargestThatMeets(double lo, double hi, double tol, const std::function<bool(double)>& ok) {
  if (ok(hi)) return hi;
  for (int k = 0; k < 60 && hi / lo > 1.0 + tol; ++k) {
    const double mid = std::sqrt(lo * hi);
    (ok(mid) ? lo : hi) = mid;
  }
  return lo;
}

// Seconds as printed: whole above 100, else three significant digits.
std::string Seconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), s >= 100.0 ? "%.0f" : "%.3g", s);
  return buf;
}

// x rounded up (down) to three significant digits, as the double the
// printed text reads back as (what plan evaluate --static_s gets).
double Round3(double x, bool up) {
  const double unit = std::pow(10.0, std::floor(std::log10(x)) - 2.0);
  const double n = up ? std::ceil(x / unit * (1.0 - 1e-12)) : std::floor(x / unit * (1.0 + 1e-12));
  return std::strtod(Seconds(n * unit).c_str(), nullptr);
}

std::string Named(const TargetCheck& c) {
  return c.binding + " (" + ParamTable()[c.param].name + ")";
}

ClosedFormMethod ClosedFormOf(const std::string& method) {
  return method == "sequential" ? ClosedFormMethod::kSequential : ClosedFormMethod::kScalar;
}

}  // namespace

TargetCheck CheckTargets(const MethodPrediction& prediction, const TargetSpec& target) {
  TargetCheck worst;
  worst.ratio = -1.0;
  for (int i = 0; i < kNumParams; ++i) {
    if (!target.sigma[i]) continue;
    const ParamPrediction& p = prediction.params[i];
    const double ratio = std::isfinite(p.sigma) ? p.sigma / *target.sigma[i] : kInf;
    if (ratio <= worst.ratio) continue;
    worst.ratio = ratio;
    worst.param = i;
    if (!std::isfinite(p.sigma)) {
      worst.binding = "not estimable: " + p.reason;
      continue;
    }
    const double parts[4] = {p.noise, p.instability, p.roughness, p.gravity};
    const char* const names[4] = {"noise", "bias instability", "table roughness", "knowledge of local g"};
    int main = 0;
    for (int k = 1; k < 4; ++k) main = parts[k] > parts[main] ? k : main;
    worst.binding = names[main];
    // What no length of statics mends: the plan does not observe it (a
    // gyro scale factor without turns has only Earth rate).
    if (!p.observable && !p.reason.empty()) worst.binding += ", the plan does not observe it: " + p.reason;
  }
  return worst;
}

std::vector<MethodRequirement> RequireBench(const Plan& plan, const UnitSpec& unit, const TargetSpec& target,
                                            double turn_s, const RequireOptions& options,
                                            const Progress& progress) {
  auto say = [&](const std::string& s) {
    if (progress) progress(s);
  };
  const std::vector<double>& grid = options.roughness_grid_deg;
  BenchSettings base;
  base.plan = plan;
  base.turn_s = turn_s;
  base.move_s = options.move_s;
  base.static_s = options.max_static_s;
  base.roughness_deg = grid.back();
  // The closed-form table parts on the grid, every closed-form method at
  // once (the same draws serve them all).
  EvaluateOptions grid_options = options.evaluate;
  grid_options.cf_trials = options.grid_cf_trials;
  grid_options.cf_simulated_trials = 0;
  grid_options.closed_form.clear();
  for (const std::string& method : target.methods) {
    if (method == "joint") continue;
    const ClosedFormMethod cf = ClosedFormOf(method);
    if (std::find(grid_options.closed_form.begin(), grid_options.closed_form.end(), cf) ==
        grid_options.closed_form.end()) {
      grid_options.closed_form.push_back(cf);
    }
  }
  std::vector<RoughnessPart> grid_rough;
  if (!grid_options.closed_form.empty()) {
    say("require: closed form: roughness part on " + std::to_string(grid.size()) + " roughnesses");
    grid_rough = ClosedFormRoughness(base, unit, grid, grid_options);
  }
  std::vector<MethodRequirement> out;
  for (const std::string& method : target.methods) {
    MethodRequirement req;
    req.method = method;
    const bool joint = method == "joint";
    req.iteration = joint ? 0 : target.iteration;
    req.turn_s = turn_s;
    say("require: " + method);
    // The answer's evaluation: plan evaluate's, for this method alone.
    EvaluateOptions eo = options.evaluate;
    eo.joint = joint;
    eo.closed_form.clear();
    if (!joint) eo.closed_form = {ClosedFormOf(method)};
    // The noise model at the grid's largest roughness (the roughness search
    // uses only its g part, which hardly depends on it), reused for the
    // statics when that is the answer.
    std::optional<ClosedFormModel> grid_model;
    if (!joint) grid_model = BuildClosedFormModel(eo.closed_form[0], base, unit, eo);
    // 1. Roughness: roughness and g alone within half of every target's variance.
    auto table_ok = [&](size_t g) {
      BenchSettings b = base;
      b.roughness_deg = grid[g];
      MethodPrediction p = joint ? PredictJoint(b, unit, eo)
                                 : CombineClosedForm(*grid_model, grid_rough[g], req.iteration, b, unit);
      for (ParamPrediction& q : p.params) {
        if (std::isfinite(q.sigma)) q.sigma = std::hypot(q.roughness, q.gravity) * std::sqrt(2.0);
        // With the longest statics the noise still counts for the joint,
        // whose sigma has no roughness part: judge it whole.
        if (joint) q.sigma = std::hypot(q.noise, q.gravity) * std::sqrt(2.0);
      }
      return CheckTargets(p, target);
    };
    int best = -1;
    for (size_t g = 0; g < grid.size(); ++g) {
      if (table_ok(g).ratio <= 1.0) best = static_cast<int>(g);
      else break;
    }
    // Where the table and g alone take more than half of a target's
    // variance (g known to 1 mGal is 1 ppm of scale: a 1.2 ppm target), the
    // statics may still make up the rest: the whole prediction at the
    // longest statics decides, and the roughness is the largest at which
    // it meets the targets (the statics then take what is left).
    bool half_rule = true;
    auto whole_ok = [&](size_t g) {
      BenchSettings b = base;
      b.roughness_deg = grid[g];
      return CheckTargets(joint ? PredictJoint(b, unit, eo)
                                : CombineClosedForm(*grid_model, grid_rough[g], req.iteration, b, unit),
                          target);
    };
    if (best < 0) {
      half_rule = false;
      for (size_t g = 0; g < grid.size(); ++g) {
        if (whole_ok(g).ratio <= 1.0) best = static_cast<int>(g);
        else break;
      }
    }
    if (best < 0) {
      const TargetCheck c = whole_ok(0);
      req.why_not = std::isfinite(c.ratio) ? Named(c) + " even at " + std::to_string(grid[0]) + " deg with " +
                                                 std::to_string(static_cast<int>(options.max_static_s)) +
                                                 " s statics"
                                           : Named(c);
      out.push_back(req);
      continue;
    }
    req.roughness_deg = grid[best];
    req.roughness_binding = best + 1 < static_cast<int>(grid.size())
                                ? Named(half_rule ? table_ok(best + 1) : whole_ok(best + 1))
                                : "not binding up to " + std::to_string(grid.back()).substr(0, 4) + " deg";
    if (!half_rule) req.roughness_binding += " (table and g take more than half of a target: the statics the rest)";
    if (joint && best + 1 == static_cast<int>(grid.size())) {
      req.roughness_binding += " (the joint method estimates the attitudes)";
    }
    // 2. Statics, on what plan evaluate computes at that roughness and these
    // turns (BuildClosedFormParts: the table part and the noise model do
    // not depend on the static duration).
    BenchSettings bench = base;
    bench.roughness_deg = req.roughness_deg;
    ClosedFormParts parts;
    if (!joint) {
      say("require: " + method + ": the closed-form parts at " + Seconds(req.roughness_deg) + " deg");
      parts.roughness = ClosedFormRoughness(bench, unit, {bench.roughness_deg}, eo)[0];
      parts.models = {bench.roughness_deg == base.roughness_deg ? *grid_model
                                                                 : BuildClosedFormModel(eo.closed_form[0], bench, unit, eo)};
    }
    auto at = [&](double static_s, double turn) {
      BenchSettings b = bench;
      b.static_s = static_s;
      b.turn_s = turn;
      return CheckTargets(joint ? PredictJoint(b, unit, eo)
                                : CombineClosedForm(parts.models[0], parts.roughness, req.iteration, b, unit),
                          target);
    };
    const TargetCheck longest = at(options.max_static_s, turn_s);
    if (longest.ratio > 1.0) {
      req.why_not = Named(longest) + " with " + std::to_string(static_cast<int>(options.max_static_s)) + " s statics";
      out.push_back(req);
      continue;
    }
    say("require: " + method + ": shortest statics");
    const double t_min = SmallestThatMeets(options.min_static_s, options.max_static_s, 1e-3,
                                           [&](double t) { return at(t, turn_s).ratio <= 1.0; });
    req.static_s = std::min(options.max_static_s, Round3(t_min, /*up=*/true));
    req.shorter_static_s = Round3(0.95 * req.static_s, /*up=*/false);
    const TargetCheck check = at(req.static_s, turn_s);
    const TargetCheck shorter = at(req.shorter_static_s, turn_s);
    req.check_ratio = check.ratio;
    req.check_parameter = ParamTable()[check.param].name;
    req.shorter_ratio = shorter.ratio;
    req.shorter_parameter = ParamTable()[shorter.param].name;
    req.static_binding = shorter.ratio > 1.0 ? Named(shorter)
                                             : "not binding down to " + Seconds(options.min_static_s) + " s";
    req.feasible = check.ratio <= 1.0;
    if (!req.feasible) {  // only where the prediction is not monotone in the static duration
      req.why_not = Named(check) + " with " + Seconds(req.static_s) + " s statics";
      out.push_back(req);
      continue;
    }
    // 3. Turns, at those statics.
    say("require: " + method + ": turns");
    auto turn_ok = [&](double u) { return at(req.static_s, u).ratio <= 1.0; };
    const double lo = SmallestThatMeets(std::min(options.min_turn_s, turn_s), turn_s, 0.02, turn_ok);
    const double hi = LargestThatMeets(turn_s, std::max(options.max_turn_s, turn_s), 0.02, turn_ok);
    req.turn_min_s = std::min(turn_s, std::ceil(lo));
    req.turn_max_s = std::max(turn_s, std::floor(hi));
    req.turn_min_binding = req.turn_min_s > options.min_turn_s
                               ? Named(at(req.static_s, req.turn_min_s / 1.1))
                               : "not binding down to " + Seconds(options.min_turn_s) + " s";
    req.turn_max_binding = req.turn_max_s < options.max_turn_s
                               ? Named(at(req.static_s, req.turn_max_s * 1.1))
                               : "not binding up to " + Seconds(options.max_turn_s) + " s";
    out.push_back(req);
  }
  return out;
}

std::string FormatRequirements(const std::vector<MethodRequirement>& reqs, const TargetSpec& target) {
  std::string out = "Targets (1-sigma):";
  char buf[1024];
  for (int i = 0; i < kNumParams; ++i) {
    if (!target.sigma[i]) continue;
    const NaturalUnit u = NaturalUnitOf(ParamTable()[i]);
    std::snprintf(buf, sizeof(buf), " %s %.4g %s;", ParamTable()[i].name, *target.sigma[i] * u.per_si, u.name);
    out += buf;
  }
  out += "\n\n";
  for (const MethodRequirement& r : reqs) {
    const std::string label = r.iteration == 0 ? r.method : r.method + " it" + std::to_string(r.iteration);
    if (!r.feasible) {
      out += label + ": cannot meet the targets: " + r.why_not + "\n\n";
      continue;
    }
    const std::string statics = "statics at least " + Seconds(r.static_s) + " s (turns of " + Seconds(r.turn_s) + " s)";
    const std::string turns = "turns " + Seconds(r.turn_min_s) + " to " + Seconds(r.turn_max_s) + " s (those statics)";
    std::snprintf(buf, sizeof(buf),
                  "%s:\n  table roughness at most %.3g deg per axis (1-sigma)   binding: %s\n"
                  "  %-50s binding: %s\n"
                  "  %-50s binding: shorter: %s; longer: %s\n"
                  "  check: plan evaluate --roughness_deg %.3g --static_s %s --turn_s %s: worst sigma/target %.4f (%s), "
                  "%s;\n         at 5 %% shorter statics, %s s: %.4f (%s), %s\n\n",
                  label.c_str(), r.roughness_deg, r.roughness_binding.c_str(), statics.c_str(),
                  r.static_binding.c_str(), turns.c_str(), r.turn_min_binding.c_str(), r.turn_max_binding.c_str(),
                  r.roughness_deg, Seconds(r.static_s).c_str(), Seconds(r.turn_s).c_str(), r.check_ratio,
                  r.check_parameter.c_str(), r.check_ratio <= 1.0 ? "meets the targets" : "DOES NOT MEET the targets",
                  Seconds(r.shorter_static_s).c_str(), r.shorter_ratio, r.shorter_parameter.c_str(),
                  r.shorter_ratio > 1.0 ? "misses them" : "meets them too");
    out += buf;
  }
  return out;
}

std::string RequirementsJson(const std::vector<MethodRequirement>& reqs) {
  nlohmann::json j = nlohmann::json::array();
  for (const MethodRequirement& r : reqs) {
    nlohmann::json e = {{"method", r.method}, {"iteration", r.iteration}, {"feasible", r.feasible}};
    if (!r.feasible) {
      e["why_not"] = r.why_not;
    } else {
      e["roughness_deg"] = r.roughness_deg;
      e["roughness_binding"] = r.roughness_binding;
      e["turn_s"] = r.turn_s;
      e["static_s"] = r.static_s;
      e["static_binding"] = r.static_binding;
      e["turn_min_s"] = r.turn_min_s;
      e["turn_min_binding"] = r.turn_min_binding;
      e["turn_max_s"] = r.turn_max_s;
      e["turn_max_binding"] = r.turn_max_binding;
      e["check_ratio"] = r.check_ratio;
      e["check_parameter"] = r.check_parameter;
      e["shorter_static_s"] = r.shorter_static_s;
      e["shorter_ratio"] = r.shorter_ratio;
      e["shorter_parameter"] = r.shorter_parameter;
    }
    j.push_back(e);
  }
  return nlohmann::json({{"requirements", j}}).dump(2) + "\n";
}

}  // namespace simucal
