#include "problems/thermal_calibration.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <utility>

#include <Eigen/Eigenvalues>
#include <glog/logging.h>

#include "problems/jacobian_covariance.h"
#include "src/base/error.h"
#include "src/base/format.h"
#include "src/base/statistics.h"
#include "src/data/log_temperature.h"
#include "src/model/units.h"

namespace simucal {

namespace {

// What the user asked, for the messages: "--thermal_degree 3".
std::string Request(const ThermalOptions& o) {
  if (o.group_degree) return o.flag + " " + o.text;
  return o.flag + " " + (o.auto_degree ? std::string("auto") : std::to_string(o.degree));
}

// A run's thermometers in brief: its log's or, streamed, those its
// measurements' passes summed (m null: not yet measured, a log in memory
// only); absent without a column.
std::optional<LogTemperature> RunThermometers(const RunData& run, const RunMeasurements* m) {
  if (run.streamed()) {
    CHECK(m != nullptr) << "a streamed run's thermometers come with its measurements";
    return m->temperature;
  }
  if (!run.log.HasTemperature()) return std::nullopt;
  return LogTemperatureOf(run.log);
}

}  // namespace

void ParseThermalDegree(const std::string& text, const std::string& flag, ThermalOptions* options) {
  options->flag = flag;
  options->text = text;
  if (text.find('=') != std::string::npos) {
    // A degree per group: "acc_bias=3,gyro_bias=auto,other=1".
    std::array<int, kNumThermalGroups> degrees;
    degrees.fill(-2);  // not named
    std::optional<int> other;
    size_t begin = 0;
    while (begin <= text.size()) {
      const size_t end = std::min(text.find(',', begin), text.size());
      const std::string item = text.substr(begin, end - begin);
      begin = end + 1;
      const size_t eq = item.find('=');
      const std::string name = item.substr(0, eq), value = eq == std::string::npos ? "" : item.substr(eq + 1);
      int d = -1;
      if (value != "auto") {
        if (value.size() != 1 || value[0] < '0' || value[0] > '0' + kMaxThermalDegree) {
          throw InputError(flag + ": '" + item + "': a group's degree must be 0, 1, 2, 3 or auto (GROUP=DEGREE, "
                           "comma-separated)");
        }
        d = value[0] - '0';
      }
      if (name == "other") {
        other = d;
        continue;
      }
      bool known = false;
      for (int g = 0; g < kNumThermalGroups; ++g) {
        if (name != ThermalGroupName(kThermalGroups[g])) continue;
        if (degrees[g] != -2) throw InputError(flag + ": group '" + name + "' given twice");
        degrees[g] = d;
        known = true;
      }
      if (!known) {
        throw InputError(flag + ": unknown group '" + name +
                         "' (acc_bias, acc_scale, acc_misalign, gyro_bias, gyro_scale, gyro_misalign or other)");
      }
    }
    options->degree = 0;
    options->auto_degree = false;
    for (int& d : degrees) {
      if (d == -2) d = other.value_or(0);
      options->degree = std::max(options->degree, d);
      options->auto_degree = options->auto_degree || d == -1;
    }
    options->group_degree = degrees;
    return;
  }
  if (text == "auto") {
    options->auto_degree = true;
    return;
  }
  if (text.size() != 1 || text[0] < '0' || text[0] > '0' + kMaxThermalDegree) {
    throw InputError(flag + " must be 0, 1, 2, 3 or auto, not '" + text + "'");
  }
  options->degree = text[0] - '0';
}

ThermalRoute ParseThermalRoute(const std::string& text, const std::string& flag) {
  if (text == "auto") return ThermalRoute::kAuto;
  if (text == "runs") return ThermalRoute::kRuns;
  if (text == "joint") return ThermalRoute::kJoint;
  throw InputError(flag + " must be auto, runs or joint, not '" + text + "'");
}

double ThermalResolutionC(double thermometer_noise_c) {
  return std::max(kThermalResolutionNoise * thermometer_noise_c, kThermalResolutionFloorC);
}

int DistinctTemperatures(std::vector<double> temps_c, double resolution_c) {
  std::sort(temps_c.begin(), temps_c.end());
  int distinct = temps_c.empty() ? 0 : 1;
  for (size_t i = 1, first = 0; i < temps_c.size(); ++i) {
    if (temps_c[i] - temps_c[first] > resolution_c) {
      ++distinct;
      first = i;
    }
  }
  return distinct;
}

int CheckThermalSupport(const Campaign& campaign, const std::vector<const RunData*>& runs,
                        const ThermalOptions& options, const std::vector<const RunMeasurements*>& measured,
                        ThermalSupport* support) {
  CHECK(options.auto_degree || (options.degree >= 1 && options.degree <= kMaxThermalDegree));
  CHECK(measured.empty() || measured.size() == runs.size());
  std::vector<std::pair<double, std::string>> temps;
  // Each triad's temperature per run, in run order ([0] gyro, [1] acc).
  std::array<std::vector<std::pair<double, std::string>>, 2> triad_temps;
  std::vector<std::optional<LogTemperature>> thermometers;
  double noise_c = 0.0;
  bool two_thermometers = false;
  for (size_t r = 0; r < runs.size(); ++r) {
    const RunData* run = runs[r];
    thermometers.push_back(RunThermometers(*run, measured.empty() ? nullptr : measured[r]));
    const std::optional<LogTemperature>& th = thermometers.back();
    if (th && th->samples >= 2) {
      temps.push_back({th->mean_c, run->name});
      for (int k = 0; k < 2; ++k) triad_temps[k].push_back({th->triad_mean_c[k], run->name});
      noise_c = std::max(noise_c, th->noise_c);
      two_thermometers = two_thermometers || th->two_thermometers;
      continue;
    }
    const auto yaml = campaign.config.run_temperature_c.find(run->name);
    if (yaml == campaign.config.run_temperature_c.end()) {
      throw InputError(run->imu_path, 0,
                       Request(options) + ": run '" + run->name +
                           "' has no temperature: its log has no temp_c column (nor temp_gyro_c and temp_acc_c) "
                           "and campaign.yaml gives it no temperature_c (runs: - {name: " + run->name +
                           ", temperature_c: 25.0})");
    }
    temps.push_back({yaml->second, run->name});
    for (int k = 0; k < 2; ++k) triad_temps[k].push_back(temps.back());
  }
  std::sort(temps.begin(), temps.end());
  const double resolution_c = ThermalResolutionC(noise_c);
  // A run whose temperature drifts (the means of its tenths spread beyond
  // the resolution) contributes those means too: the joint route takes
  // each static at its own temperature. triad -1: both triads' mean.
  auto count = [&](int triad) {
    std::vector<double> counted;
    for (const auto& t : triad < 0 ? temps : triad_temps[triad]) counted.push_back(t.first);
    for (const std::optional<LogTemperature>& th : thermometers) {
      if (!th || th->tenths_c.empty()) continue;
      const std::vector<double>& tenths = triad < 0 ? th->tenths_c : th->triad_tenths_c[triad];
      const auto [lo, hi] = std::minmax_element(tenths.begin(), tenths.end());
      if (*hi - *lo > resolution_c) counted.insert(counted.end(), tenths.begin(), tenths.end());
    }
    return DistinctTemperatures(std::move(counted), resolution_c);
  };
  const int distinct = count(-1);
  auto list = [](const std::vector<std::pair<double, std::string>>& ts) {
    std::string listed;
    for (const auto& [t, name] : ts) listed += (listed.empty() ? "" : ", ") + name + " " + Num("%.2f", t);
    return listed + " degC";
  };
  const std::string listed = list(temps);
  const std::string resolution_text =
      "runs within " + Num("%.3g", resolution_c) + " degC count as one temperature: " +
      Num("%g", kThermalResolutionNoise) + " times the thermometer noise, " + Num("%.3g", noise_c) +
      " degC, or " + Num("%g", kThermalResolutionFloorC) + " degC";
  if (distinct < 2) {
    throw InputError(campaign.dir, 0,
                     Request(options) + ": the temperature is constant over the runs (" + listed + "; " +
                         resolution_text +
                         "): no thermal coefficient can be estimated; the campaign supports degree 0 only "
                         "(calibrate without --thermal_degree, or add runs at other temperatures)");
  }
  int supported = std::min(kMaxThermalDegree, distinct - 1);
  if (!options.auto_degree && options.degree > supported) {
    throw InputError(campaign.dir, 0,
                     Request(options) + ": a polynomial of degree " + std::to_string(options.degree) + " needs " +
                         std::to_string(options.degree + 1) + " distinct temperatures, the runs have " +
                         std::to_string(distinct) + " (" + listed + "; " + resolution_text +
                         "): the campaign supports degree " + std::to_string(supported) + " at most");
  }
  std::array<int, 2> triad_distinct = {distinct, distinct};
  // Two thermometers: each triad's parameters are taken at its own
  // (RunTemperatureOf), so each must vary on its own. A thermometer stuck
  // or unconnected in one triad still moves both triads' mean with the
  // other's, passing the checks above, and its triad's coefficients came
  // out not determined with a verdict ok (and the values at T0 of its
  // constant reading exported as the table at every temperature).
  if (two_thermometers) {
    static constexpr const char* kColumn[2] = {"temp_gyro_c", "temp_acc_c"};
    static constexpr const char* kTriad[2] = {"gyro", "accelerometer"};
    for (int k = 0; k < 2; ++k) {
      triad_distinct[k] = count(k);
      if (triad_distinct[k] < 2) {
        throw InputError(campaign.dir, 0,
                         Request(options) + ": " + kColumn[k] + " is constant over the runs (" +
                             list(triad_temps[k]) + "; " + resolution_text + ") while " + kColumn[1 - k] +
                             " varies (" + list(triad_temps[1 - k]) + "): a thermometer stuck or unconnected; the " +
                             kTriad[k] + " parameters' thermal coefficients cannot be estimated from it. Check that "
                             "thermometer and its column, or, when both triads are at one temperature, give the "
                             "logs the working thermometer alone as temp_c");
      }
      std::vector<std::pair<double, std::string>> sorted = triad_temps[k];
      std::sort(sorted.begin(), sorted.end());
      const int triad_supported = std::min(kMaxThermalDegree, triad_distinct[k] - 1);
      if (!options.auto_degree && options.degree > triad_supported) {
        throw InputError(campaign.dir, 0,
                         Request(options) + ": a polynomial of degree " + std::to_string(options.degree) + " needs " +
                             std::to_string(options.degree + 1) + " distinct temperatures, " + kColumn[k] +
                             " has " + std::to_string(triad_distinct[k]) + " over the runs (" + list(sorted) + "; " +
                             resolution_text + "): the campaign supports degree " + std::to_string(triad_supported) +
                             " at most");
      }
      supported = std::min(supported, triad_supported);
    }
  }
  if (support != nullptr) {
    support->resolution_c = resolution_c;
    support->distinct_gyro = triad_distinct[0];
    support->distinct_acc = triad_distinct[1];
  }
  return supported;
}

ThermalRunTemperature RunTemperatureOf(const Campaign& campaign, const RunData& run, const RunMeasurements& m) {
  ThermalRunTemperature out;
  out.run = run.name;
  double gyro = 0.0, acc = 0.0, duration = 0.0, lo = 0.0, hi = 0.0;
  for (const StaticMeasurement& s : m.statics) {
    if (!s.temp_gyro_c) continue;
    const double mid = 0.5 * (*s.temp_gyro_c + *s.temp_acc_c);
    lo = duration == 0.0 ? mid : std::min(lo, mid);
    hi = duration == 0.0 ? mid : std::max(hi, mid);
    out.lowest_c = std::fmin(out.lowest_c, std::fmin(*s.temp_gyro_c, *s.temp_acc_c));
    out.highest_c = std::fmax(out.highest_c, std::fmax(*s.temp_gyro_c, *s.temp_acc_c));
    gyro += *s.temp_gyro_c * s.duration_s;
    acc += *s.temp_acc_c * s.duration_s;
    duration += s.duration_s;
  }
  if (duration > 0.0) {
    out.gyro_c = gyro / duration;
    out.acc_c = acc / duration;
    out.statics_span_c = hi - lo;
    const bool two = run.streamed() ? m.temperature && m.temperature->two_thermometers : !run.log.temp_acc_c.empty();
    out.source = two ? "imu.csv temp_gyro_c and temp_acc_c, the statics' mean" : "imu.csv temp_c, the statics' mean";
    return out;
  }
  const std::optional<LogTemperature> th = RunThermometers(run, &m);
  if (th && th->samples >= 2) {
    out.gyro_c = out.acc_c = th->mean_c;
    out.source = "imu.csv, the log's mean";
    return out;
  }
  const auto yaml = campaign.config.run_temperature_c.find(run.name);
  if (yaml == campaign.config.run_temperature_c.end()) {
    throw InputError(run.imu_path, 0, "run '" + run.name + "' has no temperature for the thermal fit");
  }
  out.gyro_c = out.acc_c = yaml->second;
  out.source = "campaign.yaml temperature_c";
  return out;
}

ThermalReport FitThermal(const std::vector<RunReport>& runs, const std::vector<ThermalRunTemperature>& temps,
                         int degree) {
  CHECK(degree >= 0 && degree <= kMaxThermalDegree);
  std::array<int, kNumThermalGroups> all;
  all.fill(degree);
  ThermalReport out = FitThermalGroups(runs, temps, all);
  out.group_degree.clear();
  return out;
}

ThermalReport FitThermalGroups(const std::vector<RunReport>& runs, const std::vector<ThermalRunTemperature>& temps,
                               const std::array<int, kNumThermalGroups>& group_degree) {
  CHECK_EQ(runs.size(), temps.size());
  const int degree = *std::max_element(group_degree.begin(), group_degree.end());
  CHECK(degree >= 0 && degree <= kMaxThermalDegree);
  ThermalReport out;
  out.group_degree.assign(group_degree.begin(), group_degree.end());
  out.degree = degree;
  out.runs = temps;
  std::vector<double> mid;
  for (const ThermalRunTemperature& t : temps) mid.push_back(0.5 * (t.gyro_c + t.acc_c));
  out.reference_c = ThermalReferenceC(mid);
  const int cols = kNumParams * (degree + 1);
  // The modelled coefficients (k up to the group's degree) are the columns.
  std::vector<int> column(cols, -1);
  int n_modelled = 0;
  for (int i = 0; i < kNumParams; ++i) {
    for (int k = 0; k <= degree; ++k) {
      if (k <= group_degree[static_cast<int>(ThermalGroupOf(i))]) column[out.Index(i, k)] = n_modelled++;
    }
  }

  // Per run, its estimates whitened by the inverse square root of their
  // covariance over the parameters it determines (sigma not null).
  std::vector<Eigen::MatrixXd> blocks;
  std::vector<Eigen::VectorXd> ys;
  int rows = 0;
  for (size_t r = 0; r < runs.size(); ++r) {
    const RunReport& run = runs[r];
    if (run.correlation.size() != static_cast<size_t>(kNumParams * kNumParams)) {
      throw InputError("thermal fit: run '" + run.name +
                       "' has no covariance of its parameters (the thermal fit needs --method joint)");
    }
    std::vector<int> valid;
    for (int i = 0; i < kNumParams; ++i) {
      const ParamEstimate& e = run.parameters[i];
      if (e.sigma && std::isfinite(*e.sigma) && *e.sigma > 0.0) valid.push_back(i);
    }
    const int nv = static_cast<int>(valid.size());
    Eigen::MatrixXd corr(nv, nv);
    Eigen::VectorXd sigma(nv), p(nv);
    for (int a = 0; a < nv; ++a) {
      sigma[a] = *run.parameters[valid[a]].sigma;
      p[a] = run.parameters[valid[a]].value;
      for (int b = 0; b < nv; ++b) corr(a, b) = run.correlation[valid[a] * kNumParams + valid[b]];
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(corr);
    const Eigen::VectorXd& lambda = eig.eigenvalues();
    const double floor = kSingularValueFloor * (nv > 0 ? lambda.maxCoeff() : 0.0);
    std::vector<int> keep;
    for (int k = 0; k < nv; ++k) {
      if (lambda[k] > floor) keep.push_back(k);
    }
    // L = Lambda^-1/2 U^T D^-1 over the kept directions: L^T L = C^+.
    Eigen::MatrixXd l(keep.size(), nv);
    for (size_t k = 0; k < keep.size(); ++k) {
      l.row(k) = eig.eigenvectors().col(keep[k]).transpose() / std::sqrt(lambda[keep[k]]);
    }
    l = l * sigma.cwiseInverse().asDiagonal();
    // The design: parameter valid[a] of this run is sum_k dT^k c_k.
    const auto gyro_powers = ThermalPowers(temps[r].gyro_c - out.reference_c, degree);
    const auto acc_powers = ThermalPowers(temps[r].acc_c - out.reference_c, degree);
    Eigen::MatrixXd h = Eigen::MatrixXd::Zero(nv, n_modelled);
    for (int a = 0; a < nv; ++a) {
      const auto& powers = ParamTable()[valid[a]].sensor == Sensor::kAcc ? acc_powers : gyro_powers;
      for (int k = 0; k <= degree; ++k) {
        const int c = column[out.Index(valid[a], k)];
        if (c >= 0) h(a, c) = powers[k];
      }
    }
    blocks.push_back(l * h);
    ys.push_back(l * p);
    rows += static_cast<int>(keep.size());
  }
  Eigen::MatrixXd j(rows, n_modelled);
  Eigen::VectorXd y(rows);
  for (size_t b = 0, row = 0; b < blocks.size(); row += blocks[b].rows(), ++b) {
    j.middleRows(row, blocks[b].rows()) = blocks[b];
    y.segment(row, blocks[b].rows()) = ys[b];
  }
  const JacobianCovariance jc = CovarianceOfJacobian(j);
  const Eigen::VectorXd x = jc.covariance * (j.transpose() * y);
  out.chi_square = (j * x - y).squaredNorm();
  const int determined = static_cast<int>(std::count(jc.deficient.begin(), jc.deficient.end(), false));
  out.degrees_of_freedom = rows - determined;
  out.p_value = out.degrees_of_freedom > 0 ? ChiSquareUpperTail(out.chi_square, out.degrees_of_freedom) : 1.0;
  out.coefficients.resize(cols);
  for (int index = 0; index < cols; ++index) {
    ParamEstimate& e = out.coefficients[index];
    const int c = column[index];
    e.has_sigma = true;
    if (c < 0) {
      const int g = static_cast<int>(ThermalGroupOf(index / (degree + 1)));
      e.value = 0.0;
      e.observable = false;
      e.reason = std::string("not modelled: group ") + ThermalGroupName(kThermalGroups[g]) + " at degree " +
                 std::to_string(group_degree[g]);
      continue;
    }
    e.value = x[c];
    if (jc.deficient[c]) {
      e.observable = false;
      e.reason = "not determined by the runs' estimates at their temperatures (too few runs observe it)";
    } else {
      e.sigma = std::sqrt(jc.covariance(c, c));
    }
  }
  out.correlation.assign(static_cast<size_t>(cols) * cols, std::nan(""));
  for (int a = 0; a < cols; ++a) {
    for (int b = 0; b < cols; ++b) {
      if (out.coefficients[a].sigma && out.coefficients[b].sigma) {
        out.correlation[a * cols + b] =
            jc.covariance(column[a], column[b]) / (*out.coefficients[a].sigma * *out.coefficients[b].sigma);
      }
    }
  }
  if (out.degrees_of_freedom > 0 && out.p_value < kThermalDegreeTestP) {
    out.notes.push_back("the runs' estimates scatter about the polynomials beyond their sigmas (chi-square " +
                        Num("%.1f", out.chi_square) + " for " + std::to_string(out.degrees_of_freedom) +
                        " degrees of freedom, p = " + Num("%.2g", out.p_value) +
                        "): structure left over, from a higher degree, run-to-run changes beyond the thermal "
                        "model, or drift inside the runs");
  }
  for (const ThermalRunTemperature& t : temps) {
    if (t.statics_span_c > 1.0) {
      out.notes.push_back("run " + t.run + ": its statics span " + Num("%.2f", t.statics_span_c) +
                          " degC; its parameters are taken at their mean (drift inside a run is not modelled)");
    }
  }
  return out;
}

namespace {

// --thermal_degree auto for the whole model: the highest degree whose
// likelihood-ratio test against the one below is significant.
ThermalReport ChooseDegree(const std::function<ThermalReport(int)>& fit, int max_degree) {
  std::vector<ThermalReport> fits;
  std::vector<ThermalDegreeTest> tests;
  int chosen = 0;
  for (int d = 0; d <= max_degree; ++d) {
    fits.push_back(fit(d));
    ThermalDegreeTest t;
    t.degree = d;
    t.chi_square = fits[d].chi_square;
    t.degrees_of_freedom = fits[d].degrees_of_freedom;
    if (d > 0) {
      t.delta_chi_square = fits[d - 1].chi_square - t.chi_square;
      t.delta_degrees_of_freedom = fits[d - 1].degrees_of_freedom - t.degrees_of_freedom;
      t.p_value = t.delta_degrees_of_freedom > 0 ? ChiSquareUpperTail(t.delta_chi_square, t.delta_degrees_of_freedom) : 1.0;
      if (t.p_value < kThermalDegreeTestP) chosen = d;
    }
    tests.push_back(t);
  }
  ThermalReport out = fits[chosen];
  out.auto_degree = true;
  out.degree_tests = tests;
  return out;
}

}  // namespace

ThermalReport ChooseGroupDegrees(const std::function<ThermalReport(const std::array<int, kNumThermalGroups>&)>& fit,
                                 std::array<int, kNumThermalGroups> group_degree, int max_degree) {
  const std::array<int, kNumThermalGroups> given = group_degree;
  for (int& d : group_degree) d = d < 0 ? max_degree : std::min(d, max_degree);
  std::vector<std::string> lines;
  for (int g = 0; g < kNumThermalGroups; ++g) {
    if (given[g] >= 0) continue;
    int chosen = 0;
    std::string line = std::string("--thermal_degree ") + ThermalGroupName(kThermalGroups[g]) + "=auto:";
    ThermalReport previous;
    for (int d = 0; d <= max_degree; ++d) {
      group_degree[g] = d;
      ThermalReport f = fit(group_degree);
      if (d > 0) {
        const double delta = previous.chi_square - f.chi_square;
        const int ddof = previous.degrees_of_freedom - f.degrees_of_freedom;
        const double p = ddof > 0 ? ChiSquareUpperTail(delta, ddof) : 1.0;
        if (p < kThermalDegreeTestP) chosen = d;
        line += " degree " + std::to_string(d) + " against " + std::to_string(d - 1) + " " + Num("%.1f", delta) +
                " for " + std::to_string(ddof) + " dof, p = " + Num("%.2g", p) + ";";
      }
      previous = std::move(f);
    }
    group_degree[g] = chosen;
    lines.push_back(line + " chose degree " + std::to_string(chosen));
  }
  ThermalReport out = fit(group_degree);
  out.auto_degree = std::any_of(given.begin(), given.end(), [](int d) { return d < 0; });
  out.group_degree.assign(group_degree.begin(), group_degree.end());
  out.notes.insert(out.notes.begin(), lines.begin(), lines.end());
  return out;
}

ThermalReport CalibrateThermal(const std::vector<RunReport>& runs, const std::vector<ThermalRunTemperature>& temps,
                               const ThermalOptions& options, int max_degree) {
  if (options.group_degree) {
    return ChooseGroupDegrees(
        [&](const std::array<int, kNumThermalGroups>& d) { return FitThermalGroups(runs, temps, d); },
        *options.group_degree, max_degree);
  }
  if (!options.auto_degree) return FitThermal(runs, temps, options.degree);
  return ChooseDegree([&](int d) { return FitThermal(runs, temps, d); }, max_degree);
}

ThermalJointRun ThermalJointRunOf(const Campaign& campaign, const RunData& run, const RunMeasurements& m,
                                  JointInput input) {
  ThermalJointRun out;
  out.name = run.name;
  out.input = std::move(input);
  out.input.measurements = &m;
  const std::optional<LogTemperature> th = RunThermometers(run, &m);
  const bool column = th.has_value();
  const double noise_c = column ? th->noise_c : 0.0;
  // The least-squares slope of the gyro thermometer over (t0, t1]: a
  // streamed run's from its passes, in RunMeasurements order.
  auto slope = [&](bool turn, size_t k, double t0, double t1) {
    if (!column) return TemperatureSlope();
    if (run.streamed()) return (turn ? th->turn_slope : th->static_slope).at(k);
    return TemperatureSlopeOf(run.log, t0, t1);
  };
  std::optional<double> fallback;
  if (!column) {
    const auto yaml = campaign.config.run_temperature_c.find(run.name);
    if (yaml == campaign.config.run_temperature_c.end()) {
      throw InputError(run.imu_path, 0, "run '" + run.name + "' has no temperature for the thermal fit");
    }
    fallback = yaml->second;
  }
  for (size_t k = 0; k < m.statics.size(); ++k) {
    const StaticMeasurement& s = m.statics[k];
    out.static_gyro_c.push_back(s.temp_gyro_c ? *s.temp_gyro_c : *fallback);
    out.static_acc_c.push_back(s.temp_acc_c ? *s.temp_acc_c : *fallback);
    const TemperatureSlope rate = slope(false, k, s.t_start, s.t_end);
    out.static_rate_c_per_s.push_back(rate.rate_c_per_s);
    // White noise of noise_c: the slope's 1-sigma.
    out.static_rate_sigma_c_per_s.push_back(rate.stt_s2 > 0.0 ? noise_c / std::sqrt(rate.stt_s2) : 0.0);
  }
  for (size_t k = 0; k < m.turns.size(); ++k) {
    const TurnMeasurement& t = m.turns[k];
    out.turn_gyro_c.push_back(t.temp_gyro_c ? *t.temp_gyro_c : *fallback);
    out.turn_rate_c_per_s.push_back(slope(true, k, t.t_start, t.t_end).rate_c_per_s);
  }
  return out;
}

void CheckThermalRate(const Campaign& campaign, const std::vector<ThermalJointRun>& runs, const ThermalOptions& options) {
  if (!options.gyro_bias_tdot) return;
  double lo = 1e300, hi = -1e300, noise = 0.0;
  for (const ThermalJointRun& r : runs) {
    for (size_t s = 0; s < r.static_rate_c_per_s.size(); ++s) {
      lo = std::min(lo, r.static_rate_c_per_s[s]);
      hi = std::max(hi, r.static_rate_c_per_s[s]);
      noise = std::max(noise, r.static_rate_sigma_c_per_s[s]);
    }
  }
  const double resolution = std::max(kThermalResolutionNoise * noise, 1e-6);
  const std::string what = "--thermal_tdot (gyro_bias_i_tdot, the gyro biases per degC/s): ";
  const std::string rates = "the statics' temperature rates lie in " + Num("%.3g", lo * 60.0) + " .. " +
                            Num("%.3g", hi * 60.0) + " degC/min, resolved to " + Num("%.2g", resolution * 60.0) +
                            " degC/min (" + Num("%g", kThermalResolutionNoise) + " times a static rate's sigma from "
                            "the thermometer noise, or 6e-5 degC/min)";
  if (!(hi > lo) || std::max(std::abs(lo), std::abs(hi)) <= resolution) {
    throw InputError(campaign.dir, 0, what + "the temperature does not change inside any run (soaks; " + rates +
                                          "): the rate term needs ramps; calibrate without --thermal_tdot");
  }
  if (hi - lo <= resolution) {
    throw InputError(campaign.dir, 0, what + "every static changes temperature at the same rate (" + rates +
                                          "): the term is then a constant bias; add runs or phases at another "
                                          "rate (a ramp down, a soak) or calibrate without --thermal_tdot");
  }
}

void NoteUntestedDegree(const ThermalSupport& support, ThermalReport* th) {
  std::array<int, 2> distinct = {support.distinct_gyro, support.distinct_acc};  // [0] gyro, [1] acc
  if (th->route != "joint") {
    for (int k = 0; k < 2; ++k) {
      std::vector<double> temps;
      for (const ThermalRunTemperature& t : th->runs) temps.push_back(k == 0 ? t.gyro_c : t.acc_c);
      distinct[k] = DistinctTemperatures(std::move(temps), support.resolution_c);
    }
  }
  struct Untested {
    std::string group;
    int degree, temperatures;
  };
  std::vector<Untested> untested;
  for (ThermalGroup g : kThermalGroups) {
    const int d = th->GroupDegree(g);
    const bool acc = g == ThermalGroup::kAccBias || g == ThermalGroup::kAccScale || g == ThermalGroup::kAccMisalign;
    const int n = distinct[acc ? 1 : 0];
    if (d >= 1 && n <= d + 1) untested.push_back({ThermalGroupName(g), d, n});
  }
  if (untested.empty()) return;
  auto through = [](const Untested& u) {
    return "degree " + std::to_string(u.degree) + " through " + std::to_string(u.temperatures) + " temperatures";
  };
  const bool one = untested.size() == static_cast<size_t>(kNumThermalGroups) &&
                   std::all_of(untested.begin(), untested.end(), [&](const Untested& u) {
                     return u.degree == untested[0].degree && u.temperatures == untested[0].temperatures;
                   });
  std::string what;
  if (one) {
    what = through(untested[0]);
  } else {
    for (const Untested& u : untested) what += (what.empty() ? "" : ", ") + u.group + " " + through(u);
  }
  const std::string chi_square =
      th->degrees_of_freedom == 0 ? " (the fit's chi-square, 0 for 0 degrees of freedom, tests nothing)" : "";
  th->notes.push_back("the degree is untested (" + what +
                      "): N temperatures determine a polynomial of degree N - 1 exactly, so nothing here tests that "
                      "the unit's parameters are polynomials of that degree, and the sigmas assume they are" +
                      chi_square +
                      "; between and beyond the soaks the parameters are off by however much the unit departs from "
                      "the polynomials. One more soak temperature would test it");
}

void NoteUntestedGaps(ThermalReport* th) {
  for (const std::array<double, 2>& gap : UntestedThermalGapsC(*th)) {
    th->notes.push_back("the soaks leave " + Num("%.2f", gap[0]) + " .. " + Num("%.2f", gap[1]) +
                        " degC untested (two soaks far apart for the others' spacing): the polynomials there are "
                        "the fit's continuation between them, so apply, export and the Python module refuse "
                        "temperatures inside it (--allow_extrapolation to use them anyway); a soak in the gap "
                        "would test it");
  }
}

bool TemperatureDriftsInsideRuns(const std::vector<ThermalRunTemperature>& temps) {
  return std::any_of(temps.begin(), temps.end(),
                     [](const ThermalRunTemperature& t) { return t.statics_span_c > kThermalDriftC; });
}

bool UseThermalJoint(const ThermalOptions& options, const std::vector<ThermalRunTemperature>& temps) {
  if (options.route != ThermalRoute::kAuto) return options.route == ThermalRoute::kJoint;
  return options.gyro_bias_tdot || TemperatureDriftsInsideRuns(temps);
}

ThermalReport CalibrateThermalJoint(const std::vector<ThermalJointRun>& runs, const std::vector<RunReport>& reports,
                                    const std::vector<ThermalRunTemperature>& temps, const ThermalOptions& options,
                                    int max_degree, const JointOptions& joint_options) {
  // T0 and the start: the runs' route at degree 0 (their weighted mean).
  const ThermalParams start = FitThermal(reports, temps, 0).Values();
  auto fit = [&](const std::array<int, kNumThermalGroups>& degrees) {
    ThermalJointSpec spec;
    spec.reference_c = start.reference_c;
    spec.group_degree = degrees;
    spec.gyro_bias_tdot = options.gyro_bias_tdot;
    ThermalReport r = SolveThermalJoint(runs, spec, start, joint_options);
    r.runs = temps;
    return r;
  };
  auto uniform = [&](int d) {
    std::array<int, kNumThermalGroups> all;
    all.fill(d);
    return fit(all);
  };
  if (options.group_degree) {
    return ChooseGroupDegrees(fit, *options.group_degree, max_degree);
  }
  if (!options.auto_degree) return uniform(options.degree);
  return ChooseDegree(uniform, max_degree);
}

std::string FormatThermal(const ThermalReport& th, const ThermalParams* truth_given) {
  // The truth's polynomials about the fit's T0 (the same polynomials).
  std::optional<ThermalParams> about;
  if (truth_given) about = truth_given->About(th.reference_c);
  const ThermalParams* truth = about ? &*about : nullptr;
  std::string text = "\nthermal model over " + std::to_string(th.runs.size()) +
                     " runs: p(T) = p0 + c1 dT + c2 dT^2 + c3 dT^3 to degree " + std::to_string(th.degree) +
                     ", dT = T - T0, T0 = " + Num("%.2f", th.reference_c) + " degC" +
                     (th.auto_degree ? " (degree by likelihood-ratio tests)" : "") + "\n";
  text += th.route == "joint"
              ? "route: joint (one problem over every static and turn of every run, each at its own temperature)\n"
              : "route: runs (each run's estimates at its temperature)\n";
  if (!th.group_degree.empty()) {
    text += "degree per group:";
    for (int g = 0; g < kNumThermalGroups; ++g) {
      text += std::string(" ") + ThermalGroupName(kThermalGroups[g]) + " " + std::to_string(th.group_degree[g]);
    }
    text += "\n";
  }
  text += "run temperatures (gyro/acc, degC):";
  for (const ThermalRunTemperature& t : th.runs) {
    text += " " + t.run + " " + Num("%.2f", t.gyro_c) + (t.acc_c != t.gyro_c ? "/" + Num("%.2f", t.acc_c) : "");
  }
  text += "\n";
  for (const ThermalDegreeTest& t : th.degree_tests) {
    text += "  degree " + std::to_string(t.degree) + ": chi-square " + Num("%.1f", t.chi_square) + " (" +
            std::to_string(t.degrees_of_freedom) + " dof)";
    if (t.degree > 0) {
      text += ", against degree " + std::to_string(t.degree - 1) + " " + Num("%.1f", t.delta_chi_square) + " for " +
              std::to_string(t.delta_degrees_of_freedom) + " dof, p = " + Num("%.2g", t.p_value);
    }
    text += "\n";
  }
  text += "fit: chi-square " + Num("%.1f", th.chi_square) + " for " + std::to_string(th.degrees_of_freedom) +
          " degrees of freedom" + (th.degrees_of_freedom > 0 ? ", p = " + Num("%.2g", th.p_value) : "") + "\n";
  char buf[256];
  std::snprintf(buf, sizeof(buf), "%-18s %-7s", "parameter", "unit");
  text += buf;
  for (int k = 0; k <= th.degree; ++k) {
    std::snprintf(buf, sizeof(buf), " %12s %10s", k == 0 ? "at T0" : ("tc" + std::to_string(k) + "/degC^" + std::to_string(k)).c_str(),
                  "+- sigma");
    text += buf;
  }
  text += truth ? "   (est - truth) / sigma\n" : "\n";
  for (int i = 0; i < kNumParams; ++i) {
    const NaturalUnit u = NaturalUnitOf(ParamTable()[i]);
    std::snprintf(buf, sizeof(buf), "%-18s %-7s", ParamTable()[i].name, u.name);
    text += buf;
    std::string z;
    for (int k = 0; k <= th.degree; ++k) {
      const ParamEstimate& e = th.coefficients[th.Index(i, k)];
      const std::string sigma = e.sigma ? Num("%10.4g", *e.sigma * u.per_si) : std::string("      null");
      std::snprintf(buf, sizeof(buf), " %12.4g %s", e.value * u.per_si, sigma.c_str());
      text += buf;
      if (truth && e.sigma) {
        const double t = k == 0 ? ParamValue(truth->p0, i) : (k <= truth->degree ? ParamValue(truth->tc[k - 1], i) : 0.0);
        z += Num(" %6.2f", (e.value - t) / *e.sigma);
      }
    }
    text += (truth ? "  " + z : "") + "\n";
  }
  for (size_t a = 0; a < th.gyro_bias_tdot.size(); ++a) {
    // deg/h per degC/min.
    constexpr double kPerSi = 3600.0 / kDegToRad / 60.0;
    const ParamEstimate& e = th.gyro_bias_tdot[a];
    std::snprintf(buf, sizeof(buf), "%-18s %-7s %12.4g %s", ThermalTdotName(static_cast<int>(a)).c_str(), "dh/Cmin",
                  e.value * kPerSi, e.sigma ? Num("%10.4g", *e.sigma * kPerSi).c_str() : "      null");
    text += buf;
    if (truth && e.sigma) text += Num("     %6.2f", (e.value - truth->gyro_bias_tdot[a]) / *e.sigma);
    text += "\n";
  }
  for (const std::string& note : th.notes) text += "note: " + note + "\n";
  return text;
}

}  // namespace simucal
