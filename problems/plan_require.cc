#include "problems/plan_require.h"

#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>

#include <nlohmann/json.hpp>

#include "src/model/units.h"

namespace simucal {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Geometric bisection: the smallest x in [lo, hi] with ok(x) (ok monotone,
// false below, true above), to 2 % in x; hi when even hi fails (caller checks).
double SmallestThatMeets(double lo, double hi, const std::function<bool(double)>& ok) {
  if (ok(lo)) return lo;
  for (int k = 0; k < 40 && hi / lo > 1.02; ++k) {
    const double mid = std::sqrt(lo * hi);
    (ok(mid) ? hi : lo) = mid;
  }
  return hi;
}

// The largest x in [lo, hi] with ok(x) (true below, false above).
double LargestThatMeets(double lo, double hi, const std::function<bool(double)>& ok) {
  if (ok(hi)) return hi;
  for (int k = 0; k < 40 && hi / lo > 1.02; ++k) {
    const double mid = std::sqrt(lo * hi);
    (ok(mid) ? lo : hi) = mid;
  }
  return lo;
}

std::string Named(const TargetCheck& c) {
  return c.binding + " (" + ParamTable()[c.param].name + ")";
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
  }
  return worst;
}

std::vector<MethodRequirement> RequireBench(const Plan& plan, const UnitSpec& unit, const TargetSpec& target,
                                            double turn_s, const RequireOptions& options,
                                            const Progress& progress) {
  auto say = [&](const std::string& s) {
    if (progress) progress(s);
  };
  std::vector<MethodRequirement> out;
  const std::vector<double>& grid = options.roughness_grid_deg;
  for (const std::string& method : target.methods) {
    MethodRequirement req;
    req.method = method;
    req.iteration = method == "joint" ? 0 : target.iteration;
    say("require: " + method);
    BenchSettings bench;
    bench.plan = plan;
    bench.turn_s = turn_s;
    bench.move_s = options.move_s;
    bench.static_s = options.max_static_s;
    // predict(bench): the method's forward prediction.
    std::function<MethodPrediction(const BenchSettings&)> predict;
    std::vector<RoughnessPart> rough;
    const ClosedFormMethod cf = method == "sequential" ? ClosedFormMethod::kSequential : ClosedFormMethod::kScalar;
    if (method == "joint") {
      predict = [&](const BenchSettings& b) { return PredictJoint(b, unit, options.evaluate); };
    } else {
      bench.roughness_deg = 1.0;  // linearisation point of the noise propagation
      auto model = std::make_shared<ClosedFormModel>(BuildClosedFormModel(cf, bench, unit, options.evaluate));
      say("require: " + method + ": roughness part on " + std::to_string(grid.size()) + " roughnesses");
      rough = ClosedFormRoughness(bench, unit, grid, options.evaluate);
      predict = [&, model](const BenchSettings& b) {
        size_t g = 0;
        while (g + 1 < rough.size() && rough[g].roughness_deg < b.roughness_deg) ++g;
        return CombineClosedForm(*model, rough[g], req.iteration, b, unit);
      };
    }
    // 1. Roughness: roughness and g alone within half of every target's variance.
    auto table_ok = [&](double r) {
      BenchSettings b = bench;
      b.roughness_deg = r;
      MethodPrediction p = predict(b);
      for (ParamPrediction& q : p.params) {
        if (std::isfinite(q.sigma)) q.sigma = std::hypot(q.roughness, q.gravity) * std::sqrt(2.0);
        // With the longest statics the noise still counts for the joint,
        // whose sigma has no roughness part: judge it whole.
        if (method == "joint") q.sigma = std::hypot(q.noise, q.gravity) * std::sqrt(2.0);
      }
      return CheckTargets(p, target);
    };
    int best = -1;
    for (size_t g = 0; g < grid.size(); ++g) {
      if (table_ok(grid[g]).ratio <= 1.0) best = static_cast<int>(g);
      else break;
    }
    if (best < 0) {
      const TargetCheck c = table_ok(grid[0]);
      req.why_not = std::isfinite(c.ratio) ? Named(c) + " even at " + std::to_string(grid[0]) + " deg"
                                           : Named(c);
      out.push_back(req);
      continue;
    }
    req.roughness_deg = grid[best];
    req.roughness_binding = best + 1 < static_cast<int>(grid.size())
                                ? Named(table_ok(grid[best + 1]))
                                : "not binding up to " + std::to_string(grid.back()).substr(0, 4) + " deg";
    if (method == "joint" && best + 1 == static_cast<int>(grid.size())) {
      req.roughness_binding += " (the joint method estimates the attitudes)";
    }
    bench.roughness_deg = req.roughness_deg;
    // 2. Statics.
    auto at = [&](double static_s, double turn) {
      BenchSettings b = bench;
      b.static_s = static_s;
      b.turn_s = turn;
      return CheckTargets(predict(b), target);
    };
    const TargetCheck longest = at(options.max_static_s, turn_s);
    if (longest.ratio > 1.0) {
      req.why_not = Named(longest) + " with " + std::to_string(static_cast<int>(options.max_static_s)) + " s statics";
      out.push_back(req);
      continue;
    }
    say("require: " + method + ": shortest statics");
    const double t_min = SmallestThatMeets(options.min_static_s, options.max_static_s,
                                           [&](double t) { return at(t, turn_s).ratio <= 1.0; });
    req.static_s = std::min(options.max_static_s, std::ceil(options.margin * t_min));
    req.static_binding = Named(at(t_min * 0.9, turn_s));
    // 3. Turns.
    say("require: " + method + ": longest turns");
    req.turn_s = LargestThatMeets(options.min_turn_s, options.max_turn_s,
                                  [&](double u) { return at(req.static_s, u).ratio <= 1.0; });
    req.turn_s = std::floor(req.turn_s);
    req.turn_binding = req.turn_s >= options.max_turn_s ? "not binding up to " +
                                                              std::to_string(static_cast<int>(options.max_turn_s)) + " s"
                                                        : Named(at(req.static_s, req.turn_s * 1.1));
    req.feasible = true;
    // Check: the full forward evaluation at the answer.
    BenchSettings answer = bench;
    answer.static_s = req.static_s;
    answer.turn_s = std::max(options.min_turn_s, req.turn_s);
    req.turn_s = answer.turn_s;
    MethodPrediction check;
    if (method == "joint") {
      check = PredictJoint(answer, unit, options.evaluate);
    } else {
      EvaluateOptions eo = options.evaluate;
      eo.joint = false;
      eo.closed_form = {cf};  // the other closed-form method is not checked
      const PlanEvaluation ev = EvaluatePlan(answer, unit, eo);
      check = *ev.Find(method, req.iteration);
    }
    const TargetCheck c = CheckTargets(check, target);
    req.check_ratio = c.ratio;
    req.check_parameter = ParamTable()[c.param].name;
    out.push_back(req);
  }
  return out;
}

std::string FormatRequirements(const std::vector<MethodRequirement>& reqs, const TargetSpec& target) {
  std::string out = "Targets (1-sigma):";
  char buf[512];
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
    std::snprintf(buf, sizeof(buf),
                  "%s:\n  table roughness at most %.3g deg per axis (1-sigma)   binding: %s\n"
                  "  statics at least %.0f s                              binding: %s\n"
                  "  turns at most %.0f s                                 binding: %s\n"
                  "  check (plan evaluate at these): worst sigma/target %.3f (%s) %s\n\n",
                  label.c_str(), r.roughness_deg, r.roughness_binding.c_str(), r.static_s, r.static_binding.c_str(),
                  r.turn_s, r.turn_binding.c_str(), r.check_ratio, r.check_parameter.c_str(),
                  r.check_ratio <= 1.0 ? "meets the targets" : "DOES NOT MEET the targets");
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
      e["static_s"] = r.static_s;
      e["static_binding"] = r.static_binding;
      e["turn_s"] = r.turn_s;
      e["turn_binding"] = r.turn_binding;
      e["check_ratio"] = r.check_ratio;
      e["check_parameter"] = r.check_parameter;
    }
    j.push_back(e);
  }
  return nlohmann::json({{"requirements", j}}).dump(2) + "\n";
}

}  // namespace simucal
