// simucal noise: the Allan deviation of a static log and the fit of its
// noise terms (src/noise), NOISE.json, a console table and optionally a
// plot. The log streams by once: memory does not grow with its length.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <string>

#include <gflags/gflags.h>

#include "src/base/error.h"
#include "src/data/io/campaign_io.h"
#include "src/data/io/file_util.h"
#include "src/noise/noise_analysis.h"
#include "src/noise/noise_json.h"
#include "tools/commands.h"

#ifndef SIMUCAL_NOISE_PLOT_SCRIPT
#define SIMUCAL_NOISE_PLOT_SCRIPT "tools/report/simucal_noise_plot.py"
#endif

DEFINE_string(imu, "",
              "noise: a log alone (imu.csv[.gz], rate or increment by its header) instead of --campaign/--run; "
              "its units by --gyro_unit and --acc_unit (raw counts need a campaign.yaml: use --campaign)");
DEFINE_double(from_s, -std::numeric_limits<double>::infinity(),
              "noise: use the samples whose interval starts at or after this time, s (default: the log's start)");
DEFINE_double(to_s, std::numeric_limits<double>::infinity(),
              "noise: use the samples whose interval ends at or before this time, s (default: the log's end); "
              "reading stops there");
DEFINE_double(max_tau_s, 0.0,
              "noise: the longest averaging time, s (0: a ninth of the log); a log shorter than 9 times it is an error");
DEFINE_int32(taus_per_decade, 10, "noise: averaging times per decade (log-spaced, from one sample)");
DEFINE_bool(check_static, true,
            "noise: refuse a log with motion or a step (window scatter or mean change against its first 32 windows)");
DEFINE_double(static_window_s, 1.0, "noise: the window of the motion check, s");
DEFINE_double(confidence_sigma, 1.0, "noise: the interval adev_low .. adev_high, in normal sigmas (1: 68.3 %)");
DEFINE_string(plot, "", "noise: also draw the Allan deviation per channel with the fit into this PNG (matplotlib)");
DEFINE_string(noise_plot_script, SIMUCAL_NOISE_PLOT_SCRIPT,
              "noise --plot: the plotting script (tools/report/simucal_noise_plot.py)");
DECLARE_string(campaign);
DECLARE_string(gyro_unit);
DECLARE_string(acc_unit);
DECLARE_string(run);
DECLARE_string(out);
DECLARE_string(cache_dir);
DECLARE_int32(threads);

namespace simucal::tools {

namespace {

namespace fs = std::filesystem;

void CheckUnit(const std::string& unit, const std::vector<std::string>& known, const char* flag) {
  for (const std::string& k : known) {
    if (unit == k) return;
  }
  std::string list;
  for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
  throw InputError(std::string("--") + flag + " '" + unit + "': use one of " + list);
}

}  // namespace

int RunNoise() {
  const bool alone = !FLAGS_imu.empty();
  if (alone == !FLAGS_campaign.empty()) {
    throw InputError("give either --campaign DIR --run NAME or --imu FILE (a log alone)");
  }
  std::string path;
  CampaignConfig config;
  if (alone) {
    path = FLAGS_imu;
    config.output = ImuCsvKind(path);
    CheckUnit(FLAGS_gyro_unit, {"rad/s", "deg/s", "deg/h"}, "gyro_unit");
    CheckUnit(FLAGS_acc_unit, {"m/s^2", "g"}, "acc_unit");
    config.gyro_unit = FLAGS_gyro_unit;
    config.acc_unit = FLAGS_acc_unit;
  } else {
    const std::string yaml = JoinPath(FLAGS_campaign, "campaign.yaml");
    if (!IsDirectory(FLAGS_campaign)) throw InputError(FLAGS_campaign, 0, "campaign folder does not exist");
    config = ReadCampaignYaml(yaml);
    std::string run = FLAGS_run;
    if (run.empty()) {
      if (config.runs.size() != 1) {
        throw InputError(yaml, 0, "lists " + std::to_string(config.runs.size()) + " runs: name one with --run");
      }
      run = config.runs[0];
    }
    if (std::find(config.runs.begin(), config.runs.end(), run) == config.runs.end()) {
      throw InputError(yaml, 0, "lists no run '" + run + "'");
    }
    path = RunImuPath(FLAGS_campaign, yaml, run);
  }
  if (!FLAGS_out.empty() && fs::exists(FLAGS_out) && fs::equivalent(FLAGS_out, path)) {
    throw InputError("--out must not be the log: inputs are never modified");
  }
  if (FLAGS_taus_per_decade < 1 || FLAGS_taus_per_decade > 100) throw InputError("--taus_per_decade must be in 1 .. 100");
  if (!(FLAGS_static_window_s > 0.0)) throw InputError("--static_window_s must be positive");
  if (!(FLAGS_confidence_sigma > 0.0 && FLAGS_confidence_sigma <= 5.0)) {
    throw InputError("--confidence_sigma must be in (0, 5]");
  }
  if (FLAGS_max_tau_s < 0.0) throw InputError("--max_tau_s must not be negative");
  if (FLAGS_threads < 1) throw InputError("--threads must be at least 1");

  NoiseOptions o;
  o.allan.taus_per_decade = FLAGS_taus_per_decade;
  o.check_static = FLAGS_check_static;
  o.static_check.window_s = FLAGS_static_window_s;
  o.from_s = FLAGS_from_s;
  o.to_s = FLAGS_to_s;
  o.max_tau_s = FLAGS_max_tau_s;
  o.confidence_z = FLAGS_confidence_sigma;

  const auto start = std::chrono::steady_clock::now();
  StaticLogNoise noise(config.output, o, path);
  bool from_cache = false;
  const ImuBlockSink sink = [&](const ImuBlock& b) { return noise.Add(b); };
  auto read = [&](const ImuBlockSink& s) { StreamImuSi(path, config, FLAGS_cache_dir, s, &from_cache); };
  if (FLAGS_threads >= 2) {
    StreamReadAhead(read, sink);  // parsing on a second core
  } else {
    read(sink);
  }
  const NoiseResult r = noise.Finish();
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::fputs(FormatNoiseTable(r).c_str(), stdout);
  std::printf("(%.2f s%s)\n", elapsed, from_cache ? ", from the cache" : "");
  const std::string json = NoiseJson(r);
  if (!FLAGS_out.empty()) {
    WriteFileAtomic(FLAGS_out, json);
    std::printf("wrote %s\n", FLAGS_out.c_str());
  }
  if (!FLAGS_plot.empty()) {
    // The script reads NOISE.json (a temporary copy) and writes the PNG
    // beside its name; renamed into place when it succeeded.
    const std::string tmp_json = FLAGS_plot + ".noise.json.tmp." + std::to_string(::getpid());
    const std::string tmp_png = FLAGS_plot + ".tmp." + std::to_string(::getpid()) + ".png";
    WriteFileAtomic(tmp_json, json);
    try {
      RunPythonScript(PythonInterpreter(), FLAGS_noise_plot_script, {tmp_json, tmp_png}, "no plot written");
    } catch (...) {
      std::remove(tmp_json.c_str());
      std::remove(tmp_png.c_str());
      throw;
    }
    std::remove(tmp_json.c_str());
    if (std::rename(tmp_png.c_str(), FLAGS_plot.c_str()) != 0) {
      std::remove(tmp_png.c_str());
      throw InputError(FLAGS_plot, 0, "cannot write the plot");
    }
    std::printf("wrote %s\n", FLAGS_plot.c_str());
  }
  return 0;
}

}  // namespace simucal::tools
