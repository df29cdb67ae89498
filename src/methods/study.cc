#include "src/methods/study.h"

#include "src/base/parallel.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <optional>

#include "src/base/error.h"
#include "src/sim/random.h"
#include "src/model/sensor_model.h"

namespace simucal {

namespace {

constexpr uint64_t kStudyStream = 13;

struct Group {
  const char* name;
  Sensor sensor;
  Field field;
  bool Has(int i) const {
    return ParamTable()[i].sensor == sensor && ParamTable()[i].field == field;
  }
};
const Group kGroups[6] = {{"acc bias", Sensor::kAcc, Field::kBias},     {"acc scale", Sensor::kAcc, Field::kScale},
                          {"acc angles", Sensor::kAcc, Field::kMisalign}, {"gyro bias", Sensor::kGyro, Field::kBias},
                          {"gyro scale", Sensor::kGyro, Field::kScale},   {"gyro angles", Sensor::kGyro, Field::kMisalign}};

// One campaign, every method.
struct TrialOutcome {
  Params truth;
  struct PerMethod {
    std::array<Params, 2> simulated_error, predicted_error;  // composed calibration - truth (or the bound)
    std::array<std::array<Relation, kNumParams>, 2> relation{};
    std::array<Params, 2> change, predicted_change;  // what iterations 1 and 2 found
    bool simulated = true;  // simulated_error and change hold the method's run
  };
  std::vector<PerMethod> methods;
};

Params Difference(const Params& a, const Params& b) {
  Params d;
  for (int i = 0; i < kNumParams; ++i) ParamRef(d, i) = ParamValue(a, i) - ParamValue(b, i);
  return d;
}

bool AllFirstOrder(const AnalyticPrediction& p) {
  for (const PredictedIteration& it : p.iterations) {
    for (Relation r : it.relation) {
      if (r != Relation::kFirstOrder) return false;
    }
  }
  return true;
}

TrialOutcome RunTrial(const AccuracyStudyOptions& options, double roughness_deg, int trial) {
  SimulatorOptions so = StudySimulatorOptions(options, roughness_deg, trial);
  const bool subset = options.simulated_trials > 0;
  // With a subset the truth comes first, without samples; the samples
  // only when some method needs them.
  so.truth_only = subset;
  SimulatedCampaign c = Simulate(so);
  const AnalyticScene scene = MakeAnalyticScene(c.plan, c.site, c.runs[0].truth, so.turn_s);
  TrialOutcome out;
  out.truth = c.runs[0].truth.params;
  std::vector<ClosedFormOptions> cfo;
  std::vector<AnalyticPrediction> predictions;
  std::vector<bool> run_method;
  for (const StudyMethod& method : options.methods) {
    ClosedFormOptions co;
    co.iterations = 2;
    co.scalar_programmed = method.scalar_programmed;
    co.skip_stages_without_input = options.skip_stages_without_input;
    AnalyticPrediction p;
    try {
      p = PredictClosedForm(method.method, out.truth, scene, co);
    } catch (const InputError&) {
      // A stage without input has no relation: no prediction at all.
      if (!options.skip_stages_without_input) throw;
      p.iterations.resize(2);
      p.composed.assign(2, out.truth);
    }
    run_method.push_back(!subset || (trial < options.simulated_trials && !AllFirstOrder(p)));
    cfo.push_back(co);
    predictions.push_back(p);
  }
  if (subset && std::find(run_method.begin(), run_method.end(), true) != run_method.end()) {
    so.truth_only = false;
    c = Simulate(so);
  }
  std::optional<RunMeasurements> m;
  for (size_t j = 0; j < options.methods.size(); ++j) {
    const AnalyticPrediction& p = predictions[j];
    TrialOutcome::PerMethod pm;
    pm.simulated = run_method[j];
    std::vector<Params> composed(2, out.truth);
    ClosedFormResult r;
    r.iterations.assign(2, Params{});
    if (pm.simulated) {
      if (!m) m = ExtractMeasurements(c.runs[0].log, c.runs[0].segments, c.plan, "simulated");
      r = CalibrateClosedForm(options.methods[j].method, *m, c.plan, c.site, cfo[j]);
      composed = ComposeIterations(r.iterations);
    }
    for (int k = 0; k < 2; ++k) {
      pm.simulated_error[k] = Difference(composed[k], out.truth);
      pm.predicted_error[k] = Difference(p.composed[k], out.truth);
      pm.relation[k] = p.iterations[k].relation;
      for (int i = 0; i < kNumParams; ++i) {
        if (pm.relation[k][i] == Relation::kBound) ParamRef(pm.predicted_error[k], i) = ParamValue(p.iterations[k].bound, i);
      }
      // Iteration 1 finds its estimate from zero, iteration 2 the residual.
      pm.change[k] = r.iterations[k];
      pm.predicted_change[k] = p.iterations[k].estimate;
    }
    out.methods.push_back(pm);
  }
  return out;
}

std::vector<TrialOutcome> RunTrials(const AccuracyStudyOptions& options, double roughness_deg,
                                    const std::function<void(double, int, int)>& progress) {
  std::vector<TrialOutcome> out(options.trials);
  ParallelFor(
      options.trials, options.threads, [&](int i) { out[i] = RunTrial(options, roughness_deg, i); },
      [&](int done) {
        if (progress) progress(roughness_deg, done, options.trials);
      });
  return out;
}

// "%.3g" of a percentage.
std::string Percent(double fraction) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.3g", 100.0 * fraction);
  return buf;
}

// Relation of a set of parameters: first order or bound when all are.
Relation Common(const std::array<Relation, kNumParams>& relation, const std::function<bool(int)>& in) {
  bool all_first = true, all_bound = true;
  for (int i = 0; i < kNumParams; ++i) {
    if (!in(i)) continue;
    all_first = all_first && relation[i] == Relation::kFirstOrder;
    all_bound = all_bound && relation[i] == Relation::kBound;
  }
  return all_first ? Relation::kFirstOrder : all_bound ? Relation::kBound : Relation::kNone;
}

struct Ratio {
  double simulated = 0.0, predicted = 0.0;
  Relation relation = Relation::kNone;
};

// Relative error after iteration k of the parameters `in`.
Ratio Relative(const StudyRoughness& row, int method, int k, const std::function<bool(int)>& in) {
  const StudyMethodSums& s = row.methods[method];
  double sim = 0.0, pred = 0.0, truth = 0.0;
  for (int i = 0; i < kNumParams; ++i) {
    if (!in(i)) continue;
    sim += s.simulated2[k][i];
    pred += s.predicted2[k][i];
    truth += row.truth2[i];
  }
  // The simulated sums may be over fewer trials (simulated_trials).
  const double scale = s.simulated == row.trials ? 1.0 : static_cast<double>(row.trials) / s.simulated;
  return {std::sqrt(sim * scale / truth), std::sqrt(pred / truth), Common(s.relation[k], in)};
}

// Orders of magnitude by which iteration 2 changes the parameters `in`
// less than iteration 1: -log10(RMS change 2 / RMS change 1), each
// parameter in units of its preset magnitude.
double ChangeOrders(const std::array<std::array<double, kNumParams>, 2>& change2, const ExpectedMagnitudes& mag,
                    const std::function<bool(int)>& in) {
  double c1 = 0.0, c2 = 0.0;
  for (int i = 0; i < kNumParams; ++i) {
    if (!in(i)) continue;
    const double m2 = mag.ForParam(i) * mag.ForParam(i);
    c1 += change2[0][i] / m2;
    c2 += change2[1][i] / m2;
  }
  return -std::log10(std::sqrt(c2 / c1));
}

std::string Cell(const Ratio& r) {
  std::string s = Percent(r.simulated) + " / ";
  switch (r.relation) {
    case Relation::kFirstOrder:
      return s + Percent(r.predicted);
    case Relation::kBound:
      return s + "<=" + Percent(r.predicted);
    case Relation::kNone:
      break;
  }
  return s + "-";
}

std::string Orders(double simulated, double predicted, bool has_prediction) {
  char buf[64];
  if (has_prediction) {
    std::snprintf(buf, sizeof(buf), "%.2f / %.2f", simulated, predicted);
  } else {
    std::snprintf(buf, sizeof(buf), "%.2f / -", simulated);
  }
  return buf;
}

}  // namespace

StudyMethod StudyMethodByName(const std::string& name) {
  if (name == "sequential") return {name, ClosedFormMethod::kSequential, false};
  if (name == "scalar") return {name, ClosedFormMethod::kScalar, false};
  if (name == "scalar_programmed") return {name, ClosedFormMethod::kScalar, true};
  throw InputError("unknown method '" + name + "' (known: sequential, scalar, scalar_programmed)");
}

void ValidateStudyOptions(const AccuracyStudyOptions& o) {
  Preset(o.preset);
  if (o.trials < 2) throw InputError("--trials must be at least 2");
  if (o.threads < 1) throw InputError("--threads must be at least 1");
  if (o.roughness_deg.empty()) throw InputError("no roughness to study");
  for (double r : o.roughness_deg) {
    if (!(r > 0.0 && r <= 10.0)) throw InputError("every roughness must be in (0, 10] deg");
  }
  if (o.methods.empty()) throw InputError("no method to study");
}

SimulatorOptions StudySimulatorOptions(const AccuracyStudyOptions& options, double roughness_deg, int trial) {
  SimulatorOptions so;
  so.preset = options.preset;
  so.runs = 1;
  so.seed = MixSeed(options.seed, static_cast<uint64_t>(trial), kStudyStream);
  so.roughness_deg = roughness_deg;
  so.turn_s = options.turn_s;
  if (options.plan) so.plan = *options.plan;
  if (options.magnitudes) so.magnitudes = *options.magnitudes;
  if (options.latitude_deg) so.latitude_deg = *options.latitude_deg;
  if (!options.noise) {
    so.noise = NoiseSpec{};
    so.rate_hz = 50.0;
    so.static_s = 1.0;
    so.move_s = 1.0;
  }
  return so;
}

AccuracyStudy RunAccuracyStudy(const AccuracyStudyOptions& options,
                               const std::function<void(double, int, int)>& progress) {
  ValidateStudyOptions(options);
  AccuracyStudy study;
  study.options = options;
  for (double roughness : options.roughness_deg) {
    const std::vector<TrialOutcome> trials = RunTrials(options, roughness, progress);
    StudyRoughness row;
    row.roughness_deg = roughness;
    row.trials = options.trials;
    row.methods.resize(options.methods.size());
    for (const TrialOutcome& t : trials) {
      for (int i = 0; i < kNumParams; ++i) row.truth2[i] += std::pow(ParamValue(t.truth, i), 2);
      for (size_t j = 0; j < options.methods.size(); ++j) {
        StudyMethodSums& s = row.methods[j];
        const TrialOutcome::PerMethod& pm = t.methods[j];
        for (int k = 0; k < 2; ++k) {
          s.relation[k] = pm.relation[k];  // set by the method's options, the same in every campaign
          for (int i = 0; i < kNumParams; ++i) {
            if (pm.simulated) {
              s.simulated2[k][i] += std::pow(ParamValue(pm.simulated_error[k], i), 2);
              s.change2[k][i] += std::pow(ParamValue(pm.change[k], i), 2);
            }
            if (pm.relation[k][i] != Relation::kNone) {
              s.predicted2[k][i] += std::pow(ParamValue(pm.predicted_error[k], i), 2);
            }
            s.predicted_change2[k][i] += std::pow(ParamValue(pm.predicted_change[k], i), 2);
          }
        }
        s.simulated += pm.simulated ? 1 : 0;
      }
    }
    study.rows.push_back(row);
  }
  return study;
}

std::string FormatAccuracyStudy(const AccuracyStudy& study, bool by_parameter) {
  const AccuracyStudyOptions& o = study.options;
  const ExpectedMagnitudes mag = Preset(o.preset).magnitudes;
  std::string out;
  char buf[512];
  std::snprintf(buf, sizeof(buf),
                "Accuracy of the closed-form methods: %d %s campaigns per roughness, %s preset, seed %llu\n"
                "relative error = RMS error / RMS truth over the campaigns, %%; each cell \"simulated / "
                "predicted\"\n(predicted: the analytic relations of the noise-free error; \"<=\" a bound, "
                "\"-\" none)\n",
                o.trials, o.noise ? "noisy" : "noise-free", o.preset.c_str(),
                static_cast<unsigned long long>(o.seed));
  out += buf;
  auto header = [&](const char* title) {
    std::snprintf(buf, sizeof(buf), "  %-20s", title);
    out += buf;
    for (const StudyRoughness& row : study.rows) {
      std::snprintf(buf, sizeof(buf), " %16.3g deg", row.roughness_deg);
      out += buf;
    }
    out += "\n";
  };
  struct Line {
    std::string name;
    std::function<bool(int)> in;
  };
  std::vector<Line> lines;
  if (by_parameter) {
    for (int i = 0; i < kNumParams; ++i) lines.push_back({ParamTable()[i].name, [i](int j) { return j == i; }});
  } else {
    for (const Group& g : kGroups) lines.push_back({g.name, [g](int i) { return g.Has(i); }});
  }
  for (size_t j = 0; j < o.methods.size(); ++j) {
    out += "\n" + o.methods[j].name + " (roughness: per-axis 1-sigma of the set-up attitudes)\n";
    for (int k = 0; k < 2; ++k) {
      header(k == 0 ? "iteration 1" : "iteration 2");
      for (const Line& line : lines) {
        std::snprintf(buf, sizeof(buf), "  %-20s", line.name.c_str());
        out += buf;
        for (const StudyRoughness& row : study.rows) {
          std::snprintf(buf, sizeof(buf), " %20s", Cell(Relative(row, static_cast<int>(j), k, line.in)).c_str());
          out += buf;
        }
        out += "\n";
      }
    }
    header("2nd/1st change, -log10");
    std::vector<Line> with_all = lines;
    with_all.push_back({"all (in magnitudes)", [](int) { return true; }});
    for (const Line& line : with_all) {
      std::snprintf(buf, sizeof(buf), "  %-20s", line.name.c_str());
      out += buf;
      for (const StudyRoughness& row : study.rows) {
        const StudyMethodSums& s = row.methods[j];
        const bool predicted = Common(s.relation[1], line.in) == Relation::kFirstOrder;
        std::snprintf(buf, sizeof(buf), " %20s",
                      Orders(ChangeOrders(s.change2, mag, line.in), ChangeOrders(s.predicted_change2, mag, line.in),
                             predicted)
                          .c_str());
        out += buf;
      }
      out += "\n";
    }
  }
  return out;
}

std::string AccuracyStudyCsv(const AccuracyStudy& study) {
  const ExpectedMagnitudes mag = Preset(study.options.preset).magnitudes;
  std::string out = "roughness_deg,method,iteration,parameter,relation,simulated,predicted,change_orders\n";
  char buf[512];
  for (const StudyRoughness& row : study.rows) {
    for (size_t j = 0; j < study.options.methods.size(); ++j) {
      for (int k = 0; k < 2; ++k) {
        for (int i = 0; i < kNumParams; ++i) {
          auto in = [i](int p) { return p == i; };
          const Ratio r = Relative(row, static_cast<int>(j), k, in);
          std::string predicted, orders;
          if (r.relation != Relation::kNone) {
            std::snprintf(buf, sizeof(buf), "%.9g", r.predicted);
            predicted = buf;
          }
          if (k == 1) {
            std::snprintf(buf, sizeof(buf), "%.6g", ChangeOrders(row.methods[j].change2, mag, in));
            orders = buf;
          }
          std::snprintf(buf, sizeof(buf), "%.9g,%s,%d,%s,%s,%.9g,%s,%s\n", row.roughness_deg,
                        study.options.methods[j].name.c_str(), k + 1, ParamTable()[i].name, RelationName(r.relation),
                        r.simulated, predicted.c_str(), orders.c_str());
          out += buf;
        }
      }
    }
  }
  return out;
}

}  // namespace simucal
