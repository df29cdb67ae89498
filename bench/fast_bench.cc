// Benchmarks of issue 18 (close to the limit): a campaign's refit at
// parsing speed, the handheld refit, large logs (the Monte Carlo trial is
// BM_MonteCarlo in joint_bench.cc).
// CPU time is what they report besides wall time (the machine is shared):
// Google Benchmark's "CPU" column is the main thread's, the counters
// *_cpu_ms are of the stages (calibrate --profile's clock). Run e.g.
//   build/simucal_bench --benchmark_filter=Issue18
// The campaigns are simulated into a temporary folder once (removed at
// exit); the large log (6.6 M samples, 800 MB of text) only when its
// benchmarks are selected.
#include <unistd.h>

#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>

#include <benchmark/benchmark.h>

#include "problems/campaign_calibration.h"
#include "src/base/cpu_time.h"
#include "src/data/io/campaign_io.h"
#include "src/data/measurements.h"
#include "src/methods/closed_form.h"
#include "src/sim/random.h"
#include "src/sim/simulator.h"

namespace simucal {
namespace {

namespace fs = std::filesystem;

// Temporary campaign folders, removed at exit.
struct TempDirs : std::map<std::string, std::string> {
  ~TempDirs() {
    for (const auto& [key, dir] : *this) fs::remove_all(dir);
  }
};

std::string TempDir(const std::string& key) {
  return (fs::temp_directory_path() / ("simucal_bench18_" + std::to_string(::getpid()) + "_" + key)).string();
}

// `simucal simulate --rate_hz R --static_s S --turn_s 20 --move_s 10` (one
// run, seed 1), written as simulate writes it.
const std::string& CampaignDir(double rate_hz, double static_s) {
  static TempDirs dirs;
  const std::string key = std::to_string(static_cast<int>(rate_hz)) + "_" + std::to_string(static_cast<int>(static_s));
  auto it = dirs.find(key);
  if (it == dirs.end()) {
    SimulatorOptions o;
    o.rate_hz = rate_hz;
    o.static_s = static_s;
    o.turn_s = 20.0;
    o.move_s = 10.0;
    const std::string dir = TempDir(key);
    WriteSimulatedCampaign(Simulate(o), dir, false);
    it = dirs.emplace(key, dir).first;
  }
  return it->second;
}

// The 100 Hz campaign of the issue: 94 k samples, 11 MB of text.
const std::string& Campaign100Hz() { return CampaignDir(100.0, 30.0); }
// A 1 kHz run of 6.6 M samples (statics of 300 s), 800 MB of text.
const std::string& CampaignLarge() { return CampaignDir(1000.0, 300.0); }

std::string ImuPath(const std::string& dir) { return dir + "/run01/imu.csv"; }

void ReportStages(benchmark::State& state, const StageProfile& p, int64_t iterations) {
  for (const auto& [name, s] : p.stages) {
    std::string key;
    for (char c : name) key += (std::isalnum(static_cast<unsigned char>(c)) ? c : '_');
    state.counters[key + "_cpu_ms"] = 1e3 * s / static_cast<double>(iterations);
  }
}

// CalibrateCampaign of campaign on `threads` threads, its stages' CPU
// time in counters.
void CalibrateLoop(benchmark::State& state, const Campaign& campaign, int threads) {
  CampaignCalibrationOptions o;
  o.threads = threads;
  StageProfile profile;
  for (auto _ : state) {
    const CampaignCalibration c = CalibrateCampaign(campaign, o);
    profile.Merge(c.profile);
    benchmark::DoNotOptimize(c.text.size());
  }
  ReportStages(state, profile, state.iterations());
}

// Parsing an increment imu.csv on state.range(0) threads, its bytes a second.
void ParseLoop(benchmark::State& state, const std::string& path) {
  const int threads = static_cast<int>(state.range(0));
  for (auto _ : state) {
    const ImuLog log = ReadImuCsv(path, OutputKind::kIncrement, threads);
    benchmark::DoNotOptimize(log.t.back());
  }
  state.SetBytesProcessed(state.iterations() * static_cast<int64_t>(fs::file_size(path)));
}

// Parsing imu.csv of the 100 Hz campaign (11 MB) on 1 and 2 threads.
void BM_Issue18_ParseCampaign(benchmark::State& state) { ParseLoop(state, ImuPath(Campaign100Hz())); }
BENCHMARK(BM_Issue18_ParseCampaign)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

// Parsing a large imu.csv given by SIMUCAL_PARSE_FILE (an increment log,
// e.g. the 800 MB log of issue 18: `simucal simulate --rate_hz 1000
// --static_s 300 --turn_s 20 --move_s 10`) on 1 and 2 threads, wall time:
// the "from text" figure of the large-log target.
void BM_Issue18_ParseFile(benchmark::State& state) {
  const char* path = std::getenv("SIMUCAL_PARSE_FILE");
  if (path == nullptr || !fs::exists(path)) {
    state.SkipWithError("set SIMUCAL_PARSE_FILE to an imu.csv");
    return;
  }
  ParseLoop(state, path);
}
BENCHMARK(BM_Issue18_ParseFile)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

// calibrate's work after loading: CalibrateCampaign (segments check,
// measurements, closed-form cross-check and start, joint solve, covariance,
// report text) of the 100 Hz campaign, one thread; the stages in counters.
void BM_Issue18_CalibrateCampaign(benchmark::State& state) {
  const Campaign campaign = LoadCampaign(Campaign100Hz());
  CalibrateLoop(state, campaign, 1);
}
BENCHMARK(BM_Issue18_CalibrateCampaign)->Unit(benchmark::kMillisecond);

// The handheld refit of the Xsens log of imu_tk (import excluded: the
// campaign is imported once), whole CalibrateCampaign. The log's folder
// from SIMUCAL_XSENS_DIR, default /work/shared/datasets/xsens-imutk.
void BM_Issue18_HandheldXsens(benchmark::State& state) {
  const char* env = std::getenv("SIMUCAL_XSENS_DIR");
  const std::string src = env != nullptr ? env : "/work/shared/datasets/xsens-imutk";
  if (!fs::exists(src + "/xsens_acc.mat")) {
    state.SkipWithError(("no " + src + "/xsens_acc.mat (set SIMUCAL_XSENS_DIR)").c_str());
    return;
  }
  static TempDirs dirs;
  const std::string dir = TempDir("xsens");
  if (!fs::exists(dir)) {
    // As the capture imports it (simucal import-imutk, not timed).
    const std::string cmd = std::string(SIMUCAL_BINARY) + " import-imutk --acc " + src + "/xsens_acc.mat --gyro " +
                            src + "/xsens_gyro.mat --gravity_mps2 9.81744 --out " + dir + " > /dev/null";
    if (std::system(cmd.c_str()) != 0) {
      state.SkipWithError(("failed: " + cmd).c_str());
      return;
    }
    dirs.emplace("xsens", dir);
  }
  const Campaign campaign = LoadCampaign(dir);
  CalibrateLoop(state, campaign, 1);
}
BENCHMARK(BM_Issue18_HandheldXsens)->Unit(benchmark::kMillisecond);

// The large log (6.6 M samples, 800 MB) from text on 1 and 2 threads, and
// from the binary cache; bytes/s is of the text.
void BM_Issue18_ParseLarge(benchmark::State& state) {
  const std::string path = ImuPath(CampaignLarge());
  const int threads = static_cast<int>(state.range(0));
  for (auto _ : state) {
    const ImuLog log = ReadImuCsv(path, OutputKind::kIncrement, threads);
    benchmark::DoNotOptimize(log.t.back());
  }
  state.SetBytesProcessed(state.iterations() * static_cast<int64_t>(fs::file_size(path)));
}
BENCHMARK(BM_Issue18_ParseLarge)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_Issue18_ReadLargeCache(benchmark::State& state) {
  const std::string path = ImuPath(CampaignLarge());
  const std::string cache = CampaignLarge() + ".cache";
  std::string warning;
  ReadImuCsvCached(path, OutputKind::kIncrement, cache, &warning, 2);
  for (auto _ : state) {
    const ImuLog log = ReadImuCsvCached(path, OutputKind::kIncrement, cache, &warning);
    benchmark::DoNotOptimize(log.t.back());
  }
  state.SetBytesProcessed(state.iterations() * static_cast<int64_t>(fs::file_size(path)));
  fs::remove_all(cache);
}
BENCHMARK(BM_Issue18_ReadLargeCache)->UseRealTime()->Unit(benchmark::kMillisecond);

// calibrate's work on the large log after loading it (from the cache).
void BM_Issue18_CalibrateLarge(benchmark::State& state) {
  const Campaign campaign = LoadCampaign(CampaignLarge());
  CalibrateLoop(state, campaign, 2);
}
BENCHMARK(BM_Issue18_CalibrateLarge)->UseRealTime()->Unit(benchmark::kMillisecond);

// One trial of `simucal consistency`: BM_MonteCarlo/20/2 (joint_bench.cc).

// The white noise of a simulated run: 6 normals a sample. Arg 0: Box-Muller
// (every written campaign), 1: the ziggurat (consistency's trials).
void BM_Issue18_Normals(benchmark::State& state) {
  const NormalMethod method = state.range(0) == 0 ? NormalMethod::kBoxMuller : NormalMethod::kZiggurat;
  NormalStream rng(11, method);
  constexpr int kDraws = 1 << 20;
  for (auto _ : state) {
    double sum = 0.0;
    for (int i = 0; i < kDraws; ++i) sum += rng.Normal();
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(state.iterations() * kDraws);
}
BENCHMARK(BM_Issue18_Normals)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// Simulating consistency's default run (100 Hz, statics 60 s) in memory,
// white noise by Box-Muller (0) or the ziggurat (1), or as the trials do
// since fastmc (2): the ziggurat and the motion profile shared by the trials
// (built once, outside the loop).
void BM_Issue18_SimulateTrial(benchmark::State& state) {
  SimulatorOptions o;
  o.white_noise = state.range(0) == 0 ? NormalMethod::kBoxMuller : NormalMethod::kZiggurat;
  if (state.range(0) == 2) o.motion_profiles = MakeMotionProfiles(o);
  for (auto _ : state) {
    const SimulatedCampaign c = Simulate(o);
    benchmark::DoNotOptimize(c.runs[0].log.t.back());
  }
}
BENCHMARK(BM_Issue18_SimulateTrial)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

// The closed-form cross-check of the 100 Hz campaign: both methods, 4
// iterations each (consistency's default), the iterations after the first
// reading the turns through the composed correction (no copy of them).
void BM_Issue18_ClosedFormIterations(benchmark::State& state) {
  const Campaign campaign = LoadCampaign(Campaign100Hz());
  const RunMeasurements m = ExtractMeasurements(campaign.runs[0].log, *campaign.runs[0].segments, *campaign.plan,
                                                campaign.runs[0].imu_path);
  ClosedFormOptions o;
  o.iterations = 4;
  for (auto _ : state) {
    for (ClosedFormMethod method : {ClosedFormMethod::kSequential, ClosedFormMethod::kScalar}) {
      const ClosedFormResult r = CalibrateClosedForm(method, m, *campaign.plan, campaign.site, o);
      benchmark::DoNotOptimize(r.parameters.gyro.scale[0]);
    }
  }
}
BENCHMARK(BM_Issue18_ClosedFormIterations)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace simucal
