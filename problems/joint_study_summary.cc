#include "problems/joint_study_summary.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <string>
#include <vector>

#include <glog/logging.h>

#include "src/base/statistics.h"
#include "src/model/units.h"

namespace simucal {

namespace {

// printf into a string.
template <typename... Args>
void Appendf(std::string* out, const char* format, Args... args) {
  char buf[512];
  std::snprintf(buf, sizeof(buf), format, args...);
  *out += buf;
}

// RMS over the trials of f(trial) for parameter i.
template <typename F>
double RmsOver(const std::vector<JointTrial>& trials, F f) {
  std::vector<double> v;
  v.reserve(trials.size());
  for (const JointTrial& t : trials) v.push_back(f(t));
  return Rms(v);
}

}  // namespace

JointStudySummary SummarizeJointStudy(const std::vector<JointTrial>& trials, int closed_form_iterations) {
  CHECK(!trials.empty());
  JointStudySummary s;
  const int n = static_cast<int>(trials.size());
  s.trials = n;
  s.closed_form_iterations = closed_form_iterations;
  s.band = 3.0 / std::sqrt(2.0 * n);
  s.rms_iteration = std::min(2, closed_form_iterations);
  const int k2 = s.rms_iteration - 1;
  for (int i = 0; i < kNumParams; ++i) {
    JointStudySummary::Parameter& p = s.parameters[i];
    double sigma_sum = 0.0;
    for (const JointTrial& t : trials) sigma_sum += t.sigma[i];
    p.rms_error = RmsOver(trials, [&](const JointTrial& t) { return ParamValue(t.joint, i) - ParamValue(t.truth, i); });
    p.mean_sigma = sigma_sum / n;
    p.ratio = p.rms_error / p.mean_sigma;
    p.in_band = std::abs(p.ratio - 1.0) <= s.band;
    s.outside_band += p.in_band ? 0 : 1;
    p.rms_sequential = RmsOver(
        trials, [&](const JointTrial& t) { return ParamValue(t.sequential[k2], i) - ParamValue(t.truth, i); });
    p.rms_scalar =
        RmsOver(trials, [&](const JointTrial& t) { return ParamValue(t.scalar[k2], i) - ParamValue(t.truth, i); });
    for (int k = 0; k < closed_form_iterations; ++k) {
      p.distance_sequential.push_back(RmsOver(trials, [&](const JointTrial& t) {
        return (ParamValue(t.sequential[k], i) - ParamValue(t.joint, i)) / t.sigma[i];
      }));
      p.distance_scalar.push_back(RmsOver(trials, [&](const JointTrial& t) {
        return (ParamValue(t.scalar[k], i) - ParamValue(t.joint, i)) / t.sigma[i];
      }));
    }
  }
  for (const JointTrial& t : trials) {
    s.mean_nees += t.nees / n;
    s.mean_chi_square += t.chi_square / n;
    s.mean_degrees_of_freedom += static_cast<double>(t.degrees_of_freedom) / n;
    std::array<double, kNumParams> e;
    for (int i = 0; i < kNumParams; ++i) e[i] = (ParamValue(t.joint, i) - ParamValue(t.truth, i)) / t.sigma[i];
    s.normalized_errors.push_back(e);
  }
  s.nees_band = 1.96 * std::sqrt(2.0 * kNumParams / n);
  for (int i = 0; i < kNumExtParams; ++i) {
    bool present = true;
    for (const JointTrial& t : trials) present = present && std::isfinite(t.extended_sigma[i]);
    s.extended_present[i] = present;
    if (!present) continue;
    JointStudySummary::Parameter& p = s.extended[i];
    for (const JointTrial& t : trials) p.mean_sigma += t.extended_sigma[i] / n;
    p.rms_error = RmsOver(trials, [&](const JointTrial& t) { return t.extended_error[i]; });
    p.ratio = p.rms_error / p.mean_sigma;
    p.in_band = std::abs(p.ratio - 1.0) <= s.band;
    s.extended_outside_band += p.in_band ? 0 : 1;
  }
  return s;
}

std::string FormatJointStudySummary(const JointStudySummary& s) {
  std::string out;
  Appendf(&out, "consistency of the joint sigmas: RMS error / mean sigma, expected 1 +- %.3f (3/sqrt(2N))\n", s.band);
  Appendf(&out, "%-18s %-7s %12s %12s %8s\n", "parameter", "unit", "RMS error", "mean sigma", "ratio");
  for (int i = 0; i < kNumParams; ++i) {
    const ParamInfo& info = ParamTable()[i];
    const NaturalUnit u = NaturalUnitOf(info);
    const JointStudySummary::Parameter& p = s.parameters[i];
    Appendf(&out, "%-18s %-7s %12.5f %12.5f %8.3f%s\n", info.name, u.name, p.rms_error * u.per_si,
            p.mean_sigma * u.per_si, p.ratio, p.in_band ? "" : "  outside the band");
  }
  Appendf(&out, "\nmean NEES of the 21 parameters %.3f, 95 %% band for N = %d: [%.3f, %.3f]%s\n", s.mean_nees,
          s.trials, kNumParams - s.nees_band, kNumParams + s.nees_band,
          std::abs(s.mean_nees - kNumParams) <= s.nees_band ? "" : "  OUTSIDE");
  Appendf(&out, "mean chi-square of the fit %.2f for %.0f degrees of freedom\n", s.mean_chi_square,
          s.mean_degrees_of_freedom);
  Appendf(&out, "%d of 21 parameters outside the 3/sqrt(2N) band\n", s.outside_band);
  int extended = 0;
  for (bool p : s.extended_present) extended += p;
  if (extended > 0) {
    Appendf(&out, "\nthe extended terms (lever arms relative to accelerometer x'): RMS error / mean sigma\n");
    for (int i = 0; i < kNumExtParams; ++i) {
      if (!s.extended_present[i]) continue;
      const ExtParamInfo& info = ExtendedParamTable()[i];
      const NaturalUnit u = NaturalUnitOf(info.group);
      const JointStudySummary::Parameter& p = s.extended[i];
      Appendf(&out, "%-18s %-7s %12.5f %12.5f %8.3f%s\n", info.name, u.name, p.rms_error * u.per_si,
              p.mean_sigma * u.per_si, p.ratio, p.in_band ? "" : "  outside the band");
    }
    Appendf(&out, "%d of %d extended terms outside the 3/sqrt(2N) band\n", s.extended_outside_band, extended);
  }

  Appendf(&out, "\nRMS error against the truth (closed-form after %d iterations)\n", s.rms_iteration);
  Appendf(&out, "%-18s %-7s %12s %12s %12s %12s\n", "parameter", "unit", "joint", "sequential", "scalar",
          "joint/best");
  for (int i = 0; i < kNumParams; ++i) {
    const ParamInfo& info = ParamTable()[i];
    const NaturalUnit u = NaturalUnitOf(info);
    const JointStudySummary::Parameter& p = s.parameters[i];
    Appendf(&out, "%-18s %-7s %12.5f %12.5f %12.5f %12.3f\n", info.name, u.name, p.rms_error * u.per_si,
            p.rms_sequential * u.per_si, p.rms_scalar * u.per_si, p.rms_error / std::min(p.rms_sequential, p.rms_scalar));
  }

  out += "\nclosed-form iterations against the joint solution: RMS over campaigns of |closed-form - joint| / joint "
         "sigma\n";
  for (const bool sequential : {true, false}) {
    Appendf(&out, "%-10s %-18s", sequential ? "sequential" : "scalar", "parameter");
    for (int k = 0; k < s.closed_form_iterations; ++k) Appendf(&out, " %9s", ("iter " + std::to_string(k + 1)).c_str());
    out += "\n";
    for (int i = 0; i < kNumParams; ++i) {
      const JointStudySummary::Parameter& p = s.parameters[i];
      Appendf(&out, "%-10s %-18s", "", ParamTable()[i].name);
      for (double d : sequential ? p.distance_sequential : p.distance_scalar) Appendf(&out, " %9.4f", d);
      out += "\n";
    }
  }
  return out;
}

std::string JointStudySummaryCsv(const JointStudySummary& s) {
  std::string csv = "section,parameter,unit,column,value\n";
  auto row = [&](const std::string& section, const char* param, const char* unit, const std::string& column,
                 double v) {
    Appendf(&csv, "%s,%s,%s,%s,%.9g\n", section.c_str(), param, unit, column.c_str(), v);
  };
  // A section of per-parameter columns, each in natural units or not.
  struct Column {
    const char* name;
    double JointStudySummary::Parameter::*value;
    bool natural;
  };
  auto per_parameter = [&](const char* section, std::initializer_list<Column> columns) {
    for (int i = 0; i < kNumParams; ++i) {
      const ParamInfo& info = ParamTable()[i];
      const NaturalUnit u = NaturalUnitOf(info);
      for (const Column& c : columns) {
        row(section, info.name, u.name, c.name, s.parameters[i].*c.value * (c.natural ? u.per_si : 1.0));
      }
    }
  };
  using P = JointStudySummary::Parameter;
  per_parameter("consistency", {{"rms_error", &P::rms_error, true},
                                {"mean_sigma", &P::mean_sigma, true},
                                {"ratio", &P::ratio, false}});
  row("nees", "all", "1", "mean", s.mean_nees);
  for (size_t k = 0; k < s.normalized_errors.size(); ++k) {
    for (int i = 0; i < kNumParams; ++i) {
      row("normalized_error", ParamTable()[i].name, "1", "trial" + std::to_string(k + 1), s.normalized_errors[k][i]);
    }
  }
  row("fit", "all", "1", "mean_chi_square", s.mean_chi_square);
  row("fit", "all", "1", "degrees_of_freedom", s.mean_degrees_of_freedom);
  per_parameter("rms_error", {{"joint", &P::rms_error, true},
                              {"sequential", &P::rms_sequential, true},
                              {"scalar", &P::rms_scalar, true}});
  for (const bool sequential : {true, false}) {
    const std::string section = sequential ? "convergence_sequential" : "convergence_scalar";
    for (int i = 0; i < kNumParams; ++i) {
      const std::vector<double>& d =
          sequential ? s.parameters[i].distance_sequential : s.parameters[i].distance_scalar;
      for (size_t k = 0; k < d.size(); ++k) row(section, ParamTable()[i].name, "sigma", "iter" + std::to_string(k + 1), d[k]);
    }
  }
  return csv;
}

const char* const PlanMonteCarlo::kColumnNames[PlanMonteCarlo::kColumns] = {
    "joint", "sequential it1", "sequential it2", "scalar it1", "scalar it2"};

PlanMonteCarlo CheckPlanByMonteCarlo(const PlanEvaluation& evaluation, const BenchSettings& bench,
                                     const UnitSpec& unit, int trials, int threads, uint64_t seed,
                                     const std::function<void(int, int)>& progress) {
  JointStudyOptions o;
  o.trials = trials;
  o.threads = threads;
  o.seed = seed;
  o.closed_form_iterations = 2;
  o.simulator = SimulatorOptionsFor(bench, unit);
  const std::vector<JointTrial> results = RunJointStudy(o, progress);
  PlanMonteCarlo mc;
  mc.trials = trials;
  mc.band = 3.0 / std::sqrt(2.0 * trials);
  for (int i = 0; i < kNumParams; ++i) {
    for (int c = 0; c < PlanMonteCarlo::kColumns; ++c) {
      // Column c: joint, then sequential and scalar, iterations 1 and 2.
      const MethodPrediction* m =
          c == 0 ? evaluation.Find("joint", 0) : evaluation.Find(c < 3 ? "sequential" : "scalar", 2 - c % 2);
      const double rms = RmsOver(results, [&](const JointTrial& t) {
        const Params& p = c == 0 ? t.joint : c < 3 ? t.sequential[(c - 1) % 2] : t.scalar[(c - 1) % 2];
        return ParamValue(p, i) - ParamValue(t.truth, i);
      });
      // The simulated campaigns know g exactly: compare without the g part.
      const double pred = m ? std::sqrt(std::pow(m->params[i].sigma, 2) - std::pow(m->params[i].gravity, 2)) : NAN;
      PlanMonteCarlo::Cell& cell = mc.cells[i][c];
      cell.predicted = pred;
      cell.rms_error = rms;
      cell.ratio = rms / pred;
      if (c == 0 && std::abs(cell.ratio - 1.0) > mc.band) ++mc.joint_outside_band;
    }
  }
  return mc;
}

std::string FormatPlanMonteCarlo(const PlanMonteCarlo& mc) {
  std::string out;
  Appendf(&out, "\nMonte Carlo of %d noisy campaigns: predicted sigma against the RMS error\n", mc.trials);
  Appendf(&out,
          "(joint: ratio RMS / predicted expected 1 +- %.3f, 3/sqrt(2N); predicted without the knowledge-of-g "
          "part, which the simulation does not have)\n",
          mc.band);
  Appendf(&out, "%-18s %-7s", "parameter", "unit");
  for (const char* l : PlanMonteCarlo::kColumnNames) Appendf(&out, " %27s", (std::string(l) + " pred/MC/ratio").c_str());
  out += "\n";
  for (int i = 0; i < kNumParams; ++i) {
    const ParamInfo& info = ParamTable()[i];
    const NaturalUnit u = NaturalUnitOf(info);
    Appendf(&out, "%-18s %-7s", info.name, u.name);
    for (int c = 0; c < PlanMonteCarlo::kColumns; ++c) {
      const PlanMonteCarlo::Cell& cell = mc.cells[i][c];
      const bool outside = c == 0 && std::abs(cell.ratio - 1.0) > mc.band;
      char text[64];
      std::snprintf(text, sizeof(text), "%.4g/%.4g/%.3f%s", cell.predicted * u.per_si, cell.rms_error * u.per_si,
                    cell.ratio, outside ? "!" : "");
      Appendf(&out, " %27s", text);
    }
    out += "\n";
  }
  Appendf(&out, "joint: %d of 21 parameters outside the 3/sqrt(2N) = %.3f band (marked !)\n", mc.joint_outside_band,
          mc.band);
  return out;
}

}  // namespace simucal
