// A campaign folder (contract.md "A campaign on disk").
#include <algorithm>
#include <filesystem>
#include <string>
#include <system_error>

#include "src/base/error.h"
#include "src/data/io/campaign_io.h"
#include "src/data/sensor_units.h"
#include "src/data/io/file_util.h"

namespace simucal {

std::string RunImuPath(const std::string& dir, const std::string& config_path, const std::string& name) {
  const std::string run_dir = JoinPath(dir, name);
  const std::string listed = config_path + " lists run '" + name + "' but ";
  if (!IsDirectory(run_dir)) throw InputError(listed + "folder " + run_dir + " does not exist");
  const std::string csv = JoinPath(run_dir, "imu.csv");
  const bool has_csv = PathExists(csv), has_gz = PathExists(csv + ".gz");
  if (!has_csv && !has_gz) throw InputError(listed + csv + "(.gz) does not exist");
  if (has_csv && has_gz) throw InputError(run_dir, 0, "both imu.csv and imu.csv.gz exist; keep only one");
  return has_csv ? csv : csv + ".gz";
}

void StreamImuSi(const std::string& path, const CampaignConfig& config, const std::string& cache_dir,
                 const ImuBlockSink& sink, bool* from_cache) {
  const SiConversion si(config.Units(), config.output);
  if (si.identity()) return StreamImuCsvCached(path, config.output, cache_dir, sink, from_cache);
  bool first = true;
  double t_before = 0.0;  // the time of the sample before the block
  ImuBlockBuffer converted;
  StreamImuCsvCached(
      path, config.output, cache_dir,
      [&](const ImuBlock& b) {
        std::copy(b.v, b.v + b.size, converted.v.begin());
        for (size_t i = 0; i < b.size; ++i) {
          // As ConvertLogToSi: the first sample of the log takes the next one's dt.
          const double dt = i > 0 ? b.t[i] - b.t[i - 1] : first ? (b.size > 1 ? b.t[1] - b.t[0] : 0.0) : b.t[0] - t_before;
          si.Apply(dt, &converted.v[i]);
        }
        first = false;
        t_before = b.t[b.size - 1];
        return sink(ImuBlock{b.t, converted.v.data(), b.line, b.size, b.temp_gyro_c, b.temp_acc_c});
      },
      from_cache);
}

namespace {

// Two runs of a unit never log the same noise: a log equal, sample for
// sample, to an earlier run's is that run's recording again (a run folder
// copied and its log not replaced), which the run-to-run statistics would
// count as a second run. Logs held in memory are compared by value; a
// streamed run (too long to hold) by the bytes of its file, which catches
// the copied folder but not the same samples written out again.
void CheckDistinctLogs(const std::vector<RunData>& runs) {
  const std::string why =
      ": two runs of a unit never log the same noise, so this is one recording twice (a run folder copied and its "
      "log not replaced?), which would count as two runs in the run-to-run spread; give each run its own log, or "
      "list the run once in campaign.yaml";
  for (size_t j = 1; j < runs.size(); ++j) {
    const ImuLog& b = runs[j].log;
    for (size_t i = 0; i < j; ++i) {
      const ImuLog& a = runs[i].log;
      const std::string earlier = runs[i].imu_path + " (run '" + runs[i].name + "')";
      if (runs[i].streamed() || runs[j].streamed()) {
        if (SameFileBytes(runs[i].imu_path, runs[j].imu_path)) {
          throw InputError(runs[j].imu_path, 0, "the same bytes as " + earlier + why);
        }
        continue;
      }
      if (b.size() < 2 || a.size() != b.size() || !std::equal(a.v.begin(), a.v.end(), b.v.begin()) ||
          !std::equal(a.t.begin(), a.t.end(), b.t.begin())) {
        continue;
      }
      throw InputError(runs[j].imu_path, 0,
                       "the same " + std::to_string(b.size()) + " samples as " + earlier + ", value for value" + why);
    }
  }
}

}  // namespace

Campaign LoadCampaign(const std::string& dir, const LoadOptions& options,
                      std::vector<std::string>* warnings) {
  // Process CPU: the reader parses on several threads.
  const double start_s = ProcessCpuSeconds();
  double logs_s = 0.0;  // of the logs; the rest is the other files
  Campaign campaign;
  campaign.dir = dir;
  const std::string config_path = JoinPath(dir, "campaign.yaml");
  if (!IsDirectory(dir)) throw InputError(dir, 0, "campaign folder does not exist");
  campaign.config = ReadCampaignYaml(config_path);
  const CampaignConfig& config = campaign.config;

  const std::string plan_path = JoinPath(dir, "plan.yaml");
  if (PathExists(plan_path)) {
    campaign.plan = ReadPlanYaml(plan_path);
    if (!config.latitude_deg) {
      throw InputError(config_path, 0,
                       "missing site.latitude_deg, required for a turntable campaign (" +
                           plan_path + " exists)");
    }
  }

  for (const std::string& name : config.runs) {
    const std::string run_dir = JoinPath(dir, name);
    RunData run;
    run.name = name;
    run.imu_path = RunImuPath(dir, config_path, name);
    const std::string segments_path = JoinPath(run_dir, "segments.csv");
    std::error_code size_error;
    const bool stream = campaign.plan && options.stream_min_bytes >= 0 && PathExists(segments_path) &&
                        std::filesystem::file_size(run.imu_path, size_error) >=
                            static_cast<uintmax_t>(options.stream_min_bytes) &&
                        !size_error;
    if (stream) {
      // The text streamed (the binary cache streams no thermometers), read
      // ahead on a second thread.
      run.stream = [path = run.imu_path, config](const ImuBlockSink& sink) {
        StreamReadAhead([&](const ImuBlockSink& s) { StreamImuSi(path, config, "", s, nullptr); }, sink);
      };
    } else {
      std::string warning;
      const double log_start_s = ProcessCpuSeconds();
      run.log = ReadImuCsvCached(run.imu_path, config.output, options.cache_dir, &warning, options.read_threads);
      if (!warning.empty() && warnings != nullptr) warnings->push_back(warning);
      ConvertLogToSi(config, &run.log);  // the campaign's units and nominal conversions
      logs_s += ProcessCpuSeconds() - log_start_s;
    }
    if (PathExists(segments_path)) {
      run.segments = ReadSegmentsCsv(segments_path);
      if (campaign.plan) CheckSegments(*run.segments, *campaign.plan, segments_path);
      // A streamed run's span is known once it streams (ExtractMeasurementsStreamed).
      if (!stream && run.log.size() >= 2) {
        CheckSegmentsWithinSpan(*run.segments, run.log.t.front(), run.log.t.back(), run.imu_path);
      }
    }
    campaign.runs.push_back(std::move(run));
  }
  CheckDistinctLogs(campaign.runs);

  const std::string truth_path = JoinPath(dir, "truth.json");
  if (PathExists(truth_path)) campaign.truth = ReadTruthJson(truth_path);
  campaign.site = config.MakeSite();
  if (options.profile != nullptr) {
    options.profile->Add(options.cache_dir.empty() ? "parse imu.csv" : "read imu.csv or its cache", logs_s);
    options.profile->Add("read the other files", ProcessCpuSeconds() - start_s - logs_s);
  }
  return campaign;
}

std::vector<const RunData*> SelectRuns(const Campaign& campaign, const std::string& name) {
  std::vector<const RunData*> selected;
  std::string names;
  for (const RunData& run : campaign.runs) {
    if (name.empty() || run.name == name) selected.push_back(&run);
    names += (names.empty() ? "" : ", ") + run.name;
  }
  if (selected.empty()) {
    throw InputError("--run '" + name + "': " + JoinPath(campaign.dir, "campaign.yaml") +
                     " lists no such run (its runs: " + names + ")");
  }
  return selected;
}

}  // namespace simucal
