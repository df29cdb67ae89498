#include "problems/plan_thermal.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <limits>
#include <optional>

#include <glog/logging.h>

#include "problems/thermal_calibration.h"
#include "problems/thermal_joint.h"
#include "src/base/error.h"
#include "src/base/format.h"
#include "src/data/io/campaign_io.h"
#include "src/data/measurements.h"
#include "src/model/units.h"
#include "src/sim/simulator.h"

namespace simucal {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string List(const std::vector<double>& v, const char* sep) {
  std::string out;
  for (size_t i = 0; i < v.size(); ++i) out += (i ? sep : "") + Num("%g", v[i]);
  return out;
}

// Values of a prediction are not estimates: 0, as the soaks' CRB has them.
void ZeroValues(ThermalReport* th) {
  for (ParamEstimate& e : th->coefficients) e.value = 0.0;
  th->notes.clear();
}

}  // namespace

ThermalPrediction PredictSoaks(const RunReport& crb, const std::vector<double>& temperatures_c, int degree) {
  CHECK(!temperatures_c.empty());
  std::vector<RunReport> runs;
  std::vector<ThermalRunTemperature> temps;
  for (size_t r = 0; r < temperatures_c.size(); ++r) {
    runs.push_back(crb);
    runs.back().name = "at " + std::to_string(r + 1);
    temps.push_back({runs.back().name, temperatures_c[r], temperatures_c[r], "plan evaluate --temperatures_c", 0.0});
  }
  ThermalPrediction out;
  out.thermal = FitThermal(runs, temps, degree);
  ZeroValues(&out.thermal);
  out.setting = "the plan soaked at " + List(temperatures_c, " ") + " degC";
  out.low_c = *std::min_element(temperatures_c.begin(), temperatures_c.end());
  out.high_c = *std::max_element(temperatures_c.begin(), temperatures_c.end());
  return out;
}

namespace {

// The noise-free ramp campaign of the bench at table draw `seed`, solved by
// the joint thermal problem from the truth; `degree` 0: the supported one
// (calibrate's check, only when `check`).
ThermalPrediction SolveRamps(const BenchSettings& bench, const UnitSpec& unit, const EvaluateOptions& options,
                             const std::vector<double>& start_c, const std::vector<double>& ramp_c_per_min,
                             int degree, uint64_t seed) {
  // The bench's campaign without noise, the unit's parameters constant in
  // temperature (any degree then fits the data exactly and the solve stays
  // at the truth), its thermometer as simulate writes it.
  SimulatorOptions so = SimulatorOptionsFor(bench, unit);
  so.runs = static_cast<int>(start_c.size());
  so.seed = seed;
  so.rate_hz = options.model_rate_hz;
  so.noise = NoiseSpec{};
  so.bias_instability_acc_mps2 = so.bias_instability_gyro_radps = 0.0;
  so.spread_bias = so.spread_other = 0.0;
  so.temperatures_c = start_c;
  so.ramp_c_per_min = ramp_c_per_min;
  so.thermal_magnitude = 0.0;
  const SimulatedCampaign sim = Simulate(so);
  CHECK(sim.thermal);

  // That campaign as calibrate reads it, for calibrate's own checks and
  // temperatures.
  Campaign campaign;
  campaign.dir = "plan evaluate --temperatures_c " + List(start_c, ",") + " --ramp_c_per_min " +
                 List(ramp_c_per_min, ",");
  campaign.config = sim.config;
  campaign.plan = sim.plan;
  campaign.site = sim.site;
  for (const SimulatedRun& r : sim.runs) campaign.runs.push_back({r.name, r.name + "/imu.csv", r.log, r.segments, {}});
  std::vector<const RunData*> selected;
  for (const RunData& r : campaign.runs) selected.push_back(&r);
  ThermalOptions request;
  if (degree > 0) {
    request.degree = degree;
  } else {
    request.auto_degree = true;
  }
  const int supported = CheckThermalSupport(campaign, selected, request);
  const int used = degree > 0 ? degree : supported;

  std::vector<RunMeasurements> measurements;
  for (const SimulatedRun& r : sim.runs) {
    measurements.push_back(ExtractMeasurements(r.log, r.segments, sim.plan, r.name));
  }
  std::vector<ThermalJointRun> runs;
  std::vector<ThermalRunTemperature> temps;
  std::vector<double> mid;
  ThermalPrediction out;
  out.low_c = kInf;
  out.high_c = -kInf;
  for (size_t r = 0; r < sim.runs.size(); ++r) {
    const RunMeasurements& m = measurements[r];
    runs.push_back(ThermalJointRunOf(campaign, campaign.runs[r], m,
                                     JointInputAtTruth(sim.runs[r], sim.plan, m, sim.site, unit, bench)));
    temps.push_back(RunTemperatureOf(campaign, campaign.runs[r], m));
    mid.push_back(0.5 * (temps.back().gyro_c + temps.back().acc_c));
    for (size_t s = 0; s < m.statics.size(); ++s) {
      const double t = 0.5 * (runs.back().static_gyro_c[s] + runs.back().static_acc_c[s]);
      out.low_c = std::min(out.low_c, t);
      out.high_c = std::max(out.high_c, t);
    }
  }
  // T0 as calibrate takes it (the runs' mean temperatures, FitThermal's).
  ThermalJointSpec spec;
  spec.reference_c = ThermalReferenceC(mid);
  spec.group_degree.fill(used);
  out.thermal = SolveThermalJoint(runs, spec, sim.thermal->About(spec.reference_c), JointOptions{});
  out.thermal.runs = temps;
  ZeroValues(&out.thermal);
  return out;
}

}  // namespace

ThermalPrediction PredictRamps(const BenchSettings& bench, const UnitSpec& unit, const EvaluateOptions& options,
                               const std::vector<double>& start_c, const std::vector<double>& ramp_c_per_min,
                               int degree, int table_draws) {
  CHECK(!start_c.empty());
  CHECK_GE(table_draws, 1);
  ThermalPrediction out = SolveRamps(bench, unit, options, start_c, ramp_c_per_min, degree, options.seed);
  // The same ramps on other table draws: how much the sigmas depend on
  // the realised set-up attitudes.
  const size_t n = out.thermal.coefficients.size();
  std::vector<double> lo(n, kInf), hi(n, 0.0);
  for (int d = 0; d < table_draws; ++d) {
    const ThermalPrediction other =
        d == 0 ? out
               : SolveRamps(bench, unit, options, start_c, ramp_c_per_min, out.thermal.degree, options.seed + d);
    for (size_t k = 0; k < n; ++k) {
      const std::optional<double>& s = other.thermal.coefficients[k].sigma;
      lo[k] = s ? std::min(lo[k], *s) : 0.0;
      hi[k] = s ? std::max(hi[k], *s) : kInf;
    }
  }
  out.table_draws = table_draws;
  out.draw_spread.resize(n);
  for (size_t k = 0; k < n; ++k) out.draw_spread[k] = lo[k] > 0.0 ? hi[k] / lo[k] : kInf;
  out.setting = "the plan ramping from";
  for (size_t r = 0; r < start_c.size(); ++r) {
    const double rate = ramp_c_per_min[ramp_c_per_min.size() == 1 ? 0 : r];
    out.setting += std::string(r ? "," : "") + " " + Num("%g", start_c[r]) + " degC at " + Num("%g", rate) +
                   " degC/min";
  }
  out.setting += " (statics at " + Num("%.1f", out.low_c) + " .. " + Num("%.1f", out.high_c) +
                 " degC; the joint thermal problem, each static and turn at its own temperature)";
  return out;
}

namespace {

// The largest sigma of p(T) of parameter i over kThermalCheckPoints
// temperatures of [low_c, high_c], divided by `per`, and the first
// temperature where it is reached; infinite at the first temperature where
// p(T) is not estimable.
struct WorstRatio {
  double ratio = -1.0;
  double at_c = 0.0;
};

WorstRatio WorstRatioOver(const ThermalReport& th, int i, double low_c, double high_c, double per) {
  WorstRatio worst;
  for (double t : EvenTemperatures(low_c, high_c, kThermalCheckPoints)) {
    const std::optional<double> sigma = th.SigmaAt(i, t);
    const double ratio = sigma ? *sigma / per : kInf;
    if (ratio <= worst.ratio) continue;
    worst.ratio = ratio;
    worst.at_c = t;
    if (!sigma) break;
  }
  return worst;
}

}  // namespace

ThermalTargetCheck CheckThermalTargets(const ThermalReport& th, const TargetSpec& target, double low_c,
                                       double high_c) {
  ThermalTargetCheck worst;
  worst.ratio = -1.0;
  for (int i = 0; i < kNumParams; ++i) {
    if (!target.sigma[i]) continue;
    const WorstRatio w = WorstRatioOver(th, i, low_c, high_c, *target.sigma[i]);
    if (w.ratio <= worst.ratio) continue;
    worst.ratio = w.ratio;
    worst.param = i;
    worst.at_c = w.at_c;
    worst.reason.clear();
    if (!std::isfinite(w.ratio)) {
      for (int k = 0; k <= th.degree; ++k) {
        const ParamEstimate& e = th.coefficients[th.Index(i, k)];
        if (!e.sigma) worst.reason = "not estimable: " + ThermalCoefficientName(i, k) + ": " + e.reason;
      }
    }
  }
  return worst;
}

double PlanThermalResolutionC() { return ThermalResolutionC(SimulatorOptions().thermometer_noise_c); }

std::string PlanThermalResolutionNote() {
  return "temperatures within " + Num("%.3g", PlanThermalResolutionC()) +
         " degC count as one, as calibrate counts them for a thermometer of " +
         Num("%g", SimulatorOptions().thermometer_noise_c) + " degC noise";
}

std::vector<double> EvenTemperatures(double low_c, double high_c, int n) {
  CHECK_GE(n, 2);
  std::vector<double> t(n);
  for (int k = 0; k < n; ++k) t[k] = low_c + (high_c - low_c) * k / (n - 1);
  return t;
}

TemperatureRequirement RequireTemperatures(const RunReport& crb, const TargetSpec& target, double low_c,
                                           double high_c, int degree, int max_soaks) {
  CHECK(degree >= 1 && degree <= kMaxThermalDegree);
  CHECK(high_c > low_c);
  TemperatureRequirement out;
  out.low_c = low_c;
  out.high_c = high_c;
  out.degree = degree;
  out.max_soaks = max_soaks;
  // Every N from the fewest the degree allows: the first that meets is the
  // smallest (the sigma of p(T) need not fall monotonically with N at a
  // fixed T, the soaks moving, so no bisection).
  // N soaks whose temperatures calibrate counts fewer than degree + 1 of
  // (closer than its resolution) are skipped: it would refuse them.
  const double resolution_c = PlanThermalResolutionC();
  ThermalTargetCheck previous;  // of the last N evaluated, previous_n
  int previous_n = 0;
  int previous_distinct = -1;   // N - 1 skipped: its distinct temperatures
  for (int n = degree + 1; n <= max_soaks; ++n) {
    const std::vector<double> temps = EvenTemperatures(low_c, high_c, n);
    const int distinct = DistinctTemperatures(temps, resolution_c);
    if (distinct < degree + 1) {
      previous_distinct = distinct;
      continue;
    }
    const ThermalTargetCheck c =
        CheckThermalTargets(PredictSoaks(crb, temps, degree).thermal, target, low_c, high_c);
    if (!std::isfinite(c.ratio)) {
      out.why_not = std::string(ParamTable()[c.param].name) + " " + c.reason;
      return out;
    }
    if (c.ratio <= 1.0) {
      out.feasible = true;
      out.soaks = n;
      out.check = c;
      out.fewer = previous_distinct >= 0 ? ThermalTargetCheck() : previous;
      out.fewer_distinct = previous_distinct;
      return out;
    }
    previous = c;
    previous_n = n;
    previous_distinct = -1;
  }
  if (previous_n == 0) {
    out.why_not = "calibrate tells too few of the soaks' temperatures apart for degree " + std::to_string(degree) +
                  " (" + PlanThermalResolutionNote() + "): widen the range";
    return out;
  }
  const NaturalUnit u = NaturalUnitOf(ParamTable()[previous.param]);
  out.check = previous;
  out.why_not = std::string(ParamTable()[previous.param].name) + " at " + Num("%g", previous.at_c) +
                " degC: sigma of p(T) " + Num("%.4g", previous.ratio * *target.sigma[previous.param] * u.per_si) +
                " " + u.name + ", " + Num("%.3g", previous.ratio) + " times its target with " +
                std::to_string(previous_n) + " soaks (it falls about as 1/sqrt(N): about " +
                Num("%.0f", std::ceil(previous_n * previous.ratio * previous.ratio)) +
                " soaks, or longer statics, more attitudes or a quieter unit)";
  return out;
}

std::string FormatThermalPrediction(const ThermalPrediction& p) {
  const ThermalReport& th = p.thermal;
  const std::string source =
      th.route == "joint" ? "the joint thermal problem's covariance" : "each soak the plan's joint CRB";
  std::string text = "\npredicted thermal coefficients, " + p.setting + ", degree " + std::to_string(th.degree) +
                     ", T0 = " + Num("%.2f", th.reference_c) + " degC (white noise; " + source + "):\n";
  char buf[256];
  std::snprintf(buf, sizeof(buf), "%-18s %-7s", "parameter", "unit");
  text += buf;
  for (int k = 0; k <= th.degree; ++k) {
    std::snprintf(buf, sizeof(buf), " %14s", k == 0 ? "sigma at T0" : ("sigma tc" + std::to_string(k)).c_str());
    text += buf;
  }
  const std::string range = Num("%.3g", p.low_c) + ".." + Num("%.3g", p.high_c);
  std::snprintf(buf, sizeof(buf), " %14s", ("worst " + range).c_str());
  text += buf;
  if (p.table_draws > 1) {
    std::snprintf(buf, sizeof(buf), " %15s", "draws max/min");
    text += buf;
  }
  text += "\n";
  for (int i = 0; i < kNumParams; ++i) {
    const NaturalUnit u = NaturalUnitOf(ParamTable()[i]);
    std::snprintf(buf, sizeof(buf), "%-18s %-7s", ParamTable()[i].name, u.name);
    text += buf;
    for (int k = 0; k <= th.degree; ++k) {
      const ParamEstimate& e = th.coefficients[th.Index(i, k)];
      text += e.sigma ? Num(" %14.4g", *e.sigma * u.per_si) : std::string("           n/a");
    }
    const WorstRatio worst = WorstRatioOver(th, i, p.low_c, p.high_c, 1.0);
    text += std::isfinite(worst.ratio) ? Num(" %14.4g", worst.ratio * u.per_si) : std::string("            n/a");
    if (p.table_draws > 1) {
      double spread = 1.0;
      for (int k = 0; k <= th.degree; ++k) spread = std::max(spread, p.draw_spread[th.Index(i, k)]);
      text += Num(" %15.3g", spread);
    }
    text += "\n";
  }
  text += "(worst: the largest 1-sigma of p(T) over " + std::to_string(kThermalCheckPoints) +
          " temperatures of that range, from the coefficients' covariance";
  if (p.table_draws > 1) {
    text += "; draws max/min: over " + std::to_string(p.table_draws) +
            " table draws (--seed and the next ones), the largest ratio of a coefficient's largest sigma to its "
            "smallest: the sigmas above are those of the --seed draw, and a ramp campaign's depend on the "
            "realised set-up attitudes by that much";
  }
  text += ")\n";
  return text;
}

std::string FormatTemperatureRequirement(const TemperatureRequirement& r, const TargetSpec& target,
                                         const std::string& bench_flags) {
  std::string out = "Targets (1-sigma of p(T) at every temperature of " + Num("%g", r.low_c) + " .. " +
                    Num("%g", r.high_c) + " degC, " + std::to_string(kThermalCheckPoints) + " points):";
  for (int i = 0; i < kNumParams; ++i) {
    if (!target.sigma[i]) continue;
    const NaturalUnit u = NaturalUnitOf(ParamTable()[i]);
    out += std::string(" ") + ParamTable()[i].name + " " + Num("%.4g", *target.sigma[i] * u.per_si) + " " + u.name +
           ";";
  }
  out += "\nthermal degree " + std::to_string(r.degree) +
         ", soaks equally spaced over the range (ends included), the plan once at each (white noise, the runs' "
         "route of calibrate --thermal_degree " + std::to_string(r.degree) + ")\n";
  auto line = [&](int n, const ThermalTargetCheck& c) {
    const std::vector<double> t = EvenTemperatures(r.low_c, r.high_c, n);
    return "plan evaluate" + (bench_flags.empty() ? std::string() : " " + bench_flags) + " --temperatures_c " +
           List(t, ",") + " --thermal_degree " + std::to_string(r.degree) +
           ": worst sigma/target " + Num("%.4f", c.ratio) + " (" + ParamTable()[c.param].name + " at " +
           Num("%g", c.at_c) + " degC)";
  };
  if (!r.feasible) {
    out += "cannot meet the targets with up to " + std::to_string(r.max_soaks) + " soaks: " + r.why_not + "\n";
    return out;
  }
  out += "soaks: at least " + std::to_string(r.soaks) + "\n";
  out += "  check: " + line(r.soaks, r.check) + ", meets the targets;\n";
  if (r.fewer_distinct >= 0) {
    out += "         " + std::to_string(r.soaks - 1) + " soaks: refused, calibrate tells only " +
           std::to_string(r.fewer_distinct) + " of their temperatures apart (within " +
           Num("%.3g", PlanThermalResolutionC()) + " degC count as one for calibrate), a polynomial of degree " +
           std::to_string(r.degree) + " needs " + std::to_string(r.degree + 1) + "\n";
  } else if (r.soaks - 1 > r.degree) {
    out += "         " + std::to_string(r.soaks - 1) + " soaks: " + line(r.soaks - 1, r.fewer) + ", misses them\n";
  } else {
    out += "         " + std::to_string(r.soaks - 1) + " soaks: refused, a polynomial of degree " +
           std::to_string(r.degree) + " needs " + std::to_string(r.degree + 1) + " distinct temperatures\n";
  }
  return out;
}

}  // namespace simucal
