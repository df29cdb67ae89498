#include "src/report/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>

#include <glog/logging.h>
#include <nlohmann/json.hpp>

#include <Eigen/SVD>

#include "src/base/error.h"
#include "src/base/statistics.h"
#include "src/data/grade.h"
#include "src/data/io/file_util.h"
#include "src/model/sensor_model.h"
#include "src/model/units.h"
#include "src/data/sensor_units.h"

namespace simucal {

namespace {

using OrderedJson = nlohmann::ordered_json;

OrderedJson ValuesJson(const Params& p) {
  OrderedJson j = OrderedJson::object();
  for (int i = 0; i < kNumParams; ++i) j[ParamTable()[i].name] = {{"value", ParamValue(p, i)}};
  return j;
}

double NumberAt(const nlohmann::json& j, const std::string& key, const std::string& path,
                const std::string& where) {
  if (!j.contains(key) || !j[key].is_number()) {
    throw InputError(path, 0, where + ": '" + key + "' must be a number");
  }
  return j[key].get<double>();
}

Params ReadValues(const nlohmann::json& j, const std::string& path, const std::string& where) {
  if (!j.is_object()) throw InputError(path, 0, where + " must be an object");
  Params p;
  for (int i = 0; i < kNumParams; ++i) {
    const char* name = ParamTable()[i].name;
    if (!j.contains(name)) throw InputError(path, 0, where + ": missing parameter '" + name + "'");
    ParamRef(p, i) = NumberAt(j[name], "value", path, where + "." + name);
  }
  return p;
}

OrderedJson UnitsJson(const SensorUnits& u) {
  OrderedJson j = {{"output", OutputKindName(u.output)}, {"gyro_unit", u.gyro_unit}, {"acc_unit", u.acc_unit}};
  if (u.nominal) {
    j["nominal"] = {{"gyro_offset", u.nominal->gyro_offset},
                    {"gyro_scale", u.nominal->gyro_scale},
                    {"acc_offset", u.nominal->acc_offset},
                    {"acc_scale", u.nominal->acc_scale}};
  }
  return j;
}

SensorUnits ReadUnits(const nlohmann::json& j, const std::string& path) {
  if (!j.is_object()) throw InputError(path, 0, "units must be an object");
  auto text = [&](const char* key) {
    if (!j.contains(key) || !j[key].is_string()) throw InputError(path, 0, std::string("units.") + key + " must be a string");
    return j[key].get<std::string>();
  };
  SensorUnits u;
  const std::string output = text("output");
  if (output == "rate") {
    u.output = OutputKind::kRate;
  } else if (output == "increment") {
    u.output = OutputKind::kIncrement;
  } else {
    throw InputError(path, 0, "units.output: unknown output kind '" + output + "' (allowed: rate, increment)");
  }
  auto unit = [&](const char* key, const std::vector<UnitName>& names) {
    const std::string name = text(key);
    for (const UnitName& n : names) {
      if (name == n.name) return name;
    }
    throw InputError(path, 0, std::string("units.") + key + ": unknown unit '" + name + "'");
  };
  u.gyro_unit = unit("gyro_unit", GyroUnitNames());
  u.acc_unit = unit("acc_unit", AccUnitNames());
  if (j.contains("nominal")) {
    const nlohmann::json& n = j["nominal"];
    NominalConversion nom;
    const std::pair<const char*, std::array<double, 3>*> entries[] = {{"gyro_offset", &nom.gyro_offset},
                                                                      {"gyro_scale", &nom.gyro_scale},
                                                                      {"acc_offset", &nom.acc_offset},
                                                                      {"acc_scale", &nom.acc_scale}};
    for (const auto& [key, value] : entries) {
      const std::string where = std::string("units.nominal.") + key;
      if (!n.is_object() || !n.contains(key) || !n[key].is_array() || n[key].size() != 3) {
        throw InputError(path, 0, where + " must be 3 numbers");
      }
      for (int k = 0; k < 3; ++k) {
        if (!n[key][k].is_number()) throw InputError(path, 0, where + " must be 3 numbers");
        (*value)[k] = n[key][k].get<double>();
      }
      if (std::string(key).find("scale") != std::string::npos &&
          std::find(value->begin(), value->end(), 0.0) != value->end()) {
        throw InputError(path, 0, where + ": a scale must not be zero");
      }
    }
    u.nominal = nom;
  }
  if ((u.gyro_unit == "counts" || u.acc_unit == "counts") && !u.nominal) {
    throw InputError(path, 0, "units: counts without units.nominal");
  }
  return u;
}

}  // namespace

Params RunReport::Values() const {
  Params p;
  for (int i = 0; i < kNumParams; ++i) ParamRef(p, i) = parameters[i].value;
  return p;
}

void RunReport::SetValues(const Params& p) {
  for (int i = 0; i < kNumParams; ++i) parameters[i].value = ParamValue(p, i);
}

Extended RunReport::ExtendedValues() const {
  Extended e;
  for (int i = 0; i < kNumExtParams; ++i) e.At(i) = extended_parameters[i].value;
  e.modelled = extended_modelled;
  return e;
}

void RunReport::SetExtendedValues(const Extended& e) {
  for (int i = 0; i < kNumExtParams; ++i) extended_parameters[i].value = e.At(i);
  extended_modelled = e.modelled;
}

const RunReport* Report::FindRun(const std::string& name) const {
  for (const RunReport& r : runs) {
    if (r.name == name) return &r;
  }
  return nullptr;
}

std::string NaturalUnitsCsv() {
  std::string out = "parameter,sensor,field,unit,per_si,si_unit\n";
  for (int i = 0; i < kNumParams; ++i) {
    const ParamInfo& info = ParamTable()[i];
    const NaturalUnit u = NaturalUnitOf(info);
    const char* field = info.field == Field::kBias ? "bias" : info.field == Field::kScale ? "scale" : "misalign";
    out += std::string(info.name) + "," + (info.sensor == Sensor::kAcc ? "acc" : "gyro") + "," + field + "," +
           u.name + "," + FormatShortest(u.per_si) + "," + SiUnitOf(info) + "\n";
  }
  return out;
}

const RunReport& SelectRun(const Report& report, const std::string& path, const std::string& name) {
  std::string names;
  for (const RunReport& r : report.runs) names += (names.empty() ? "" : ", ") + r.name;
  if (name.empty()) {
    if (report.runs.size() != 1) {
      throw InputError(path, 0,
                       "holds " + std::to_string(report.runs.size()) + " runs (" + names + "): choose one with --run");
    }
    return report.runs[0];
  }
  const RunReport* run = report.FindRun(name);
  if (run == nullptr) throw InputError(path, 0, "has no run '" + name + "' (its runs: " + names + ")");
  return *run;
}

namespace {

// A = diag(1 + k) M of each triad must have an inverse to correct with:
// scale factors at -1 or axis angles near 90 deg make it singular and every
// corrected sample infinite or NaN.
void RequireInvertible(const RunReport& run, const std::string& path) {
  const Params p = run.Values();
  for (const auto& [triad, name] : {std::pair{&p.acc, "accelerometer"}, std::pair{&p.gyro, "gyro"}}) {
    const Eigen::JacobiSVD<Mat3<double>> svd(SensorMatrix(*triad));
    const Vec3<double> s = svd.singularValues();
    // A is near I for any IMU; a gain below a thousandth of nominal along
    // some direction is no sensor.
    if (s.allFinite() && s[2] > 1e-3) continue;
    throw InputError(path, 0,
                     "run '" + run.name + "': its " + name + " parameters make A = diag(1 + k) M singular " +
                         "(singular values " + FormatShortest(s[0]) + ", " + FormatShortest(s[1]) + ", " +
                         FormatShortest(s[2]) + "): no correction x = A^-1 (y - b) exists");
  }
}

// A run whose verdict is not failed passed the verdict's plausibility
// check for its grade; a value beyond what no IMU of any grade has (the
// loosest grade's limits, src/data/grade.h) was put there after: REPORT.json
// edited by hand, or a value written in natural units (ppm, deg/h, arcsec)
// where REPORT.json holds SI.
void RequirePlausibleValues(const RunReport& run, const std::string& path) {
  const Params p = run.Values();
  for (int i = 0; i < kNumParams; ++i) {
    const double value = ParamValue(p, i), limit = PlausibleLimit(UnitGrade::kConsumer, i);
    if (std::abs(value) <= limit) continue;  // NaN fails too
    const ParamInfo& info = ParamTable()[i];
    const std::string unit = std::string(SiUnitOf(info)) == "1" ? "" : std::string(" ") + SiUnitOf(info);
    throw InputError(path, 0,
                     "run '" + run.name + "': " + info.name + " = " + FormatShortest(value) + unit +
                         " is beyond what an IMU of any grade has (" + FormatShortest(limit) + unit +
                         " at most), yet its verdict is " +
                         (run.verdict ? VerdictName(run.verdict->verdict) : "not given") +
                         ": the file was edited, or holds a value in other units (REPORT.json is SI: a fraction, "
                         "not ppm; rad/s, not deg/h; rad, not arcsec)");
  }
}

}  // namespace

void RequireNotFailed(const Report& report, const RunReport* run, const std::string& path, bool allow,
                      const std::string& override) {
  const bool failed = run != nullptr ? run->verdict && run->verdict->verdict == Verdict::kFailed
                                     : report.verdict && *report.verdict == Verdict::kFailed;
  if (run != nullptr) {
    if (!failed) RequirePlausibleValues(*run, path);  // the more specific message first
    RequireInvertible(*run, path);
  }
  if (allow || !failed) return;
  std::string why;
  if (run != nullptr && !run->verdict->reasons.empty()) why = " (" + run->verdict->reasons.front() + ")";
  throw InputError(path, 0,
                   (run != nullptr ? "run '" + run->name + "'" : std::string("the calibration")) +
                       " has verdict failed" + why +
                       ": its parameters are not to be trusted, so they are not used; mend what the verdict names "
                       "and calibrate again (" + override + " uses them anyway, to look at what they do)");
}

double ThermalMarginC(const std::array<double, 2>& range_c) {
  return std::max(kThermalMarginC, kThermalMarginFraction * (range_c[1] - range_c[0]));
}

namespace {

// The temperatures a thermal calibration is used at without asking: its
// calibrated range widened by ThermalMarginC either side (absent: no range
// recorded, every temperature).
std::optional<std::array<double, 2>> UsableThermalRangeC(const ThermalReport& thermal) {
  const std::optional<std::array<double, 2>> range = thermal.CalibratedRangeC();
  if (!range) return std::nullopt;
  const double margin = ThermalMarginC(*range);
  return std::array<double, 2>{(*range)[0] - margin, (*range)[1] + margin};
}

}  // namespace

std::vector<std::array<double, 2>> UntestedThermalGapsC(const ThermalReport& thermal) {
  const std::optional<std::array<double, 2>> range = thermal.CalibratedRangeC();
  if (!range) return {};
  std::vector<std::array<double, 2>> runs;
  for (const ThermalRunTemperature& t : thermal.runs) runs.push_back(t.SpanC());
  std::sort(runs.begin(), runs.end());
  std::vector<std::array<double, 2>> merged;
  for (const std::array<double, 2>& r : runs) {
    if (!merged.empty() && r[0] <= merged.back()[1] + 0.5) {
      merged.back()[1] = std::max(merged.back()[1], r[1]);
    } else {
      merged.push_back(r);
    }
  }
  if (merged.size() < 3) return {};
  std::vector<double> gaps;
  for (size_t k = 0; k + 1 < merged.size(); ++k) gaps.push_back(merged[k + 1][0] - merged[k][1]);
  const double median = Median(gaps);
  const double margin = ThermalMarginC(*range);
  std::vector<std::array<double, 2>> out;
  for (size_t k = 0; k < gaps.size(); ++k) {
    if (gaps[k] > kThermalGapFactor * median && gaps[k] > 2.0 * margin) {
      out.push_back({merged[k][1] + margin, merged[k + 1][0] - margin});
    }
  }
  return out;
}

namespace {

// The untested gap holding temp_c, if any.
const std::array<double, 2>* GapHolding(const std::vector<std::array<double, 2>>& gaps, double temp_c) {
  for (const std::array<double, 2>& g : gaps) {
    if (temp_c > g[0] && temp_c < g[1]) return &g;
  }
  return nullptr;
}

}  // namespace

std::string OutsideThermalRange(const ThermalReport& thermal, double temp_c, const std::string& calibration_path) {
  const std::optional<std::array<double, 2>> usable = UsableThermalRangeC(thermal);
  if (!usable) return "";
  if (temp_c >= (*usable)[0] && temp_c <= (*usable)[1]) {
    const std::vector<std::array<double, 2>> gaps = UntestedThermalGapsC(thermal);
    const std::array<double, 2>* gap = GapHolding(gaps, temp_c);
    if (gap == nullptr) return "";
    const double margin = ThermalMarginC(*thermal.CalibratedRangeC());
    return FormatShortest(temp_c) + " degC lies between two soaks of the thermal calibration of " +
           calibration_path + " far apart for its others, " + Num("%.2f", (*gap)[0] - margin) + " and " +
           Num("%.2f", (*gap)[1] + margin) + " degC (untested " + Num("%.2f", (*gap)[0]) + " .. " +
           Num("%.2f", (*gap)[1]) + " degC, " + Num("%.3g", margin) +
           " degC in from each): its polynomials are the fit's continuation there, which no soak tested";
  }
  const std::array<double, 2> range = *thermal.CalibratedRangeC();
  const double margin = ThermalMarginC(range);
  return FormatShortest(temp_c) + " degC is outside the temperatures the thermal calibration of " +
         calibration_path + " was made over, " + Num("%.2f", range[0]) + " .. " + Num("%.2f", range[1]) +
         " degC (with " + Num("%.3g", margin) + " degC either side: the larger of " + Num("%g", kThermalMarginC) +
         " degC and " + Num("%g", 100.0 * kThermalMarginFraction) +
         " % of the range): its polynomials would be extrapolated there, where no soak tested them";
}

void RequireWithinThermalRange(const ThermalReport& thermal, const ImuLog& log, const std::string& log_path,
                               const std::string& calibration_path, bool allow, const std::string& override) {
  if (allow || !log.HasTemperature()) return;
  // The range once, the samples against its numbers; the text for the first outside only.
  const std::optional<std::array<double, 2>> usable = UsableThermalRangeC(thermal);
  if (!usable) return;
  const std::vector<std::array<double, 2>> gaps = UntestedThermalGapsC(thermal);
  const auto outside_range = [&](double temp_c) {
    return !(temp_c >= (*usable)[0] && temp_c <= (*usable)[1]) || GapHolding(gaps, temp_c) != nullptr;
  };
  size_t outside = 0, first = 0;
  double first_c = 0.0;
  std::string column;
  const bool two = !log.temp_acc_c.empty();
  for (size_t i = 0; i < log.size(); ++i) {
    for (int k = 0; k < (two ? 2 : 1); ++k) {
      const double temp_c = k == 0 ? log.temp_gyro_c[i] : log.temp_acc_c[i];
      if (!outside_range(temp_c)) continue;
      if (outside == 0) {
        first = i;
        first_c = temp_c;
        column = !two ? "temp_c" : (k == 0 ? "temp_gyro_c" : "temp_acc_c");
      }
      ++outside;
      break;
    }
  }
  if (outside == 0) return;
  const std::string what = "column '" + column + "': " + OutsideThermalRange(thermal, first_c, calibration_path) +
                           " (" + std::to_string(outside) + " of the " + std::to_string(log.size()) +
                           " samples are outside" + (gaps.empty() ? "" : " or in an untested gap") +
                           "); calibrate with a soak there, or " + override +
                           " to correct with them anyway";
  if (log_path.empty()) throw InputError("samples: row " + std::to_string(first) + ": " + what);
  throw InputError(log_path, log.line.empty() ? 0 : log.line[first], what);
}

static OrderedJson EstimateJson(const ParamEstimate& e) {
  OrderedJson p = {{"value", e.value}};
  if (e.has_sigma) p["sigma"] = e.sigma ? OrderedJson(*e.sigma) : OrderedJson(nullptr);
  if (!e.observable) {
    p["observable"] = false;
    p["reason"] = e.reason;
  }
  if (e.weakly_observed) {
    p["weakly_observed"] = true;
    if (e.observable) p["reason"] = e.reason;
  }
  return p;
}

// {"parameters": names, "matrix": rows} of a row-major correlation; NaN as null.
static OrderedJson CorrelationJson(const std::vector<std::string>& names, const std::vector<double>& correlation) {
  const size_t n = names.size();
  CHECK_EQ(correlation.size(), n * n);
  OrderedJson matrix = OrderedJson::array();
  for (size_t a = 0; a < n; ++a) {
    OrderedJson row = OrderedJson::array();
    for (size_t b = 0; b < n; ++b) {
      const double c = correlation[a * n + b];
      row.push_back(std::isfinite(c) ? OrderedJson(c) : OrderedJson(nullptr));
    }
    matrix.push_back(row);
  }
  return {{"parameters", names}, {"matrix", matrix}};
}

ThermalParams ThermalReport::Values() const {
  ThermalParams th;
  th.reference_c = reference_c;
  th.degree = degree;
  for (int i = 0; i < kNumParams; ++i) {
    for (int k = 0; k <= degree; ++k) ParamRef(k == 0 ? th.p0 : th.tc[k - 1], i) = coefficients[Index(i, k)].value;
  }
  for (size_t a = 0; a < gyro_bias_tdot.size(); ++a) th.gyro_bias_tdot[a] = gyro_bias_tdot[a].value;
  return th;
}

std::optional<std::array<double, 2>> ThermalReport::CalibratedRangeC() const {
  if (range_c) return range_c;
  if (runs.empty()) return std::nullopt;
  std::array<double, 2> r = runs[0].SpanC();
  for (const ThermalRunTemperature& t : runs) {
    const std::array<double, 2> span = t.SpanC();
    r[0] = std::min(r[0], span[0]);
    r[1] = std::max(r[1], span[1]);
  }
  return r;
}

std::array<double, 2> ThermalRunTemperature::SpanC() const {
  // fmin and fmax pass over a NaN (a statics' extreme not known).
  return {std::fmin(std::fmin(gyro_c, acc_c), lowest_c), std::fmax(std::fmax(gyro_c, acc_c), highest_c)};
}

std::optional<double> ThermalReport::SigmaAt(int param, double temp_c) const {
  const int n = kNumParams * (degree + 1);
  const auto g = ThermalPowers(temp_c - reference_c, degree);
  double var = 0.0;
  for (int a = 0; a <= degree; ++a) {
    for (int b = 0; b <= degree; ++b) {
      const ParamEstimate& ea = coefficients[Index(param, a)];
      const ParamEstimate& eb = coefficients[Index(param, b)];
      const double rho = correlation[Index(param, a) * n + Index(param, b)];
      if (!ea.sigma || !eb.sigma || !std::isfinite(rho)) return std::nullopt;
      var += g[a] * g[b] * rho * *ea.sigma * *eb.sigma;
    }
  }
  return std::sqrt(std::max(var, 0.0));
}

static OrderedJson ThermalJson(const ThermalReport& th) {
  OrderedJson j;
  j["reference_c"] = th.reference_c;
  j["degree"] = th.degree;
  j["degree_chosen_by"] = th.auto_degree ? "likelihood-ratio tests (--thermal_degree auto)" : "--thermal_degree";
  if (th.route != "runs") j["route"] = th.route;
  if (!th.group_degree.empty()) {
    OrderedJson groups = OrderedJson::object();
    for (int g = 0; g < kNumThermalGroups; ++g) groups[ThermalGroupName(kThermalGroups[g])] = th.group_degree[g];
    j["group_degrees"] = groups;
  }
  OrderedJson params = OrderedJson::object();
  std::vector<std::string> names;
  for (int i = 0; i < kNumParams; ++i) {
    for (int k = 0; k <= th.degree; ++k) {
      const ParamEstimate& e = th.coefficients[th.Index(i, k)];
      OrderedJson p = {{"value", e.value}, {"sigma", e.sigma ? OrderedJson(*e.sigma) : OrderedJson(nullptr)}};
      if (!e.observable) {
        p["observable"] = false;
        p["reason"] = e.reason;
      }
      names.push_back(ThermalCoefficientName(i, k));
      params[names.back()] = p;
    }
  }
  for (size_t a = 0; a < th.gyro_bias_tdot.size(); ++a) {
    const ParamEstimate& e = th.gyro_bias_tdot[a];
    params[ThermalTdotName(static_cast<int>(a))] = {
        {"value", e.value}, {"sigma", e.sigma ? OrderedJson(*e.sigma) : OrderedJson(nullptr)}};
  }
  j["parameters"] = params;
  OrderedJson runs = OrderedJson::object();
  for (const ThermalRunTemperature& r : th.runs) {
    runs[r.run] = {{"temperature_gyro_c", r.gyro_c}, {"temperature_acc_c", r.acc_c}, {"source", r.source}};
  }
  j["runs"] = runs;
  if (const auto range = th.CalibratedRangeC()) j["range_c"] = {(*range)[0], (*range)[1]};
  j["fit"] = {{"chi_square", th.chi_square}, {"degrees_of_freedom", th.degrees_of_freedom}, {"p_value", th.p_value}};
  if (!th.degree_tests.empty()) {
    OrderedJson tests = OrderedJson::array();
    for (const ThermalDegreeTest& t : th.degree_tests) {
      OrderedJson e = {{"degree", t.degree}, {"chi_square", t.chi_square}, {"degrees_of_freedom", t.degrees_of_freedom}};
      if (t.degree > 0) {
        e["delta_chi_square"] = t.delta_chi_square;
        e["delta_degrees_of_freedom"] = t.delta_degrees_of_freedom;
        e["p_value"] = t.p_value;
      }
      tests.push_back(e);
    }
    j["degree_tests"] = tests;
  }
  j["correlation"] = CorrelationJson(names, th.correlation);
  if (!th.notes.empty()) j["notes"] = th.notes;
  return j;
}

// A fit and its verdict (runs[].fit, pooled.fit); a closed-form method
// has the verdict only.
static OrderedJson FitJson(const std::optional<FitStats>& fit, const std::optional<VerdictResult>& verdict) {
  OrderedJson j = OrderedJson::object();
  if (fit) {
    j = {{"chi_square", fit->chi_square},
         {"degrees_of_freedom", fit->degrees_of_freedom},
         {"residuals", fit->residuals},
         {"noise", fit->noise}};
    if (fit->arw_rad_sqrt_s > 0.0) j["arw_rad_sqrt_s"] = fit->arw_rad_sqrt_s;
    if (fit->vrw_mps_sqrt_s > 0.0) j["vrw_mps_sqrt_s"] = fit->vrw_mps_sqrt_s;
    if (!fit->sigma_model.empty()) j["sigma_model"] = fit->sigma_model;
    if (!fit->termination.empty()) {
      j["termination"] = fit->termination;
      j["iterations"] = fit->iterations;
      j["final_gradient"] = fit->final_gradient;
      j["solver_report"] = fit->solver_report;
    }
  }
  if (verdict) {
    j["verdict"] = VerdictName(verdict->verdict);
    j["reasons"] = verdict->reasons;
    j["sigma_scale"] = verdict->sigma_scale;
  }
  return j;
}

static OrderedJson RunJson(const RunReport& run) {
    OrderedJson r;
    r["name"] = run.name;
    OrderedJson params = OrderedJson::object();
    for (int i = 0; i < kNumParams; ++i) params[ParamTable()[i].name] = EstimateJson(run.parameters[i]);
    for (int i = 0; i < kNumExtParams; ++i) {
      const ExtParamInfo& info = ExtendedParamTable()[i];
      if (run.extended_modelled & ExtGroupBit(info.group)) params[info.name] = EstimateJson(run.extended_parameters[i]);
    }
    r["parameters"] = params;
    if (run.fit || run.verdict) r["fit"] = FitJson(run.fit, run.verdict);
    if (!run.notes.empty()) r["notes"] = run.notes;
    if (!run.model_tests.empty()) {
      OrderedJson tests = OrderedJson::array();
      for (const ModelGroupTest& t : run.model_tests) {
        OrderedJson j = {{"group", t.group}, {"observable", t.observable}};
        if (!t.observable) j["reason"] = t.reason;
        j["dof"] = t.dof;
        if (t.tested) {
          j["chi_square_drop"] = t.chi_square_drop;
          j["misfit_scale"] = t.scale;
          j["p_value"] = t.p_value;
        }
        j["kept"] = t.kept;
        tests.push_back(j);
      }
      r["model_selection"] = tests;
    }
    if (!run.iterations.empty()) {
      r["iterations"] = OrderedJson::array();
      for (const Params& it : run.iterations) r["iterations"].push_back({{"parameters", ValuesJson(it)}});
    }
    if (run.sample_rate_hz > 0.0) r["sample_rate_hz"] = run.sample_rate_hz;
    if (!run.correlation.empty()) {
      std::vector<std::string> names;
      for (int i = 0; i < kNumParams; ++i) names.push_back(ParamTable()[i].name);
      r["correlation"] = CorrelationJson(names, run.correlation);
    }
    if (!run.residuals.empty()) {
      r["residuals"] = OrderedJson::array();
      for (const MeasurementFit& m : run.residuals) {
        r["residuals"].push_back({{"id", m.id}, {"type", m.type}, {"whitened", m.whitened}});
      }
    }
    if (!run.closed_form.empty()) {
      r["closed_form"] = OrderedJson::array();
      for (const IterationTrack& t : run.closed_form) {
        OrderedJson composed = OrderedJson::array();
        for (const Params& p : t.composed) composed.push_back({{"parameters", ValuesJson(p)}});
        r["closed_form"].push_back({{"method", t.method}, {"composed", composed}});
      }
    }
    return r;
}

std::vector<double> RunReport::Covariance() const {
  std::vector<double> cov;
  if (correlation.empty()) return cov;
  cov.assign(kNumParams * kNumParams, std::nan(""));
  for (int i = 0; i < kNumParams; ++i) {
    for (int k = 0; k < kNumParams; ++k) {
      const std::optional<double>& si = parameters[i].sigma;
      const std::optional<double>& sk = parameters[k].sigma;
      const double c = correlation[i * kNumParams + k];
      if (si && sk && std::isfinite(c)) cov[i * kNumParams + k] = c * *si * *sk;
    }
  }
  return cov;
}

std::string ReportJsonText(const Report& report) {
  OrderedJson root;
  root["method"] = report.method;
  if (!report.campaign.empty()) root["campaign"] = report.campaign;
  if (report.verdict) root["verdict"] = VerdictName(*report.verdict);
  if (report.units) root["units"] = UnitsJson(*report.units);
  root["runs"] = OrderedJson::array();
  for (const RunReport& run : report.runs) root["runs"].push_back(RunJson(run));
  if (!report.pooled.empty()) {
    OrderedJson pooled;
    pooled["shared"] = "scale factors and axis angles (one set for all runs); biases per run";
    if (report.pooled_fit || report.pooled_verdict) {
      pooled["fit"] = FitJson(report.pooled_fit, report.pooled_verdict);
      if (report.pooled_sharing && report.pooled_sharing->tested) {
        const SharingEvidence& t = *report.pooled_sharing;
        pooled["fit"]["sharing"] = {{"delta_chi_square", t.delta_chi_square},
                                    {"delta_degrees_of_freedom", t.delta_degrees_of_freedom},
                                    {"misfit_scale", t.misfit_scale},
                                    {"p_value", t.p_value}};
      }
    }
    pooled["runs"] = OrderedJson::array();
    for (const RunReport& run : report.pooled) pooled["runs"].push_back(RunJson(run));
    root["pooled"] = pooled;
  }
  if (report.run_to_run) {
    OrderedJson stats = OrderedJson::object();
    for (int i = 0; i < kNumParams; ++i) {
      const ParamRunStats& p = (*report.run_to_run)[i];
      OrderedJson e = {{"mean", p.mean}, {"std", p.std_dev}, {"min", p.min}, {"max", p.max}};
      if (p.has_sigma && p.degrees_of_freedom > 0) {
        e["weighted_mean"] = p.weighted_mean;
        e["chi_square"] = p.chi_square;
        e["degrees_of_freedom"] = p.degrees_of_freedom;
        e["p_value"] = p.p_value;
        e["differs_beyond_error_bars"] = p.differs;
      }
      stats[ParamTable()[i].name] = e;
    }
    root["run_to_run"] = stats;
  }
  if (report.thermal) root["thermal"] = ThermalJson(*report.thermal);
  return root.dump(2) + "\n";
}

void WriteReportJson(const Report& report, const std::string& path) {
  WriteFileAtomic(path, ReportJsonText(report));
}

Report ReadReportJson(const std::string& path) {
  const FileContents contents(path);
  return ParseReportJson(std::string(contents.view()), path);
}

// REPORT.json "thermal" (ThermalJson's keys; degree_tests and notes are not read back).
static ThermalReport ReadThermal(const nlohmann::json& j, const std::string& path) {
  if (!j.is_object()) throw InputError(path, 0, "thermal must be an object");
  ThermalReport th;
  th.reference_c = NumberAt(j, "reference_c", path, "thermal");
  const double degree = NumberAt(j, "degree", path, "thermal");
  if (!(degree >= 0 && degree <= kMaxThermalDegree && degree == std::floor(degree))) {
    throw InputError(path, 0, "thermal: degree must be 0, 1, 2 or 3");
  }
  th.degree = static_cast<int>(degree);
  if (!j.contains("parameters") || !j["parameters"].is_object()) throw InputError(path, 0, "thermal: no parameters");
  const int n = kNumParams * (th.degree + 1);
  th.coefficients.resize(n);
  for (int i = 0; i < kNumParams; ++i) {
    for (int k = 0; k <= th.degree; ++k) {
      const std::string name = ThermalCoefficientName(i, k);
      if (!j["parameters"].contains(name)) throw InputError(path, 0, "thermal: missing parameter '" + name + "'");
      const auto& p = j["parameters"][name];
      ParamEstimate& e = th.coefficients[th.Index(i, k)];
      e.value = NumberAt(p, "value", path, "thermal." + name);
      e.has_sigma = true;
      if (p.contains("sigma") && p["sigma"].is_number()) e.sigma = p["sigma"].get<double>();
      if (p.contains("observable") && p["observable"].is_boolean()) e.observable = p["observable"].get<bool>();
      if (p.contains("reason") && p["reason"].is_string()) e.reason = p["reason"].get<std::string>();
    }
  }
  const auto& params = j["parameters"];
  if (params.contains("gyro_bias_x_tdot")) {
    for (int a = 0; a < 3; ++a) {
      const std::string name = ThermalTdotName(a);
      if (!params.contains(name)) throw InputError(path, 0, "thermal: missing parameter '" + name + "'");
      ParamEstimate e;
      e.value = NumberAt(params[name], "value", path, "thermal." + name);
      e.has_sigma = true;
      if (params[name].contains("sigma") && params[name]["sigma"].is_number()) e.sigma = params[name]["sigma"].get<double>();
      th.gyro_bias_tdot.push_back(e);
    }
  }
  if (j.contains("route") && j["route"].is_string()) th.route = j["route"].get<std::string>();
  if (j.contains("group_degrees") && j["group_degrees"].is_object()) {
    for (ThermalGroup g : kThermalGroups) {
      const double d = NumberAt(j["group_degrees"], ThermalGroupName(g), path, "thermal.group_degrees");
      if (!(d >= 0 && d <= th.degree && d == std::floor(d))) {
        throw InputError(path, 0, std::string("thermal: group_degrees.") + ThermalGroupName(g) +
                                      " must be a whole number from 0 to the degree");
      }
      th.group_degree.push_back(static_cast<int>(d));
    }
  }
  if (j.contains("runs") && j["runs"].is_object()) {
    for (const auto& [name, r] : j["runs"].items()) {
      ThermalRunTemperature t;
      t.run = name;
      t.gyro_c = NumberAt(r, "temperature_gyro_c", path, "thermal.runs." + name);
      t.acc_c = NumberAt(r, "temperature_acc_c", path, "thermal.runs." + name);
      if (r.contains("source") && r["source"].is_string()) t.source = r["source"].get<std::string>();
      th.runs.push_back(t);
    }
  }
  if (j.contains("range_c")) {
    const auto& r = j["range_c"];
    if (!r.is_array() || r.size() != 2 || !r[0].is_number() || !r[1].is_number() ||
        !(r[0].get<double>() <= r[1].get<double>())) {
      throw InputError(path, 0, "thermal: range_c must be [lowest, highest], two numbers in degC");
    }
    th.range_c = std::array<double, 2>{r[0].get<double>(), r[1].get<double>()};
  }
  if (j.contains("fit") && j["fit"].is_object()) {
    th.chi_square = j["fit"].value("chi_square", 0.0);
    th.degrees_of_freedom = j["fit"].value("degrees_of_freedom", 0);
    th.p_value = j["fit"].value("p_value", 1.0);
  }
  th.correlation.assign(static_cast<size_t>(n) * n, std::nan(""));
  if (j.contains("correlation") && j["correlation"].is_object() && j["correlation"].contains("matrix")) {
    const auto& matrix = j["correlation"]["matrix"];
    if (!matrix.is_array() || matrix.size() != static_cast<size_t>(n)) {
      throw InputError(path, 0, "thermal: correlation.matrix must be " + std::to_string(n) + " rows");
    }
    for (int a = 0; a < n; ++a) {
      if (!matrix[a].is_array() || matrix[a].size() != static_cast<size_t>(n)) {
        throw InputError(path, 0, "thermal: correlation.matrix rows must hold " + std::to_string(n) + " numbers");
      }
      for (int b = 0; b < n; ++b) {
        if (matrix[a][b].is_number()) th.correlation[a * n + b] = matrix[a][b].get<double>();
      }
    }
  }
  return th;
}

Report ParseReportJson(const std::string& text, const std::string& path) {
  nlohmann::json root;
  try {
    root = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(path, 0, std::string("not valid JSON: ") + e.what());
  }
  Report report;
  if (!root.is_object() || !root.contains("runs") || !root["runs"].is_array()) {
    throw InputError(path, 0, "a report needs a 'runs' list");
  }
  report.method = root.value("method", "");
  report.campaign = root.value("campaign", "");
  if (root.contains("verdict")) {
    report.verdict = VerdictFromName(root.value("verdict", ""));
    if (!report.verdict) throw InputError(path, 0, "verdict must be ok, misfit or failed");
  }
  if (root.contains("units")) report.units = ReadUnits(root["units"], path);
  for (const auto& r : root["runs"]) {
    RunReport run;
    run.name = r.value("name", "");
    if (run.name.empty()) throw InputError(path, 0, "a run without a name");
    const std::string where = "run '" + run.name + "'";
    if (!r.contains("parameters")) throw InputError(path, 0, where + " has no parameters");
    run.SetValues(ReadValues(r["parameters"], path, where + " parameters"));
    auto read_estimate = [](const nlohmann::json& p, ParamEstimate& e) {
      if (p.contains("sigma")) {
        e.has_sigma = true;
        if (p["sigma"].is_number()) e.sigma = p["sigma"].get<double>();
      }
      if (p.contains("observable")) e.observable = p["observable"].get<bool>();
      if (p.contains("reason")) e.reason = p["reason"].get<std::string>();
      if (p.contains("weakly_observed")) e.weakly_observed = p["weakly_observed"].get<bool>();
    };
    for (int i = 0; i < kNumParams; ++i) read_estimate(r["parameters"][ParamTable()[i].name], run.parameters[i]);
    std::string missing;
    const auto& all = r["parameters"];
    run.SetExtendedValues(ExtendedFromNames(
        [&](const char* name) -> std::optional<double> {
          if (!all.contains(name)) return std::nullopt;
          return NumberAt(all[name], "value", path, where + " parameters." + name);
        },
        &missing));
    if (!missing.empty()) {
      throw InputError(path, 0,
                       where + " parameters: missing parameter '" + missing +
                           "' (an extended term's group is given whole)");
    }
    for (int i = 0; i < kNumExtParams; ++i) {
      if (run.extended_modelled & ExtGroupBit(ExtendedParamTable()[i].group)) {
        read_estimate(all[ExtendedParamTable()[i].name], run.extended_parameters[i]);
      }
    }
    if (r.contains("fit") && r["fit"].is_object() && r["fit"].contains("verdict")) {
      const std::optional<Verdict> v = VerdictFromName(r["fit"].value("verdict", ""));
      if (!v) throw InputError(path, 0, where + ": fit.verdict must be ok, misfit or failed");
      VerdictResult verdict;
      verdict.verdict = *v;
      if (r["fit"].contains("reasons") && r["fit"]["reasons"].is_array()) {
        for (const auto& reason : r["fit"]["reasons"]) {
          if (reason.is_string()) verdict.reasons.push_back(reason.get<std::string>());
        }
      }
      verdict.sigma_scale = r["fit"].value("sigma_scale", 1.0);
      run.verdict = verdict;
    }
    if (r.contains("fit") && r["fit"].is_object() && r["fit"].contains("chi_square")) {
      FitStats f;
      f.chi_square = r["fit"].value("chi_square", 0.0);
      f.degrees_of_freedom = r["fit"].value("degrees_of_freedom", 0);
      f.residuals = r["fit"].value("residuals", 0);
      f.noise = r["fit"].value("noise", "");
      f.arw_rad_sqrt_s = r["fit"].value("arw_rad_sqrt_s", 0.0);
      f.vrw_mps_sqrt_s = r["fit"].value("vrw_mps_sqrt_s", 0.0);
      f.sigma_model = r["fit"].value("sigma_model", "");
      f.termination = r["fit"].value("termination", "");
      f.iterations = r["fit"].value("iterations", 0);
      f.final_gradient = r["fit"].value("final_gradient", 0.0);
      f.solver_report = r["fit"].value("solver_report", "");
      run.fit = f;
    }
    if (r.contains("iterations")) {
      for (const auto& it : r["iterations"]) {
        if (!it.contains("parameters")) throw InputError(path, 0, where + ": an iteration without parameters");
        run.iterations.push_back(ReadValues(it["parameters"], path, where + " iteration"));
      }
    }
    run.sample_rate_hz = r.value("sample_rate_hz", 0.0);
    if (r.contains("correlation") && r["correlation"].is_object() && r["correlation"].contains("matrix")) {
      const auto& matrix = r["correlation"]["matrix"];
      if (!matrix.is_array() || matrix.size() != kNumParams) {
        throw InputError(path, 0, where + ": correlation.matrix must be 21 rows");
      }
      for (const auto& row : matrix) {
        if (!row.is_array() || row.size() != kNumParams) {
          throw InputError(path, 0, where + ": correlation.matrix rows must hold 21 numbers");
        }
        for (const auto& c : row) run.correlation.push_back(c.is_number() ? c.get<double>() : std::nan(""));
      }
    }
    if (r.contains("residuals") && r["residuals"].is_array()) {
      for (const auto& m : r["residuals"]) {
        MeasurementFit f;
        f.id = m.value("id", "");
        f.type = m.value("type", "");
        if (!m.contains("whitened") || !m["whitened"].is_array() || m["whitened"].size() != 3) {
          throw InputError(path, 0, where + ": a residual needs 3 whitened components");
        }
        for (int k = 0; k < 3; ++k) f.whitened[k] = m["whitened"][k].get<double>();
        run.residuals.push_back(f);
      }
    }
    if (r.contains("closed_form") && r["closed_form"].is_array()) {
      for (const auto& t : r["closed_form"]) {
        IterationTrack track;
        track.method = t.value("method", "");
        if (t.contains("composed")) {
          for (const auto& c : t["composed"]) {
            if (!c.contains("parameters")) throw InputError(path, 0, where + ": closed_form entry without parameters");
            track.composed.push_back(ReadValues(c["parameters"], path, where + " closed_form"));
          }
        }
        run.closed_form.push_back(std::move(track));
      }
    }
    report.runs.push_back(std::move(run));
  }
  if (root.contains("thermal")) report.thermal = ReadThermal(root["thermal"], path);
  return report;
}

std::string FormatRunTable(const RunReport& run, const Params* truth, const Extended* truth_extended) {
  std::string out;
  char buf[256];
  std::snprintf(buf, sizeof(buf), "%-18s %-7s", "parameter", "unit");
  out += buf;
  for (size_t k = 0; k < run.iterations.size(); ++k) {
    std::snprintf(buf, sizeof(buf), " %12s", ("iter " + std::to_string(k + 1)).c_str());
    out += buf;
  }
  std::snprintf(buf, sizeof(buf), " %12s", "estimate");
  out += buf;
  const bool sigma = std::any_of(run.parameters.begin(), run.parameters.end(),
                                 [](const ParamEstimate& e) { return e.has_sigma; });
  if (sigma) out += "     +- sigma";
  if (truth != nullptr) out += "        truth        error";
  out += "\n";
  // An estimate's value and, when the table has sigmas, its sigma.
  auto value_and_sigma = [&](const ParamEstimate& e, const NaturalUnit& u) {
    std::snprintf(buf, sizeof(buf), " %12.4f", e.value * u.per_si);
    out += buf;
    if (sigma) {
      if (e.sigma) {
        std::snprintf(buf, sizeof(buf), " +- %9.4f", *e.sigma * u.per_si);
      } else {
        std::snprintf(buf, sizeof(buf), " +- %9s", e.has_sigma ? "null" : "");
      }
      out += buf;
    }
  };
  for (int i = 0; i < kNumParams; ++i) {
    const ParamInfo& info = ParamTable()[i];
    const NaturalUnit u = NaturalUnitOf(info);
    std::snprintf(buf, sizeof(buf), "%-18s %-7s", info.name, u.name);
    out += buf;
    for (const Params& it : run.iterations) {
      std::snprintf(buf, sizeof(buf), " %12.4f", ParamValue(it, i) * u.per_si);
      out += buf;
    }
    const ParamEstimate& e = run.parameters[i];
    value_and_sigma(e, u);
    if (truth != nullptr) {
      const double t = ParamValue(*truth, i);
      std::snprintf(buf, sizeof(buf), " %12.4f %12.4f", t * u.per_si, (e.value - t) * u.per_si);
      out += buf;
    }
    if (!e.observable) {
      out += "  not observable: " + e.reason;
    } else if (e.weakly_observed) {
      out += "  " + e.reason;
    }
    out += "\n";
  }
  // The extended terms modelled (issue 16), after the 21.
  for (int i = 0; i < kNumExtParams; ++i) {
    const ExtParamInfo& info = ExtendedParamTable()[i];
    if (!(run.extended_modelled & ExtGroupBit(info.group))) continue;
    const NaturalUnit u = NaturalUnitOf(info.group);
    std::snprintf(buf, sizeof(buf), "%-18s %-7s", info.name, u.name);
    out += buf;
    for (size_t k = 0; k < run.iterations.size(); ++k) out += "             ";
    const ParamEstimate& e = run.extended_parameters[i];
    value_and_sigma(e, u);
    if (truth != nullptr) {
      if (truth_extended != nullptr && truth_extended->Has(info.group)) {
        const double t = truth_extended->At(i);
        std::snprintf(buf, sizeof(buf), " %12.4f %12.4f", t * u.per_si, (e.value - t) * u.per_si);
      } else {
        std::snprintf(buf, sizeof(buf), " %12s %12s", "-", "-");
      }
      out += buf;
    }
    if (!e.observable) out += "  not observable: " + e.reason;
    out += "\n";
  }
  return out;
}

std::string FormatCrossCheck(const RunReport& joint, const Params* sequential, const Params* scalar) {
  std::string out;
  char buf[320];
  std::snprintf(buf, sizeof(buf), "%-18s %-7s %12s %10s | %12s %8s %8s | %12s %8s %8s\n", "parameter", "unit",
                "joint", "+- sigma", "sequential", "d/sigma", "d %", "scalar", "d/sigma", "d %");
  out += buf;
  for (int i = 0; i < kNumParams; ++i) {
    const ParamInfo& info = ParamTable()[i];
    const NaturalUnit u = NaturalUnitOf(info);
    const ParamEstimate& e = joint.parameters[i];
    const double sigma = e.sigma.value_or(std::nan(""));
    std::snprintf(buf, sizeof(buf), "%-18s %-7s %12.4f %10.4f", info.name, u.name, e.value * u.per_si,
                  sigma * u.per_si);
    out += buf;
    for (const Params* other : {sequential, scalar}) {
      if (other == nullptr) {
        std::snprintf(buf, sizeof(buf), " | %12s %8s %8s", "n/a", "", "");
      } else {
        const double v = ParamValue(*other, i);
        const double d = v - e.value;
        std::snprintf(buf, sizeof(buf), " | %12.4f %8.2f %8.2f", v * u.per_si, d / sigma,
                      100.0 * d / std::abs(e.value));
      }
      out += buf;
    }
    out += "\n";
  }
  return out;
}

std::string FormatConvergence(const RunReport& joint, const std::vector<IterationTrack>& tracks,
                              std::string* csv) {
  std::string out;
  char buf[128];
  std::snprintf(buf, sizeof(buf), "%-18s", "parameter");
  out += buf;
  for (const IterationTrack& t : tracks) {
    for (size_t k = 0; k < t.composed.size(); ++k) {
      std::snprintf(buf, sizeof(buf), " %12s", (t.method.substr(0, 3) + " it" + std::to_string(k + 1)).c_str());
      out += buf;
    }
  }
  out += "\n";
  for (int i = 0; i < kNumParams; ++i) {
    std::snprintf(buf, sizeof(buf), "%-18s", ParamTable()[i].name);
    out += buf;
    const ParamEstimate& e = joint.parameters[i];
    const double sigma = e.sigma.value_or(std::nan(""));
    for (const IterationTrack& t : tracks) {
      for (size_t k = 0; k < t.composed.size(); ++k) {
        const double d = (ParamValue(t.composed[k], i) - e.value) / sigma;
        std::snprintf(buf, sizeof(buf), " %12.4f", d);
        out += buf;
        if (csv != nullptr) {
          char row[256];
          std::snprintf(row, sizeof(row), "%s,%s,%zu,%s,%.9g\n", joint.name.c_str(), t.method.c_str(), k + 1,
                        ParamTable()[i].name, d);
          *csv += row;
        }
      }
    }
    out += "\n";
  }
  return out;
}

}  // namespace simucal
