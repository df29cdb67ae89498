// Flags that several subcommands share (gflags names are global).
#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include <gflags/gflags.h>

#include <cmath>

#include "src/base/error.h"
#include "src/base/format.h"
#include "src/data/io/campaign_io.h"
#include "src/model/earth.h"
#include "tools/commands.h"

// Each command describes these for itself (tools/flags_help.cc); the texts
// here are what they share.
DEFINE_string(out, "", "what the command writes (its --help says what)");
DEFINE_string(campaign, "", "campaign folder (campaign.yaml, plan.yaml, RUN/imu.csv, RUN/segments.csv)");
DEFINE_int32(threads, 2, "worker threads; the results do not depend on it");
DEFINE_string(run, "", "one run, by its name in campaign.yaml");
DEFINE_int32(trials, 500, "Monte Carlo studies: number of simulated campaigns");
DEFINE_string(csv, "", "studies: also write the tables as CSV to this file");
DEFINE_string(calibration, "", "REPORT.json whose run's parameters to use");
DEFINE_bool(allow_failed, false,
            "use a calibration whose verdict is failed (its parameters are not to be trusted), to look at what "
            "they do; without it such a calibration is refused");
DEFINE_bool(allow_extrapolation, false,
            "use a thermal calibration beyond the temperatures it was made over (REPORT.json thermal.range_c, "
            "with the larger of 5 degC and 10 % of the range either side), where its polynomials are untested; "
            "without it such a temperature is refused");
DEFINE_string(gyro_unit, "rad/s",
              "unit of the gyro columns: rad/s | deg/s | deg/h | counts (increments: the unit times seconds)");
DEFINE_string(acc_unit, "m/s^2", "unit of the accelerometer columns: m/s^2 | g | counts");
DEFINE_string(noise_json, "", "a NOISE.json of simucal noise (docs/formats.md)");
DEFINE_string(cache_dir, "",
              "keep a binary copy of each parsed imu.csv here (about half the text's size), read instead of "
              "the text while the log is unchanged (same size, mtime, inode): a refit of a large log skips "
              "the parsing; empty: no cache");

DECLARE_double(latitude_deg);  // the site (defined with simulate's flags)
DECLARE_double(height_m);
DECLARE_double(gravity_mps2);

namespace simucal::tools {

CampaignConfig SiteFromFlags(bool latitude_always) {
  const auto given = [](const char* flag) { return !gflags::GetCommandLineFlagInfoOrDie(flag).is_default; };
  CampaignConfig c;
  if (latitude_always || given("latitude_deg")) {
    if (!(std::abs(FLAGS_latitude_deg) <= 90.0)) {
      throw InputError("--latitude_deg " + FormatShortest(FLAGS_latitude_deg) + " is not a latitude (-90 .. 90)");
    }
    c.latitude_deg = FLAGS_latitude_deg;
  }
  // The height as the latitude: simulate's default site, else only given.
  if (latitude_always || given("height_m")) {
    if (!std::isfinite(FLAGS_height_m)) {
      throw InputError("--height_m must be a number of metres, not " + FormatShortest(FLAGS_height_m));
    }
    c.height_m = FLAGS_height_m;
  }
  // 0, the default, is "not given"; anything else must be a g.
  if (FLAGS_gravity_mps2 != 0.0) {
    if (!(FLAGS_gravity_mps2 > 0.0) || !std::isfinite(FLAGS_gravity_mps2)) {
      throw InputError("--gravity_mps2 must be a positive number of m/s^2 (or 0: not given), not " +
                       FormatShortest(FLAGS_gravity_mps2));
    }
    const double latitude_rad = c.latitude_deg ? *c.latitude_deg * kDegToRad : std::nan("");
    const std::string why = ImplausibleGravity(FLAGS_gravity_mps2, latitude_rad, c.height_m);
    if (!why.empty()) throw InputError("--gravity_mps2 " + why);
    c.gravity_mps2 = FLAGS_gravity_mps2;
  }
  return c;
}

Campaign LoadCampaignFromFlags(StageProfile* profile, int64_t stream_min_bytes) {
  LoadOptions options;
  options.stream_min_bytes = stream_min_bytes;
  options.cache_dir = FLAGS_cache_dir;
  options.profile = profile;
  options.read_threads = std::max(1, FLAGS_threads);
  std::vector<std::string> warnings;
  Campaign campaign = LoadCampaign(FLAGS_campaign, options, &warnings);
  for (const std::string& w : warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  return campaign;
}

}  // namespace simucal::tools
