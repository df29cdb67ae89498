// simucal consistency: the joint estimator over a seeded Monte Carlo of
// simulated campaigns (issue 4): are its sigmas honest, is it better than
// the closed-form methods, how do their iterations approach it. The
// statistics are problems/joint_study_summary.h's.
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include <gflags/gflags.h>

#include "problems/joint_study.h"
#include "problems/joint_study_summary.h"
#include "src/base/error.h"
#include "src/data/io/file_util.h"
#include "tools/commands.h"
#include "tools/progress.h"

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
  ModelFromFlags(CalibrationMethod::kJoint, &o.joint);
  const auto start = std::chrono::steady_clock::now();
  const ProgressLine progress;
  const std::vector<JointTrial> trials = RunJointStudy(o, [&](int done, int total) {
    progress.Show(done, total,
                  std::to_string(done) + "/" + std::to_string(total) + " campaigns (" +
                      std::to_string(100 * done / total) + " %)");
  });
  const double elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const JointStudySummary summary = SummarizeJointStudy(trials, o.closed_form_iterations);
  std::printf("%d campaigns: %s preset, %.3g deg table, %.4g Hz %s, statics %.4g s, turns %.4g s (%.1f s, %d threads)\n\n",
              summary.trials, o.simulator.preset.c_str(), o.simulator.roughness_deg, o.simulator.rate_hz,
              OutputKindName(o.simulator.output), o.simulator.static_s, o.simulator.turn_s, elapsed_s, o.threads);
  std::fputs(FormatJointStudySummary(summary).c_str(), stdout);
  if (!FLAGS_csv.empty()) {
    WriteFileAtomic(FLAGS_csv, JointStudySummaryCsv(summary));
    std::printf("\nwrote %s\n", FLAGS_csv.c_str());
  }
  return 0;
}

}  // namespace simucal::tools
