// A campaign folder (contract.md "A campaign on disk").
#include <string>

#include "src/base/error.h"
#include "src/data/io/campaign_io.h"
#include "src/data/sensor_units.h"
#include "src/data/io/file_util.h"

namespace simucal {

Campaign LoadCampaign(const std::string& dir, const LoadOptions& options,
                      std::vector<std::string>* warnings) {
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
    const std::string listed = config_path + " lists run '" + name + "' but ";
    if (!IsDirectory(run_dir)) throw InputError(listed + "folder " + run_dir + " does not exist");
    const std::string csv = JoinPath(run_dir, "imu.csv");
    const bool has_csv = PathExists(csv), has_gz = PathExists(csv + ".gz");
    if (!has_csv && !has_gz) throw InputError(listed + csv + "(.gz) does not exist");
    if (has_csv && has_gz) {
      throw InputError(run_dir, 0, "both imu.csv and imu.csv.gz exist; keep only one");
    }
    RunData run;
    run.name = name;
    run.imu_path = has_csv ? csv : csv + ".gz";
    std::string warning;
    run.log = ReadImuCsvCached(run.imu_path, config.output, options.cache_dir, &warning);
    if (!warning.empty() && warnings != nullptr) warnings->push_back(warning);
    ConvertLogToSi(config, &run.log);  // the campaign's units and nominal conversions
    const std::string segments_path = JoinPath(run_dir, "segments.csv");
    if (PathExists(segments_path)) {
      run.segments = ReadSegmentsCsv(segments_path);
      if (campaign.plan) CheckSegments(*run.segments, *campaign.plan, segments_path);
    }
    campaign.runs.push_back(std::move(run));
  }

  const std::string truth_path = JoinPath(dir, "truth.json");
  if (PathExists(truth_path)) campaign.truth = ReadTruthJson(truth_path);
  campaign.site = config.MakeSite();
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
