// simucal model-study: how often --model auto keeps the extended terms a
// unit has (at --present_sigmas of their sigma) and how often it keeps
// terms a unit does not have, over a seeded Monte Carlo of simulated
// campaigns (problems/model_study.h).
#include <chrono>
#include <cstdio>
#include <string>

#include <gflags/gflags.h>

#include "problems/model_study.h"
#include "src/base/error.h"
#include "tools/commands.h"
#include "tools/progress.h"

DEFINE_double(present_sigmas, 10.0,
              "model-study: each term of a present group at this many of its sigmas (from a campaign without them)");
DECLARE_uint64(seed);
DECLARE_int32(threads);
DECLARE_int32(trials);
DECLARE_double(model_false_alarm);

namespace simucal::tools {

int RunModelStudy() {
  if (FLAGS_trials < 2) throw InputError("--trials must be at least 2");
  if (FLAGS_threads < 1) throw InputError("--threads must be at least 1");
  if (!(FLAGS_present_sigmas > 0.0)) throw InputError("--present_sigmas must be positive");
  if (!(FLAGS_model_false_alarm > 0.0 && FLAGS_model_false_alarm < 0.5)) {
    throw InputError("--model_false_alarm must be in (0, 0.5)");
  }
  ModelStudyOptions o;
  o.simulator = SimulatorOptionsFromFlags();
  o.trials = FLAGS_trials;
  o.threads = FLAGS_threads;
  o.seed = FLAGS_seed;
  o.present_sigmas = FLAGS_present_sigmas;
  o.joint.model_false_alarm = FLAGS_model_false_alarm;
  const auto start = std::chrono::steady_clock::now();
  const ProgressLine progress;
  const ModelStudyResult r = simucal::RunModelStudy(o, [&](int done, int total) {
    progress.Show(done, total, std::to_string(done) + "/" + std::to_string(total) + " trials");
  });
  const double elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("%s preset, %.3g deg table, %.4g Hz, statics %.4g s, turns %.4g s (%.1f s, %d threads)\n",
              o.simulator.preset.c_str(), o.simulator.roughness_deg, o.simulator.rate_hz, o.simulator.static_s,
              o.simulator.turn_s, elapsed_s, o.threads);
  std::fputs(FormatModelStudy(r, o).c_str(), stdout);
  return 0;
}

}  // namespace simucal::tools
