// Readers and writers of the campaign files (contract.md). Every reader
// throws InputError naming the file, the line and the problem; no reader
// modifies its input. Writers write to a temporary name and rename, so a
// failure never leaves a partial file.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "src/base/cpu_time.h"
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
// non-comment line, columns by name, extra columns ignored, except the
// thermometers' (contract "Extensions": temp_c, or temp_gyro_c and
// temp_acc_c, after the six sensor columns, degC), read into ImuLog's
// temp_gyro_c and temp_acc_c. The streaming readers check them and hand
// them on with each block (StreamImuCsv; a stream from the binary cache
// leaves them out).
// The output kind an imu.csv[.gz] holds, from its header (dthx: increment,
// gx: rate); throws InputError when it names neither.
OutputKind ImuCsvKind(const std::string& path);
// threads: a plain file's text is parsed by that many threads in chunks
// (the same samples and messages as one).
ImuLog ReadImuCsv(const std::string& path, OutputKind kind, int threads = 1);
void WriteImuCsv(const ImuLog& log, const std::string& path);  // gzip if path ends in .gz
// WriteImuCsv's pieces, for writers that stream: the header line of a
// kind with 0, 1 (temp_c) or 2 (temp_gyro_c, temp_acc_c) thermometer
// columns, and a sample line (t with 6 decimals, values with 12 digits,
// temperatures, when given, with 4 decimals).
std::string ImuCsvHeader(OutputKind kind, int thermometers = 0);
void AppendImuCsvLine(std::string* out, double t, const std::array<double, 6>& v,
                      const double* temp_gyro_c = nullptr, const double* temp_acc_c = nullptr);

// A block of consecutive samples of a log, in file order, for the streaming
// readers: memory independent of the log's length.
struct ImuBlock {
  const double* t;
  const std::array<double, 6>* v;
  const int* line;  // file line of each sample (for messages)
  size_t size;
  // The thermometers of each sample as in ImuLog (temp_gyro_c: temp_c or
  // temp_gyro_c; temp_acc_c: null with one thermometer); null without.
  const double* temp_gyro_c = nullptr;
  const double* temp_acc_c = nullptr;
};
// Receives each block in turn; returns false to stop reading (the rest of
// the file is then neither read nor checked).
using ImuBlockSink = std::function<bool(const ImuBlock&)>;
// A log's samples handed to sink in blocks, in file order, each call from
// the beginning: a log not held in memory (RunData::stream).
using SampleStream = std::function<void(const ImuBlockSink&)>;

// The storage of one block.
struct ImuBlockBuffer {
  static constexpr size_t kCapacity = 4096;
  std::vector<double> t = std::vector<double>(kCapacity);
  std::vector<std::array<double, 6>> v = std::vector<std::array<double, 6>>(kCapacity);
  std::vector<int> line = std::vector<int>(kCapacity);
  std::vector<double> temp_gyro_c, temp_acc_c;  // kCapacity each when the log has them, else empty
  size_t size = 0;
  ImuBlock View() const {
    return {t.data(), v.data(), line.data(), size, temp_gyro_c.empty() ? nullptr : temp_gyro_c.data(),
            temp_acc_c.empty() ? nullptr : temp_acc_c.data()};
  }
};

// ReadImuCsv's samples (the same parser and checks) handed to sink a block
// at a time instead of kept: one pass, the text through StreamedLines'
// buffer. The sample count check (at least 2) comes before the last block.
void StreamImuCsv(const std::string& path, OutputKind kind, const ImuBlockSink& sink);

// ReadImuCsv through a binary cache in cache_dir (src/data/io/imu_cache.cc):
// a cache made from the same file (same size, mtime and inode) is read
// instead of the text, else the text is parsed and the cache written. An
// empty cache_dir reads the text. A cache that cannot be written sets
// *warning and the samples are returned all the same.
ImuLog ReadImuCsvCached(const std::string& path, OutputKind kind, const std::string& cache_dir,
                        std::string* warning, int threads = 1);
// The cache file of source in cache_dir.
std::string ImuCachePath(const std::string& cache_dir, const std::string& source);
// Runs stream(s) (one of the streaming readers above, s its sink) on a
// second thread that reads up to `depth` blocks ahead of sink, which runs
// on this one: parsing and the sink's work overlap on two cores. Blocks
// reach sink in order; sink returning false stops the reader; an error of
// either is rethrown here, the reader's only after sink has had every block
// before it (so the first error in file order wins, as without the thread).
void StreamReadAhead(const std::function<void(const ImuBlockSink&)>& stream, const ImuBlockSink& sink,
                     size_t depth = 4);

// StreamImuCsv through the cache: a valid cache of path in cache_dir is
// streamed (read a block at a time, never whole), else the text; no cache is
// written (that needs the whole log: ReadImuCsvCached). *from_cache (may be
// null) says which was read.
void StreamImuCsvCached(const std::string& path, OutputKind kind, const std::string& cache_dir,
                        const ImuBlockSink& sink, bool* from_cache);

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
  // A log streamed instead of held (LoadOptions::stream_min_bytes): log is
  // then empty and stream replays the samples in SI, as log would hold them
  // (ExtractMeasurementsStreamed).
  SampleStream stream;
  bool streamed() const { return static_cast<bool>(stream); }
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
  // When set, the CPU time (of the process: the reader's threads too) of
  // reading the logs ("parse imu.csv", or with a cache_dir "read imu.csv or
  // its cache") and of the other files goes there.
  StageProfile* profile = nullptr;
  int read_threads = 1;  // threads parsing each imu.csv (ReadImuCsv)
  // Long logs (issue 17): a turntable run (plan.yaml) with segments.csv
  // whose imu.csv[.gz] holds at least this many bytes is not read but
  // streamed (RunData::stream, memory independent of its length); negative:
  // every log is read.
  int64_t stream_min_bytes = -1;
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
// The log of run `name` of the campaign in dir whose campaign.yaml is
// config_path: DIR/NAME/imu.csv or imu.csv.gz; throws InputError when the
// folder or the log is missing or both files exist.
std::string RunImuPath(const std::string& dir, const std::string& config_path, const std::string& name);

// A log streamed in SI: StreamImuCsvCached with every sample converted by
// the campaign's units and nominal conversions (SiConversion,
// src/data/sensor_units.h, as LoadCampaign converts whole logs).
void StreamImuSi(const std::string& path, const CampaignConfig& config, const std::string& cache_dir,
                 const ImuBlockSink& sink, bool* from_cache = nullptr);

}  // namespace simucal
