// simucal plan evaluate | require | make: designing a campaign (predicted
// accuracy of a plan, what the bench must deliver, standard plans).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <optional>
#include <string>

#include <gflags/gflags.h>

#include "problems/joint_study_summary.h"
#include "problems/plan_evaluate.h"
#include "problems/plan_require.h"
#include "problems/plan_thermal.h"
#include "problems/thermal_calibration.h"
#include "src/base/error.h"
#include "src/data/io/campaign_io.h"
#include "src/data/io/file_util.h"
#include "src/noise/noise_json.h"
#include "src/plan/plan_make.h"
#include "src/sim/simulator.h"
#include "src/model/units.h"
#include "tools/commands.h"
#include "tools/progress.h"

DEFINE_string(unit, "", "plan evaluate/require: unit.yaml (noise, bias instability, expected magnitudes; docs/formats.md)");
DEFINE_string(target, "", "plan require: target.yaml (1-sigma targets per parameter or group, natural units)");
DEFINE_int32(monte_carlo, 0,
             "plan evaluate: also run N noisy simulated campaigns and compare the predicted sigmas with the "
             "RMS errors (0: no Monte Carlo)");
DEFINE_int32(cf_trials, 0,
             "plan evaluate/require: table draws for the closed-form roughness part, an RMS over N draws with "
             "relative sampling error 1/sqrt(2N) (0: 200, 5 %); a tenth of them (at least 10) simulated where no "
             "first-order relation exists. plan require answers with the same as plan evaluate, so that plan "
             "evaluate prints at the answer what it found (its roughness search: 40 draws a roughness)");
DEFINE_string(variant, "paper",
              "plan make: paper, no-pairs, no-series1, mirrored-pairs (A10-A12 added), double-attitudes (each set-up "
              "twice), extended (mirrored pairs and two turns about east per series: every extended term observed)");

DECLARE_string(plan);
DECLARE_string(model);
DECLARE_double(roughness_deg);
DECLARE_double(static_s);
DECLARE_double(turn_s);
DECLARE_double(move_s);
DECLARE_string(out);
DECLARE_string(noise_json);
DECLARE_int32(threads);
DECLARE_uint64(seed);
DECLARE_string(temperatures_c);
DECLARE_string(thermal_degree);
DECLARE_string(ramp_c_per_min);

namespace simucal::tools {

namespace {

EvaluateOptions EvaluateOptionsFromFlags() {
  if (FLAGS_cf_trials == 1 || FLAGS_cf_trials < 0) throw InputError("--cf_trials must be 0 (default) or at least 2");
  if (FLAGS_threads < 1) throw InputError("--threads must be at least 1");
  EvaluateOptions o;
  if (FLAGS_cf_trials > 0) o.cf_trials = FLAGS_cf_trials;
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

// The bench of --plan, --roughness_deg, --static_s, --turn_s, --move_s, checked.
BenchSettings BenchFromFlags() {
  BenchSettings bench;
  bench.plan = PlanFromFlags();
  bench.roughness_deg = FLAGS_roughness_deg;
  bench.static_s = FLAGS_static_s;
  bench.turn_s = FLAGS_turn_s;
  bench.move_s = FLAGS_move_s;
  if (!(bench.roughness_deg > 0.0 && bench.roughness_deg <= 10.0)) throw InputError("--roughness_deg must be in (0, 10]");
  if (!(bench.static_s > 0.0) || !(bench.turn_s > 0.0)) throw InputError("--static_s and --turn_s must be positive");
  return bench;
}

void Progress(const std::string& what) { std::fprintf(stderr, "%s ...\n", what.c_str()); }

// --thermal_degree for plan evaluate/require: one degree 1, 2 or 3; 0 (the
// default) or auto: none given.
int ThermalDegreeFromFlag(const std::string& command) {
  if (FLAGS_thermal_degree == "0" || FLAGS_thermal_degree == "auto") return 0;
  ThermalOptions t;
  ParseThermalDegree(FLAGS_thermal_degree, "--thermal_degree", &t);
  if (t.group_degree) throw InputError(command + " --thermal_degree: one degree (1, 2 or 3), not per group");
  return t.degree;
}

}  // namespace

int RunPlanEvaluate() {
  const UnitSpec unit = UnitFromFlags();
  const BenchSettings bench = BenchFromFlags();
  if (FLAGS_monte_carlo < 0 || FLAGS_monte_carlo == 1) throw InputError("--monte_carlo must be 0 or at least 2");
  if (FLAGS_model != "paper" && FLAGS_model != "extended") {
    throw InputError("--model must be paper or extended for plan evaluate, not '" + FLAGS_model + "'");
  }
  EvaluateOptions options = EvaluateOptionsFromFlags();
  options.extended = FLAGS_model == "extended";
  std::optional<ThermalPrediction> thermal;
  if (!FLAGS_temperatures_c.empty()) {
    // The thermal coefficients' sigmas for the plan soaked at each
    // temperature, or ramping from each at its rate: first, so that a
    // refusal comes before any table.
    const std::vector<double> temps = Numbers(FLAGS_temperatures_c, "temperatures_c");
    const int degree = ThermalDegreeFromFlag("plan evaluate");
    if (!FLAGS_ramp_c_per_min.empty()) {
      const std::vector<double> ramps = Numbers(FLAGS_ramp_c_per_min, "ramp_c_per_min");
      if (ramps.size() != 1 && ramps.size() != temps.size()) {
        throw InputError("--ramp_c_per_min: one rate for every run or one a run (" + std::to_string(temps.size()) +
                         " temperatures), not " + std::to_string(ramps.size()));
      }
      Progress("thermal: the joint thermal problem on a noise-free campaign of the ramps");
      thermal = PredictRamps(bench, unit, options, temps, ramps, degree);
    } else {
      // Counted as calibrate counts them (temperatures closer than its
      // resolution are one), so that the prediction is of a campaign it takes.
      const int distinct = DistinctTemperatures(temps, PlanThermalResolutionC());
      const int supported = std::min(kMaxThermalDegree, distinct - 1);
      if (supported < 1 || degree > supported) {
        const int asked = std::max(degree, 1);
        throw InputError("plan evaluate --temperatures_c: " + std::to_string(distinct) +
                         " distinct temperatures support degree " + std::to_string(std::max(supported, 0)) +
                         " at most; a thermal polynomial of degree " + std::to_string(asked) + " needs " +
                         std::to_string(asked + 1) + " (" + PlanThermalResolutionNote() + ")");
      }
      thermal = PredictSoaks(SoakCrb(bench, unit, options), temps, degree > 0 ? degree : supported);
    }
  } else if (!FLAGS_ramp_c_per_min.empty()) {
    throw InputError("--ramp_c_per_min needs --temperatures_c (each run's start temperature, degC)");
  }
  const auto start = std::chrono::steady_clock::now();
  const PlanEvaluation ev = EvaluatePlan(bench, unit, options, &Progress);
  std::fputs(FormatPlanEvaluation(ev, unit).c_str(), stdout);
  std::printf("(%.1f s)\n", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  if (FLAGS_monte_carlo > 0) {
    // Predicted sigma against the RMS error of N noisy simulated campaigns.
    const ProgressLine progress;
    const PlanMonteCarlo mc =
        CheckPlanByMonteCarlo(ev, bench, unit, FLAGS_monte_carlo, FLAGS_threads, FLAGS_seed, [&](int done, int total) {
          progress.Show(done, total, std::to_string(done) + "/" + std::to_string(total) + " campaigns");
        });
    std::fputs(FormatPlanMonteCarlo(mc).c_str(), stdout);
  }
  if (thermal) std::fputs(FormatThermalPrediction(*thermal).c_str(), stdout);
  if (!FLAGS_out.empty()) {
    WriteFileAtomic(FLAGS_out, PlanEvaluationJson(ev));
    std::printf("wrote %s\n", FLAGS_out.c_str());
  }
  return 0;
}

namespace {

// plan require --temperatures_c LOW,HIGH --thermal_degree D: the number of
// soaks at the bench of --plan, --roughness_deg, --static_s, --turn_s.
int RequireTemperatureCount(const UnitSpec& unit, const TargetSpec& target) {
  const std::vector<double> range = Numbers(FLAGS_temperatures_c, "temperatures_c");
  if (range.size() != 2 || !(range[1] != range[0])) {
    throw InputError("plan require --temperatures_c: the range's two ends, LOW,HIGH degC (two different "
                     "temperatures), not '" + FLAGS_temperatures_c + "'");
  }
  const int degree = ThermalDegreeFromFlag("plan require");
  if (degree == 0) throw InputError("plan require --temperatures_c needs --thermal_degree 1, 2 or 3");
  if (!FLAGS_out.empty()) throw InputError("plan require --temperatures_c prints its answer; it writes no --out");
  const BenchSettings bench = BenchFromFlags();
  Progress("thermal: the plan's joint CRB");
  const RunReport crb = SoakCrb(bench, unit, EvaluateOptionsFromFlags());
  const TemperatureRequirement r = RequireTemperatures(crb, target, std::min(range[0], range[1]),
                                                       std::max(range[0], range[1]), degree);
  char flags[128];
  std::snprintf(flags, sizeof(flags), "--roughness_deg %g --static_s %g --turn_s %g --move_s %g", bench.roughness_deg,
                bench.static_s, bench.turn_s, bench.move_s);
  const std::string plan = FLAGS_plan.empty() ? "" : "--plan " + FLAGS_plan + " ";
  std::fputs(FormatTemperatureRequirement(r, target, plan + flags).c_str(), stdout);
  return 0;
}

}  // namespace

int RunPlanRequire() {
  const UnitSpec unit = UnitFromFlags();
  if (FLAGS_target.empty()) throw InputError("--target is required (target.yaml: 1-sigma targets)");
  const TargetSpec target = ReadTargetYaml(FLAGS_target);
  if (!(FLAGS_turn_s > 0.0)) throw InputError("--turn_s must be positive");
  if (!(FLAGS_move_s > 0.0)) throw InputError("--move_s must be positive");
  if (!FLAGS_temperatures_c.empty()) return RequireTemperatureCount(unit, target);
  RequireOptions o;
  o.evaluate = EvaluateOptionsFromFlags();
  o.move_s = FLAGS_move_s;
  const std::vector<MethodRequirement> reqs = RequireBench(PlanFromFlags(), unit, target, FLAGS_turn_s, o, &Progress);
  std::fputs(FormatRequirements(reqs, target).c_str(), stdout);
  if (!FLAGS_out.empty()) {
    WriteFileAtomic(FLAGS_out, RequirementsJson(reqs));
    std::printf("wrote %s\n", FLAGS_out.c_str());
  }
  return 0;
}

namespace {

// The campaign's length at the bench's durations: the simulator's timeline
// (statics, turns, moves between set-ups), first to last sample.
double CampaignMinutes(const Plan& plan) {
  SimulatorOptions so;
  so.plan = plan;
  so.static_s = FLAGS_static_s;
  so.turn_s = FLAGS_turn_s;
  so.move_s = FLAGS_move_s;
  so.truth_only = true;
  const SimulatedRun& run = Simulate(so).runs[0];
  return (run.t_last_s - run.t_first_s) / 60.0;
}

}  // namespace

int RunPlanMake() {
  if (FLAGS_out.empty()) throw InputError("--out is required (the plan.yaml to write)");
  const Plan plan = StandardPlan(StandardPlanVariant(FLAGS_variant));
  ValidatePlan(plan, FLAGS_out);
  WritePlanYaml(plan, FLAGS_out);
  std::printf("wrote %s: plan '%s', %zu statics, %zu turns\n", FLAGS_out.c_str(), FLAGS_variant.c_str(),
              plan.StaticIndices().size(), plan.RotationIndices().size());
  if (FLAGS_variant == "extended") {
    // The extended terms' plan (issue 16): what it costs against the paper's.
    if (!(FLAGS_static_s > 0.0) || !(FLAGS_turn_s > 0.0) || !(FLAGS_move_s > 0.0)) {
      throw InputError("--static_s, --turn_s and --move_s must be positive");
    }
    const double paper = CampaignMinutes(DefaultPlan()), extended = CampaignMinutes(plan);
    std::printf("campaign time (statics %.4g s, turns %.4g s, moves %.4g s): %.1f min, the paper's plan %.1f min "
                "(+%.1f min); more attitudes and horizontal turns for the extended terms (their sigmas: plan evaluate "
                "--model extended --plan %s)\n",
                FLAGS_static_s, FLAGS_turn_s, FLAGS_move_s, extended, paper, extended - paper, FLAGS_out.c_str());
  }
  return 0;
}

}  // namespace simucal::tools
