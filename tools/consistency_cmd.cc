// simucal consistency: the joint estimator over a seeded Monte Carlo of
// simulated campaigns (issue 4): are its sigmas honest, is it better than
// the closed-form methods, how do their iterations approach it.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

#include <gflags/gflags.h>

#include "problems/joint_study.h"
#include "src/base/error.h"
#include "src/base/statistics.h"
#include "src/data/io/file_util.h"
#include "src/model/units.h"
#include "tools/commands.h"

DEFINE_int32(cf_iterations, 4, "closed-form iterations for the convergence table");
DECLARE_uint64(seed);

DECLARE_int32(threads);

DECLARE_int32(trials);
DECLARE_string(csv);

namespace simucal::tools {

int RunConsistency() {
  if (FLAGS_trials < 2) throw InputError("--trials must be at least 2");
  if (FLAGS_threads < 1) throw InputError("--threads must be at least 1");
  if (FLAGS_cf_iterations < 1 || FLAGS_cf_iterations > 10) throw InputError("--cf_iterations must be in 1..10");
  JointStudyOptions o;
  o.simulator = SimulatorOptionsFromFlags();
  o.trials = FLAGS_trials;
  o.threads = FLAGS_threads;
  o.closed_form_iterations = FLAGS_cf_iterations;
  o.seed = FLAGS_seed;
  const auto start = std::chrono::steady_clock::now();
  int last_percent = -1;
  const std::vector<JointTrial> trials = RunJointStudy(o, [&](int done, int total) {
    const int percent = 100 * done / total;
    if (percent / 5 != last_percent / 5 || done == total) {
      std::fprintf(stderr, "\r%d/%d campaigns (%d %%)", done, total, percent);
      last_percent = percent;
    }
  });
  const double elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::fprintf(stderr, "\n");
  const int n = static_cast<int>(trials.size());
  const double band = 3.0 / std::sqrt(2.0 * n);
  std::string csv = "section,parameter,unit,column,value\n";
  auto csv_row = [&](const char* section, const char* param, const char* unit, const std::string& col, double v) {
    char buf[256];
    std::snprintf(buf, sizeof(buf), "%s,%s,%s,%s,%.9g\n", section, param, unit, col.c_str(), v);
    csv += buf;
  };

  std::printf("%d campaigns: %s preset, %.3g deg table, %.4g Hz %s, statics %.4g s, turns %.4g s (%.1f s, %d threads)\n\n",
              n, o.simulator.preset.c_str(), o.simulator.roughness_deg, o.simulator.rate_hz,
              OutputKindName(o.simulator.output), o.simulator.static_s, o.simulator.turn_s, elapsed_s, o.threads);
  std::printf("consistency of the joint sigmas: RMS error / mean sigma, expected 1 +- %.3f (3/sqrt(2N))\n", band);
  std::printf("%-18s %-7s %12s %12s %8s\n", "parameter", "unit", "RMS error", "mean sigma", "ratio");
  int outside = 0;
  for (int i = 0; i < kNumParams; ++i) {
    const ParamInfo& info = ParamTable()[i];
    const NaturalUnit u = NaturalUnitOf(info);
    std::vector<double> err;
    double sigma_sum = 0.0;
    for (const JointTrial& t : trials) {
      err.push_back(ParamValue(t.joint, i) - ParamValue(t.truth, i));
      sigma_sum += t.sigma[i];
    }
    const double rms = Rms(err), mean_sigma = sigma_sum / n, ratio = rms / mean_sigma;
    const bool ok = std::abs(ratio - 1.0) <= band;
    outside += ok ? 0 : 1;
    std::printf("%-18s %-7s %12.5f %12.5f %8.3f%s\n", info.name, u.name, rms * u.per_si, mean_sigma * u.per_si,
                ratio, ok ? "" : "  outside the band");
    csv_row("consistency", info.name, u.name, "rms_error", rms * u.per_si);
    csv_row("consistency", info.name, u.name, "mean_sigma", mean_sigma * u.per_si);
    csv_row("consistency", info.name, u.name, "ratio", ratio);
  }
  double nees = 0.0, chi = 0.0, dof = 0.0;
  for (const JointTrial& t : trials) {
    nees += t.nees / n;
    chi += t.chi_square / n;
    dof += static_cast<double>(t.degrees_of_freedom) / n;
  }
  // The mean of N chi-square(21) values: 21 +- 1.96 sqrt(42 / N) (95 %).
  const double nees_band = 1.96 * std::sqrt(2.0 * kNumParams / n);
  std::printf("\nmean NEES of the 21 parameters %.3f, 95 %% band for N = %d: [%.3f, %.3f]%s\n", nees, n,
              kNumParams - nees_band, kNumParams + nees_band,
              std::abs(nees - kNumParams) <= nees_band ? "" : "  OUTSIDE");
  std::printf("mean chi-square of the fit %.2f for %.0f degrees of freedom\n", chi, dof);
  std::printf("%d of 21 parameters outside the 3/sqrt(2N) band\n", outside);
  csv_row("nees", "all", "1", "mean", nees);
  // Every trial's normalised error, (joint - truth) / joint sigma: the
  // histograms of `simucal report --consistency_csv`.
  for (size_t k = 0; k < trials.size(); ++k) {
    for (int i = 0; i < kNumParams; ++i) {
      const JointTrial& t = trials[k];
      csv_row("normalized_error", ParamTable()[i].name, "1", "trial" + std::to_string(k + 1),
              (ParamValue(t.joint, i) - ParamValue(t.truth, i)) / t.sigma[i]);
    }
  }
  csv_row("fit", "all", "1", "mean_chi_square", chi);
  csv_row("fit", "all", "1", "degrees_of_freedom", dof);

  // RMS errors: joint against the closed-form methods after two iterations.
  const int k2 = std::min(2, o.closed_form_iterations) - 1;
  std::printf("\nRMS error against the truth (closed-form after %d iterations)\n", k2 + 1);
  std::printf("%-18s %-7s %12s %12s %12s %12s\n", "parameter", "unit", "joint", "sequential", "scalar",
              "joint/best");
  for (int i = 0; i < kNumParams; ++i) {
    const ParamInfo& info = ParamTable()[i];
    const NaturalUnit u = NaturalUnitOf(info);
    std::vector<double> ej, es, ec;
    for (const JointTrial& t : trials) {
      ej.push_back(ParamValue(t.joint, i) - ParamValue(t.truth, i));
      es.push_back(ParamValue(t.sequential[k2], i) - ParamValue(t.truth, i));
      ec.push_back(ParamValue(t.scalar[k2], i) - ParamValue(t.truth, i));
    }
    const double j = Rms(ej), s = Rms(es), c = Rms(ec);
    std::printf("%-18s %-7s %12.5f %12.5f %12.5f %12.3f\n", info.name, u.name, j * u.per_si, s * u.per_si,
                c * u.per_si, j / std::min(s, c));
    csv_row("rms_error", info.name, u.name, "joint", j * u.per_si);
    csv_row("rms_error", info.name, u.name, "sequential", s * u.per_si);
    csv_row("rms_error", info.name, u.name, "scalar", c * u.per_si);
  }

  // Convergence of the closed-form iterations toward the joint solution,
  // in units of the joint sigma (RMS over the campaigns).
  std::printf("\nclosed-form iterations against the joint solution: RMS over campaigns of |closed-form - joint| / joint sigma\n");
  for (const char* method : {"sequential", "scalar"}) {
    std::printf("%-10s %-18s", method, "parameter");
    for (int k = 0; k < o.closed_form_iterations; ++k) std::printf(" %9s", ("iter " + std::to_string(k + 1)).c_str());
    std::printf("\n");
    for (int i = 0; i < kNumParams; ++i) {
      const ParamInfo& info = ParamTable()[i];
      std::printf("%-10s %-18s", "", info.name);
      for (int k = 0; k < o.closed_form_iterations; ++k) {
        std::vector<double> d;
        for (const JointTrial& t : trials) {
          const Params& p = std::string(method) == "sequential" ? t.sequential[k] : t.scalar[k];
          d.push_back((ParamValue(p, i) - ParamValue(t.joint, i)) / t.sigma[i]);
        }
        const double r = Rms(d);
        std::printf(" %9.4f", r);
        csv_row((std::string("convergence_") + method).c_str(), info.name, "sigma", "iter" + std::to_string(k + 1), r);
      }
      std::printf("\n");
    }
  }
  if (!FLAGS_csv.empty()) {
    WriteFileAtomic(FLAGS_csv, csv);
    std::printf("\nwrote %s\n", FLAGS_csv.c_str());
  }
  return 0;
}

}  // namespace simucal::tools
