// simucal plan evaluate | require | make: designing a campaign (predicted
// accuracy of a plan, what the bench must deliver, standard plans).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

#include <gflags/gflags.h>

#include "problems/joint_study.h"
#include "problems/plan_evaluate.h"
#include "problems/plan_require.h"
#include "src/base/error.h"
#include "src/report/run_stats.h"
#include "src/data/io/campaign_io.h"
#include "src/data/io/file_util.h"
#include "src/noise/noise_json.h"
#include "src/plan/plan_make.h"
#include "src/model/units.h"
#include "tools/commands.h"

DEFINE_string(unit, "", "plan evaluate/require: unit.yaml (noise, bias instability, expected magnitudes; docs/formats.md)");
DEFINE_string(target, "", "plan require: target.yaml (1-sigma targets per parameter or group, natural units)");
DEFINE_int32(monte_carlo, 0,
             "plan evaluate: also run N noisy simulated campaigns and compare the predicted sigmas with the "
             "RMS errors (0: no Monte Carlo)");
DEFINE_int32(cf_trials, 0,
             "plan evaluate/require: noise-free campaigns for the closed-form roughness part, an RMS over N "
             "table draws with relative sampling error 1/sqrt(2N) (0: 200 for evaluate, 5 %; 40 for require, "
             "11 %, which evaluates ten roughnesses)");
DEFINE_string(variant, "paper",
              "plan make: paper, no-pairs, no-series1, mirrored-pairs (A10-A12 added), double-attitudes (each set-up twice)");

DECLARE_string(plan);
DECLARE_double(roughness_deg);
DECLARE_double(static_s);
DECLARE_double(turn_s);
DECLARE_double(move_s);
DECLARE_string(out);
DECLARE_string(noise_json);
DECLARE_int32(threads);
DECLARE_uint64(seed);

namespace simucal::tools {

namespace {

// default_cf_trials: when --cf_trials is 0.
EvaluateOptions EvaluateOptionsFromFlags(int default_cf_trials) {
  if (FLAGS_cf_trials == 1 || FLAGS_cf_trials < 0) throw InputError("--cf_trials must be 0 (default) or at least 2");
  if (FLAGS_threads < 1) throw InputError("--threads must be at least 1");
  EvaluateOptions o;
  o.cf_trials = FLAGS_cf_trials > 0 ? FLAGS_cf_trials : default_cf_trials;
  o.threads = FLAGS_threads;
  o.seed = FLAGS_seed;
  return o;
}

UnitSpec UnitFromFlags() {
  if (FLAGS_unit.empty()) throw InputError("--unit is required (unit.yaml: noise and expected magnitudes)");
  if (FLAGS_noise_json.empty()) return ReadUnitYaml(FLAGS_unit);
  UnitSpec unit = ReadUnitYaml(FLAGS_unit, /*noise_elsewhere=*/true);
  const std::string how = ApplyNoiseToUnit(ReadNoiseJson(FLAGS_noise_json), &unit);
  std::fprintf(stderr, "%s(in place of the noise and bias_instability of %s)\n", how.c_str(), FLAGS_unit.c_str());
  return unit;
}

Plan PlanFromFlags() { return FLAGS_plan.empty() ? DefaultPlan() : ReadPlanYaml(FLAGS_plan); }

void Progress(const std::string& what) { std::fprintf(stderr, "%s ...\n", what.c_str()); }

// Predicted sigma against the RMS error of N noisy simulated campaigns.
void MonteCarlo(const PlanEvaluation& ev, const BenchSettings& bench, const UnitSpec& unit, int n) {
  JointStudyOptions o;
  o.trials = n;
  o.threads = FLAGS_threads;
  o.seed = FLAGS_seed;
  o.closed_form_iterations = 2;
  o.simulator = SimulatorOptionsFor(bench, unit);
  const std::vector<JointTrial> trials = RunJointStudy(o, [](int done, int total) {
    if (done % 50 == 0 || done == total) std::fprintf(stderr, "\r%d/%d campaigns", done, total);
  });
  std::fprintf(stderr, "\n");
  const double band = 3.0 / std::sqrt(2.0 * n);
  std::printf("\nMonte Carlo of %d noisy campaigns: predicted sigma against the RMS error\n", n);
  std::printf("(joint: ratio RMS / predicted expected 1 +- %.3f, 3/sqrt(2N); predicted without the knowledge-of-g part, which the simulation does not have)\n", band);
  const char* const labels[5] = {"joint", "sequential it1", "sequential it2", "scalar it1", "scalar it2"};
  std::printf("%-18s %-7s", "parameter", "unit");
  for (const char* l : labels) std::printf(" %27s", (std::string(l) + " pred/MC/ratio").c_str());
  std::printf("\n");
  int outside = 0;
  for (int i = 0; i < kNumParams; ++i) {
    const ParamInfo& info = ParamTable()[i];
    const NaturalUnit u = NaturalUnitOf(info);
    std::printf("%-18s %-7s", info.name, u.name);
    for (int c = 0; c < 5; ++c) {
      const MethodPrediction* m = c == 0 ? ev.Find("joint", 0) : ev.Find(c < 3 ? "sequential" : "scalar", 2 - c % 2);
      std::vector<double> e;
      for (const JointTrial& t : trials) {
        const Params& p = c == 0 ? t.joint : c < 3 ? t.sequential[(c - 1) % 2] : t.scalar[(c - 1) % 2];
        e.push_back(ParamValue(p, i) - ParamValue(t.truth, i));
      }
      // The simulated campaigns know g exactly: compare without the g part.
      const double pred = m ? std::sqrt(std::pow(m->params[i].sigma, 2) - std::pow(m->params[i].gravity, 2)) : NAN;
      const double rms = Rms(e);
      const double ratio = rms / pred;
      if (c == 0 && std::abs(ratio - 1.0) > band) ++outside;
      char cell[64];
      std::snprintf(cell, sizeof(cell), "%.4g/%.4g/%.3f%s", pred * u.per_si, rms * u.per_si, ratio,
                    c == 0 && std::abs(ratio - 1.0) > band ? "!" : "");
      std::printf(" %27s", cell);
    }
    std::printf("\n");
  }
  std::printf("joint: %d of 21 parameters outside the 3/sqrt(2N) = %.3f band (marked !)\n", outside, band);
}

}  // namespace

int RunPlanEvaluate() {
  const UnitSpec unit = UnitFromFlags();
  BenchSettings bench;
  bench.plan = PlanFromFlags();
  bench.roughness_deg = FLAGS_roughness_deg;
  bench.static_s = FLAGS_static_s;
  bench.turn_s = FLAGS_turn_s;
  bench.move_s = FLAGS_move_s;
  if (!(bench.roughness_deg > 0.0 && bench.roughness_deg <= 10.0)) throw InputError("--roughness_deg must be in (0, 10]");
  if (!(bench.static_s > 0.0) || !(bench.turn_s > 0.0)) throw InputError("--static_s and --turn_s must be positive");
  if (FLAGS_monte_carlo < 0 || FLAGS_monte_carlo == 1) throw InputError("--monte_carlo must be 0 or at least 2");
  const auto start = std::chrono::steady_clock::now();
  const PlanEvaluation ev = EvaluatePlan(bench, unit, EvaluateOptionsFromFlags(200), &Progress);
  std::fputs(FormatPlanEvaluation(ev, unit).c_str(), stdout);
  std::printf("(%.1f s)\n", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  if (FLAGS_monte_carlo > 0) MonteCarlo(ev, bench, unit, FLAGS_monte_carlo);
  if (!FLAGS_out.empty()) {
    WriteFileAtomic(FLAGS_out, PlanEvaluationJson(ev));
    std::printf("wrote %s\n", FLAGS_out.c_str());
  }
  return 0;
}

int RunPlanRequire() {
  const UnitSpec unit = UnitFromFlags();
  if (FLAGS_target.empty()) throw InputError("--target is required (target.yaml: 1-sigma targets)");
  const TargetSpec target = ReadTargetYaml(FLAGS_target);
  if (!(FLAGS_turn_s > 0.0)) throw InputError("--turn_s must be positive");
  if (!(FLAGS_move_s > 0.0)) throw InputError("--move_s must be positive");
  RequireOptions o;
  o.evaluate = EvaluateOptionsFromFlags(40);
  o.move_s = FLAGS_move_s;
  const std::vector<MethodRequirement> reqs = RequireBench(PlanFromFlags(), unit, target, FLAGS_turn_s, o, &Progress);
  std::fputs(FormatRequirements(reqs, target).c_str(), stdout);
  if (!FLAGS_out.empty()) {
    WriteFileAtomic(FLAGS_out, RequirementsJson(reqs));
    std::printf("wrote %s\n", FLAGS_out.c_str());
  }
  return 0;
}

int RunPlanMake() {
  if (FLAGS_out.empty()) throw InputError("--out is required (the plan.yaml to write)");
  const Plan plan = StandardPlan(StandardPlanVariant(FLAGS_variant));
  ValidatePlan(plan, FLAGS_out);
  WritePlanYaml(plan, FLAGS_out);
  std::printf("wrote %s: plan '%s', %zu statics, %zu turns\n", FLAGS_out.c_str(), FLAGS_variant.c_str(),
              plan.StaticIndices().size(), plan.RotationIndices().size());
  return 0;
}

}  // namespace simucal::tools
