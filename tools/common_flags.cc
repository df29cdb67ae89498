// Flags that several subcommands share (gflags names are global).
#include <cstdio>
#include <string>
#include <vector>

#include <gflags/gflags.h>

#include "src/data/io/campaign_io.h"
#include "tools/commands.h"

DEFINE_string(out, "",
              "what to write: the campaign folder (simulate, required), REPORT.json (calibrate, required), segments.csv (segment, one run), the report folder (report), the corrected imu.csv (apply), the exported file (export)");
DEFINE_string(campaign, "", "campaign folder (campaign.yaml, plan.yaml, RUN/imu.csv, RUN/segments.csv)");
DEFINE_int32(threads, 2, "worker threads: runs (calibrate) or trials (studies) in parallel, the log read ahead on a second one (noise, 2 or more); results do not depend on it");
DEFINE_string(run, "", "only this run of the campaign (default: every run of campaign.yaml)");
DEFINE_int32(trials, 500, "Monte Carlo studies: number of simulated campaigns");
DEFINE_string(csv, "", "studies: also write the tables as CSV to this file");
DEFINE_string(calibration, "", "REPORT.json whose run's parameters to use (apply: correct the samples; export: write)");
DEFINE_string(noise_json, "",
              "a NOISE.json of simucal noise (docs/formats.md), each triad's number the largest of its three axes: "
              "export --format kalibr takes its four noise keys from it (white noise N, random walk K; an "
              "unresolved K is its 2-sigma upper bound, said in a comment; --acc/gyro_random_walk still win); "
              "plan evaluate/require take the unit's noise from it in place of unit.yaml's noise and "
              "bias_instability (N as ARW/VRW, the flicker floor B as a Gauss-Markov bias of 1.076 B, tau the "
              "floor's averaging time / 1.89), and unit.yaml may leave noise out");
DEFINE_string(cache_dir, "",
              "keep a binary copy of each parsed imu.csv here (about half the text's size), read instead of "
              "the text while the log is unchanged (same size, mtime, inode): a refit of a large log skips "
              "the parsing; empty: no cache");

namespace simucal::tools {

Campaign LoadCampaignFromFlags() {
  LoadOptions options;
  options.cache_dir = FLAGS_cache_dir;
  std::vector<std::string> warnings;
  Campaign campaign = LoadCampaign(FLAGS_campaign, options, &warnings);
  for (const std::string& w : warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  return campaign;
}

}  // namespace simucal::tools
