// The Python module's C++ side, simucal._core (pybind11): a front end
// beside tools/, calling the same library functions as the command line.
//   load_campaign  LoadCampaign (src/data/io)
//   calibrate      CalibrateCampaign (problems/campaign_calibration), then
//                  ReportJsonText (src/report/report): REPORT.json's text
//   report_arrays  ParseReportJson: values, sigmas, covariance as numpy
//   apply          SelectRun, ApplyInputUnits (src/report/apply),
//                  ApplyCalibration (src/data/sensor_units)
//   simulate       Simulate, WriteSimulatedCampaign (src/sim)
// Options arrive as keyword arguments (python/simucal/__init__.py names and
// documents them) and are checked here, as tools/ checks its flags. Errors
// the data can cause are simucal.InputError (a ValueError) with the
// library's message; NumericalError likewise.
#include <array>
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "problems/campaign_calibration.h"
#include "src/base/error.h"
#include "src/data/campaign.h"
#include "src/data/grade.h"
#include "src/data/io/campaign_io.h"
#include "src/data/sensor_units.h"
#include "src/model/params.h"
#include "src/noise/noise_json.h"
#include "src/report/apply.h"
#include "src/report/report.h"
#include "src/sim/simulator.h"

namespace py = pybind11;

namespace simucal {
namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

Array Vector(const std::vector<double>& v) {
  Array a(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

Array Matrix(const std::vector<double>& v, py::ssize_t rows, py::ssize_t cols) {
  Array a({rows, cols});
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

// The numpy side of one run of a report, in ParamTable() order: values,
// sigmas (NaN where the method gives none or it is null) and the
// covariance (None without a correlation, NaN where a sigma is null).
py::dict RunArrays(const RunReport& run) {
  std::vector<double> values(kNumParams), sigmas(kNumParams);
  for (int i = 0; i < kNumParams; ++i) {
    values[i] = run.parameters[i].value;
    sigmas[i] = run.parameters[i].sigma.value_or(std::nan(""));
  }
  py::dict d;
  d["values"] = Vector(values);
  d["sigmas"] = Vector(sigmas);
  const std::vector<double> cov = run.Covariance();
  d["covariance"] = cov.empty() ? py::object(py::none()) : py::object(Matrix(cov, kNumParams, kNumParams));
  // Verdict (issue 13, src/report/verdict): runs[].fit.verdict and
  // fit.reasons reach Python through REPORT.json's text (ReportJsonText)
  // once the report writes them; nothing to add here.
  return d;
}

py::tuple ReportArrays(const Report& report) {
  py::list runs, pooled;
  for (const RunReport& r : report.runs) runs.append(RunArrays(r));
  for (const RunReport& r : report.pooled) pooled.append(RunArrays(r));
  return py::make_tuple(runs, pooled);
}

py::dict UnitsDict(const SensorUnits& u) {
  py::dict d;
  d["output"] = OutputKindName(u.output);
  d["gyro_unit"] = u.gyro_unit;
  d["acc_unit"] = u.acc_unit;
  if (u.nominal) {
    py::dict n;
    n["gyro_offset"] = u.nominal->gyro_offset;
    n["gyro_scale"] = u.nominal->gyro_scale;
    n["acc_offset"] = u.nominal->acc_offset;
    n["acc_scale"] = u.nominal->acc_scale;
    d["nominal"] = n;
  }
  return d;
}

const RunData& FindRun(const Campaign& c, const std::string& name) { return *SelectRuns(c, name).front(); }

// A run's samples as an N x 7 array: t, then the six columns in SI.
Array Samples(const ImuLog& log) {
  Array a({static_cast<py::ssize_t>(log.size()), py::ssize_t{7}});
  double* p = a.mutable_data();
  for (size_t i = 0; i < log.size(); ++i, p += 7) {
    p[0] = log.t[i];
    std::copy(log.v[i].begin(), log.v[i].end(), p + 1);
  }
  return a;
}

OutputKind ParseKind(const std::string& kind) {
  if (kind == "rate") return OutputKind::kRate;
  if (kind == "increment") return OutputKind::kIncrement;
  throw InputError("kind must be rate or increment, not '" + kind + "'");
}

// An N x 7 array (t and the six sample columns) as a log of `kind`, checked
// as imu.csv is read: 2 samples or more, finite, t strictly ascending. With
// thermal, N x 8 (then temp_c) or N x 9 (temp_gyro_c, temp_acc_c).
ImuLog LogFromArray(const Array& samples, OutputKind kind, bool thermal = false) {
  const py::ssize_t cols = samples.ndim() == 2 ? samples.shape(1) : 0;
  if (samples.ndim() != 2 || (thermal ? cols != 8 && cols != 9 : cols != 7)) {
    throw InputError(std::string("samples: an N x ") +
                     (thermal ? "8 array is needed (t, the six sample columns and temp_c; or N x 9 with temp_gyro_c "
                                "and temp_acc_c)"
                              : "7 array is needed (t and the six sample columns)") +
                     ", not a " + std::to_string(samples.ndim()) + "-dimensional one" +
                     (samples.ndim() == 2 ? " of " + std::to_string(samples.shape(1)) + " columns" : ""));
  }
  const py::ssize_t n = samples.shape(0);
  if (n < 2) throw InputError("samples: " + std::to_string(n) + " row(s); at least 2 are needed");
  ImuLog log;
  log.kind = kind;
  log.t.resize(n);
  log.v.resize(n);
  log.line.resize(n);
  if (cols > 7) log.temp_gyro_c.resize(n);
  if (cols > 8) log.temp_acc_c.resize(n);
  const double* p = samples.data();
  for (py::ssize_t i = 0; i < n; ++i, p += cols) {
    for (int k = 0; k < cols; ++k) {
      if (!std::isfinite(p[k])) throw InputError("samples: row " + std::to_string(i) + ": a value is not finite");
    }
    // The thermometer columns get imu.csv's checks, in its words: a
    // temperature in kelvin (300) would otherwise be used as degC.
    for (int k = 7; k < cols; ++k) {
      const std::string implausible = ImplausibleTemperature(p[k]);
      if (!implausible.empty()) {
        const char* name = cols == 8 ? "temp_c" : (k == 7 ? "temp_gyro_c" : "temp_acc_c");
        throw InputError("samples: row " + std::to_string(i) + ": column '" + name + "': " + implausible);
      }
    }
    if (cols > 7) log.temp_gyro_c[i] = p[7];
    if (cols > 8) log.temp_acc_c[i] = p[8];
    if (i > 0 && !(p[0] > log.t[i - 1])) {
      throw InputError("samples: row " + std::to_string(i) + ": t is not after the row before");
    }
    log.t[i] = p[0];
    std::copy(p + 1, p + 7, log.v[i].begin());
    log.line[i] = static_cast<int>(i);
  }
  return log;
}

std::array<double, 3> Triple(const py::handle& value, const std::string& key) {
  const std::vector<double> v = value.cast<std::vector<double>>();
  if (v.size() != 3) throw InputError("nominal." + key + ": 3 numbers (x, y, z) are needed");
  return {v[0], v[1], v[2]};
}

// {"gyro_offset": [3], "gyro_scale": [3], "acc_offset": [3], "acc_scale": [3]}
// as campaign.yaml imu.nominal; a key left out keeps the identity.
NominalConversion NominalFromDict(const py::dict& d) {
  NominalConversion n;
  for (const auto& [key, value] : d) {
    const std::string k = key.cast<std::string>();
    if (k == "gyro_offset") {
      n.gyro_offset = Triple(value, k);
    } else if (k == "gyro_scale") {
      n.gyro_scale = Triple(value, k);
    } else if (k == "acc_offset") {
      n.acc_offset = Triple(value, k);
    } else if (k == "acc_scale") {
      n.acc_scale = Triple(value, k);
    } else {
      throw InputError("nominal: unknown key '" + k + "' (known: gyro_offset, gyro_scale, acc_offset, acc_scale)");
    }
  }
  return n;
}

}  // namespace
}  // namespace simucal

PYBIND11_MODULE(_core, m) {
  using namespace simucal;
  m.doc() = "simucal's library (C++): see the simucal package for the documented functions";
  py::register_exception<InputError>(m, "InputError", PyExc_ValueError);
  py::register_exception<NumericalError>(m, "NumericalError", PyExc_ArithmeticError);

  m.def("parameter_names", [] {
    std::vector<std::string> names;
    for (const ParamInfo& p : ParamTable()) names.push_back(p.name);
    return names;
  });

  py::class_<Campaign, std::shared_ptr<Campaign>>(m, "Campaign")
      .def_readonly("dir", &Campaign::dir)
      .def_property_readonly("runs",
                             [](const Campaign& c) {
                               std::vector<std::string> names;
                               for (const RunData& r : c.runs) names.push_back(r.name);
                               return names;
                             })
      .def_property_readonly("kind", [](const Campaign& c) { return OutputKindName(c.config.output); })
      .def_property_readonly("units", [](const Campaign& c) { return UnitsDict(c.config.Units()); })
      .def_property_readonly("plan",
                             [](const Campaign& c) -> py::object {
                               if (!c.plan) return py::none();  // a handheld session
                               py::list steps;
                               for (const Step& s : c.plan->steps) {
                                 steps.append(py::make_tuple(s.id, s.is_static() ? "static" : "rotation"));
                               }
                               return std::move(steps);
                             })
      .def_property_readonly("site",
                             [](const Campaign& c) {
                               py::dict d;
                               d["latitude_deg"] = c.config.latitude_deg ? py::cast(*c.config.latitude_deg)
                                                                         : py::object(py::none());
                               d["height_m"] = c.site.height_m;
                               d["gravity_mps2"] = c.site.gravity_mps2;
                               return d;
                             })
      .def_property_readonly("truth",
                             [](const Campaign& c) -> py::object {
                               if (!c.truth) return py::none();
                               py::dict d;
                               for (const auto& [name, t] : c.truth->runs) {
                                 std::vector<double> v(kNumParams);
                                 for (int i = 0; i < kNumParams; ++i) v[i] = ParamValue(t.params, i);
                                 d[py::str(name)] = Vector(v);
                               }
                               return std::move(d);
                             })
      .def("samples", [](const Campaign& c, const std::string& run) { return Samples(FindRun(c, run).log); },
           py::arg("run"))
      .def(
          "segments",
          [](const Campaign& c, const std::string& run) -> py::object {
            const RunData& r = FindRun(c, run);
            if (!r.segments) return py::none();
            py::list rows;
            for (const Segment& s : r.segments->rows) rows.append(py::make_tuple(s.step, s.t_start, s.t_end));
            return std::move(rows);
          },
          py::arg("run"))
      .def("__repr__", [](const Campaign& c) {
        return "<simucal.Campaign '" + c.dir + "': " + std::to_string(c.runs.size()) + " run(s), " +
               OutputKindName(c.config.output) + (c.plan ? "" : ", handheld") + ">";
      });

  m.def(
      "load_campaign",
      [](const std::string& dir, const std::string& cache_dir) {
        LoadOptions options;
        options.cache_dir = cache_dir;
        std::vector<std::string> warnings;
        auto campaign = std::make_shared<Campaign>();
        {
          py::gil_scoped_release release;
          *campaign = LoadCampaign(dir, options, &warnings);
          // imu.noise_json: as calibrate does (its notes among the warnings).
          const std::string notes = ResolveNoiseJson(campaign->dir, &campaign->config);
          if (!notes.empty()) warnings.push_back(notes);
        }
        return py::make_tuple(campaign, warnings);
      },
      py::arg("dir"), py::arg("cache_dir") = "");

  m.def(
      "calibrate",
      [](const Campaign& campaign, const std::string& method_name, const std::string& run, int iterations,
         bool pooled, double robust_loss, int threads, bool scalar_all_statics, bool scalar_programmed,
         bool programmed_azimuth, bool series_in_direct, const std::string& thermal_degree,
         const std::string& thermal_route, bool thermal_tdot) {
        CampaignCalibrationOptions o;
        ParseThermalDegree(thermal_degree, "thermal_degree", &o.thermal);
        o.thermal.route = ParseThermalRoute(thermal_route, "thermal_route");
        o.thermal.gyro_bias_tdot = thermal_tdot;
        if (!ParseCalibrationMethod(method_name, &o.method)) {
          throw InputError("method must be joint, sequential or scalar, not '" + method_name + "'");
        }
        if (iterations < 1 || iterations > 20) throw InputError("iterations must be between 1 and 20");
        if (!(robust_loss >= 0.0)) throw InputError("robust_loss must not be negative");
        if (threads < 1) throw InputError("threads must be 1 or more");
        o.closed_form.iterations = iterations;
        o.closed_form.scalar_all_statics = scalar_all_statics;
        o.closed_form.scalar_programmed = scalar_programmed;
        o.closed_form.programmed_azimuth = programmed_azimuth;
        o.closed_form.series_in_direct = series_in_direct;
        o.joint.robust_loss_scale = robust_loss;
        o.run = run;
        o.pooled = pooled;
        o.threads = threads;
        std::optional<CampaignCalibration> c;
        {
          py::gil_scoped_release release;
          c = CalibrateCampaign(campaign, o);
        }
        return py::make_tuple(ReportJsonText(c->report), c->text, ReportArrays(c->report));
      },
      py::arg("campaign"), py::arg("method"), py::arg("run"), py::arg("iterations"), py::arg("pooled"),
      py::arg("robust_loss"), py::arg("threads"), py::arg("scalar_all_statics"), py::arg("scalar_programmed"),
      py::arg("programmed_azimuth"), py::arg("series_in_direct"), py::arg("thermal_degree"),
      py::arg("thermal_route") = "auto", py::arg("thermal_tdot") = false);

  m.def(
      "report_arrays",
      [](const std::string& text, const std::string& origin) { return ReportArrays(ParseReportJson(text, origin)); },
      py::arg("text"), py::arg("origin"));

  m.def(
      "apply",
      [](const std::string& report_text, const std::string& origin, const Array& samples, const std::string& run,
         const std::string& kind, bool in_si, const std::string& campaign_dir, bool to_input_units, bool thermal,
         bool allow_failed, bool allow_extrapolation) {
        if (kind.empty() && in_si) {
          throw InputError("kind (rate or increment) is needed with in_units='si': the report's units say it "
                           "only for the samples it was calibrated with");
        }
        const Report report = ParseReportJson(report_text, origin);
        if (thermal && !report.thermal) {
          throw InputError(origin, 0, "thermal: no thermal calibration in this report (calibrate thermal_degree)");
        }
        if (thermal) RequireNotFailed(report, nullptr, origin, allow_failed, "allow_failed=True");
        const SensorUnits units = ApplyInputUnits(report, origin, in_si, campaign_dir);
        ImuLog log = LogFromArray(samples, kind.empty() ? units.output : ParseKind(kind), thermal);
        if (thermal) {
          for (const RunReport& r : report.runs) {
            if (!r.ExtendedValues().Any()) continue;
            throw InputError(origin, 0, "thermal: run '" + r.name + "' also holds extended terms, which the "
                             "thermal calibration does not model; apply without thermal");
          }
          RequireWithinThermalRange(*report.thermal, log, "", origin, allow_extrapolation,
                                    "allow_extrapolation=True");
          ApplyThermalCalibration(report.thermal->Values(), units, to_input_units, &log, origin);
        } else {
          const RunReport& r = SelectRun(report, origin, run);
          RequireNotFailed(report, &r, origin, allow_failed, "allow_failed=True");
          ApplyCalibration(r.Values(), units, to_input_units, &log, r.ExtendedValues(), origin);
        }
        return Samples(log);
      },
      py::arg("report_text"), py::arg("origin"), py::arg("samples"), py::arg("run"), py::arg("kind"),
      py::arg("in_si"), py::arg("campaign_dir"), py::arg("to_input_units"), py::arg("thermal"),
      py::arg("allow_failed"), py::arg("allow_extrapolation") = false);

  const SimulatorOptions d;
  m.def(
      "simulate",
      [](const std::string& out, int runs, uint64_t seed, const std::string& preset, double rate_hz,
         const std::string& output, double static_s, double turn_s, double move_s, double pad_s,
         double roughness_deg, std::optional<double> turn_axis_roughness_deg, double turn_angle_rel,
         std::optional<double> arw_deg_sqrt_h, std::optional<double> vrw_mps_sqrt_h, bool noise_free,
         double spread_bias, double spread_other, double bias_instability_acc_ug,
         double bias_instability_gyro_deg_h, double bias_tau_s, double latitude_deg, double height_m,
         std::optional<double> gravity_mps2, const std::string& plan, const std::string& gyro_unit,
         const std::string& acc_unit, std::optional<py::dict> nominal, bool gzip,
         const std::vector<double>& temperatures_c, int thermal_true_degree, double thermal_magnitude,
         double thermometer_noise_c, const std::vector<double>& ramp_c_per_min, std::optional<double> settle_from_c,
         double settle_tau_s, double overshoot, double thermometer_lag_s, double gyro_bias_tdot) {
        SimulatorOptions o;
        o.preset = preset;
        o.runs = runs;
        o.seed = seed;
        o.rate_hz = rate_hz;
        o.output = ParseKind(output);
        o.static_s = static_s;
        o.turn_s = turn_s;
        o.move_s = move_s;
        o.pad_s = pad_s;
        o.roughness_deg = roughness_deg;
        o.turn_axis_roughness_deg = turn_axis_roughness_deg;
        o.turn_angle_rel = turn_angle_rel;
        NoiseSpec noise = Preset(preset).noise;
        if (arw_deg_sqrt_h) noise.arw_deg_sqrt_h = *arw_deg_sqrt_h;
        if (vrw_mps_sqrt_h) noise.vrw_mps_sqrt_h = *vrw_mps_sqrt_h;
        if (noise_free) noise = NoiseSpec{};
        o.noise = noise;
        o.spread_bias = spread_bias;
        o.spread_other = spread_other;
        const BiasInstabilitySpec bias{bias_instability_acc_ug, bias_instability_gyro_deg_h, bias_tau_s};
        o.bias_instability_acc_mps2 = bias.acc_mps2();
        o.bias_instability_gyro_radps = bias.gyro_radps();
        o.bias_tau_s = bias_tau_s;
        o.latitude_deg = latitude_deg;
        o.height_m = height_m;
        o.gravity_mps2 = gravity_mps2;
        if (!plan.empty()) o.plan = ReadPlanYaml(plan);
        o.gyro_unit = gyro_unit;
        o.acc_unit = acc_unit;
        if (nominal) o.nominal = NominalFromDict(*nominal);
        // Thermal (issue 17): as simulate's flags of the same names.
        o.temperatures_c = temperatures_c;
        o.thermal_degree = thermal_true_degree;
        o.thermal_magnitude = thermal_magnitude;
        o.thermometer_noise_c = thermometer_noise_c;
        o.ramp_c_per_min = ramp_c_per_min;
        o.settle_from_c = settle_from_c;
        o.settle_tau_s = settle_tau_s;
        o.overshoot = overshoot;
        o.thermometer_lag_s = thermometer_lag_s;
        o.gyro_bias_tdot = gyro_bias_tdot;
        py::gil_scoped_release release;
        WriteSimulatedCampaign(Simulate(o), out, gzip);
      },
      py::arg("out"), py::arg("runs") = d.runs, py::arg("seed") = d.seed, py::arg("preset") = d.preset,
      py::arg("rate_hz") = d.rate_hz, py::arg("output") = OutputKindName(d.output), py::arg("static_s") = d.static_s,
      py::arg("turn_s") = d.turn_s, py::arg("move_s") = d.move_s, py::arg("pad_s") = d.pad_s,
      py::arg("roughness_deg") = d.roughness_deg, py::arg("turn_axis_roughness_deg") = py::none(),
      py::arg("turn_angle_rel") = d.turn_angle_rel, py::arg("arw_deg_sqrt_h") = py::none(),
      py::arg("vrw_mps_sqrt_h") = py::none(), py::arg("noise_free") = false, py::arg("spread_bias") = d.spread_bias,
      py::arg("spread_other") = d.spread_other, py::arg("bias_instability_acc_ug") = 0.0,
      py::arg("bias_instability_gyro_deg_h") = 0.0, py::arg("bias_tau_s") = d.bias_tau_s,
      py::arg("latitude_deg") = d.latitude_deg, py::arg("height_m") = d.height_m,
      py::arg("gravity_mps2") = py::none(), py::arg("plan") = "", py::arg("gyro_unit") = d.gyro_unit,
      py::arg("acc_unit") = d.acc_unit, py::arg("nominal") = py::none(), py::arg("gzip") = false,
      py::arg("temperatures_c") = std::vector<double>{}, py::arg("thermal_true_degree") = d.thermal_degree,
      py::arg("thermal_magnitude") = d.thermal_magnitude, py::arg("thermometer_noise_c") = d.thermometer_noise_c,
      py::arg("ramp_c_per_min") = std::vector<double>{}, py::arg("settle_from_c") = py::none(),
      py::arg("settle_tau_s") = d.settle_tau_s, py::arg("overshoot") = d.overshoot,
      py::arg("thermometer_lag_s") = d.thermometer_lag_s, py::arg("gyro_bias_tdot") = d.gyro_bias_tdot);
}
