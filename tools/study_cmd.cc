// simucal study: the paper's accuracy claims by simulation (issue 3, item
// 6): relative errors of every parameter after iterations 1 and 2 of each
// closed-form method against the table's roughness, simulated beside the
// analytic prediction.
#include <chrono>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include <gflags/gflags.h>

#include "src/base/error.h"
#include "src/data/io/file_util.h"
#include "src/methods/study.h"
#include "tools/commands.h"
#include "tools/progress.h"

DEFINE_string(roughnesses_deg, "0.25,0.5,1,2,3",
              "table roughnesses to study: per-axis 1-sigma of the set-up attitudes, deg, comma-separated");
DEFINE_string(methods, "sequential,scalar,scalar_programmed",
              "closed-form methods to study, comma-separated: sequential, scalar (coefficients from the "
              "measured direction), scalar_programmed (coefficients from the plan, relation (P14))");
DEFINE_bool(noise, false,
            "add the preset's sensor noise (100 Hz, 60 s statics); default noise-free (50 Hz, 1 s statics), "
            "the methodological error");
DEFINE_bool(by_parameter, false, "print every parameter instead of the parameter groups");
DECLARE_int32(trials);
DECLARE_int32(threads);
DECLARE_string(csv);
DECLARE_uint64(seed);
DECLARE_string(preset);

namespace simucal::tools {

namespace {

std::vector<std::string_view> SplitList(const std::string& text) {
  std::vector<std::string_view> fields;
  SplitCsvLine(text, &fields);
  return fields;
}

std::vector<double> ParseRoughnesses(const std::string& text) {
  std::vector<double> out;
  for (std::string_view field : SplitList(text)) {
    double v = 0.0;
    const NumberStatus status = ParseNumber(field, &v);
    if (status != NumberStatus::kOk) throw InputError("--roughnesses_deg: " + DescribeNumberError(field, status));
    out.push_back(v);
  }
  return out;
}

}  // namespace

int RunStudy() {
  AccuracyStudyOptions o;
  o.preset = FLAGS_preset;
  o.roughness_deg = ParseRoughnesses(FLAGS_roughnesses_deg);
  o.methods.clear();
  for (std::string_view name : SplitList(FLAGS_methods)) o.methods.push_back(StudyMethodByName(std::string(name)));
  o.trials = FLAGS_trials;
  o.noise = FLAGS_noise;
  o.seed = FLAGS_seed;
  o.threads = FLAGS_threads;
  ValidateStudyOptions(o);

  const ProgressLine progress;
  const auto start = std::chrono::steady_clock::now();
  const AccuracyStudy study = RunAccuracyStudy(o, [&](double roughness, int done, int total) {
    char text[96];
    std::snprintf(text, sizeof(text), "roughness %g deg: %d/%d campaigns", roughness, done, total);
    progress.Show(done, total, text);
  });
  const double elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::fputs(FormatAccuracyStudy(study, FLAGS_by_parameter).c_str(), stdout);
  std::printf("\n%zu roughnesses x %d campaigns in %.1f s on %d threads\n", o.roughness_deg.size(), o.trials,
              elapsed_s, o.threads);
  if (!FLAGS_csv.empty()) {
    WriteFileAtomic(FLAGS_csv, AccuracyStudyCsv(study));
    std::printf("wrote %s\n", FLAGS_csv.c_str());
  }
  return 0;
}

}  // namespace simucal::tools
