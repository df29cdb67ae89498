// Readers and writers of the campaign files (contract.md). Every reader
// throws InputError naming the file, the line and the problem; no reader
// modifies its input. Writers write to a temporary name and rename, so a
// failure never leaves a partial file.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "src/data/campaign.h"

namespace simucal {

// campaign.yaml. gyro_unit and acc_unit are kept in their rate spelling
// (rad/s, deg/s, deg/h, counts; m/s^2, g, counts); for output: increment
// the file may also spell them times seconds (rad, deg, counts*s; m/s,
// g*s, counts*s).
CampaignConfig ReadCampaignYaml(const std::string& path);
void WriteCampaignYaml(const CampaignConfig& config, const std::string& path);

// plan.yaml (validated with ValidatePlan after reading)
Plan ReadPlanYaml(const std::string& path);
void WritePlanYaml(const Plan& plan, const std::string& path);

// imu.csv or imu.csv.gz (by the name's ending): header on the first
// non-comment line, columns by name, extra columns ignored.
// The output kind an imu.csv[.gz] holds, from its header (dthx: increment,
// gx: rate); throws InputError when it names neither.
OutputKind ImuCsvKind(const std::string& path);
ImuLog ReadImuCsv(const std::string& path, OutputKind kind);
void WriteImuCsv(const ImuLog& log, const std::string& path);  // gzip if path ends in .gz

// ReadImuCsv through a binary cache in cache_dir (src/data/io/imu_cache.cc):
// a cache made from the same file (same size, mtime and inode) is read
// instead of the text, else the text is parsed and the cache written. An
// empty cache_dir reads the text. A cache that cannot be written sets
// *warning and the samples are returned all the same.
ImuLog ReadImuCsvCached(const std::string& path, OutputKind kind, const std::string& cache_dir,
                        std::string* warning);
// The cache file of source in cache_dir.
std::string ImuCachePath(const std::string& cache_dir, const std::string& source);

// segments.csv; CheckSegments against the plan: a row whose step the plan
// lacks, a plan step missing, t_end <= t_start.
Segments ReadSegmentsCsv(const std::string& path);
void WriteSegmentsCsv(const Segments& segments, const std::string& path);
void CheckSegments(const Segments& segments, const Plan& plan, const std::string& path);

// truth.json
Truth ReadTruthJson(const std::string& path);
void WriteTruthJson(const Truth& truth, const std::string& path);

}  // namespace simucal

namespace simucal {

// A whole campaign folder: campaign.yaml, plan.yaml (absent: a handheld
// session), each run's imu.csv[.gz] and segments.csv, truth.json if present.
struct RunData {
  std::string name;
  std::string imu_path;
  ImuLog log;
  std::optional<Segments> segments;  // absent when the run has no segments.csv
};

struct Campaign {
  std::string dir;
  CampaignConfig config;
  std::optional<Plan> plan;
  std::vector<RunData> runs;
  std::optional<Truth> truth;
  Site site;  // config.MakeSite()
};

struct LoadOptions {
  std::string cache_dir;  // the binary cache of the parsed logs; empty: none
};
// warnings: what the loader could not do that the result does not need
// (e.g. a cache it could not write); may be null.
Campaign LoadCampaign(const std::string& dir, const LoadOptions& options = {},
                      std::vector<std::string>* warnings = nullptr);

// Writes a campaign folder whole or not at all: fill(tmp) writes the files
// into a fresh sibling folder DIR.partial.PID, whose entries then become
// dir (a rename; an existing folder gets them moved in). Refused, before
// anything is written, when dir holds a campaign.yaml or is a file, and
// before anything is moved when dir holds an entry of the same name. On
// any failure the temporary folder is removed.
void WriteCampaignFolder(const std::string& dir, const std::function<void(const std::string& tmp)>& fill);

// The run called `name` (empty: every run, in campaign.yaml's order);
// InputError naming the runs there are when the campaign has no such run.
std::vector<const RunData*> SelectRuns(const Campaign& campaign, const std::string& name);

}  // namespace simucal
