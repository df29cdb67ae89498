// Benchmarks of the noise identification (issue 14): 4.73 M samples of six
// channels (allan_variance_ros reports 727.7 s for a log of that size), in
// memory and from imu.csv text. Run on one core:
// taskset -c 0 build/simucal_bench --benchmark_filter=Noise
#include <unistd.h>

#include <filesystem>
#include <string>

#include <benchmark/benchmark.h>

#include "src/data/io/campaign_io.h"
#include "src/noise/noise_analysis.h"
#include "src/sim/static_log.h"

namespace simucal {
namespace {

// 400 Hz for 11825 s: 4.73 M intervals; white noise, bias instability and a
// random walk on every channel, increments.
StaticLogOptions BenchLog() {
  StaticLogOptions o;
  o.rate_hz = 400.0;
  o.duration_s = 11825.0;
  o.seed = 14;
  for (int c = 0; c < 6; ++c) {
    o.noise[c][kWhite] = c < 3 ? 1.5e-6 : 1.7e-4;
    o.noise[c][kBiasInstability] = c < 3 ? 1e-8 : 2e-5;
    o.noise[c][kRandomWalk] = c < 3 ? 1e-10 : 1e-6;
  }
  return o;
}

const ImuLog& InMemory() {
  static const ImuLog log = SimulateStaticLog(BenchLog());
  return log;
}

// The whole analysis of a log in memory: gap and motion checks, the Allan
// deviation of the six channels at every averaging time, the EDF, the fit.
void BM_NoiseInMemory(benchmark::State& state) {
  const ImuLog& log = InMemory();
  for (auto _ : state) {
    const NoiseResult r = AnalyzeNoise(log, NoiseOptions{}, "bench");
    benchmark::DoNotOptimize(r.channels[0].adev.back());
  }
  state.counters["samples"] = static_cast<double>(log.size());
}
BENCHMARK(BM_NoiseInMemory)->Unit(benchmark::kMillisecond);

// The Allan accumulation alone (the part that grows with the log).
void BM_NoiseAllanOnly(benchmark::State& state) {
  const ImuLog& log = InMemory();
  for (auto _ : state) {
    AllanAccumulator acc;
    for (size_t i = 1; i < log.size(); ++i) {
      ChannelValues y;
      std::copy(log.v[i].begin(), log.v[i].end(), y.begin());
      acc.Add(y);
    }
    benchmark::DoNotOptimize(acc.Finish().size());
  }
}
BENCHMARK(BM_NoiseAllanOnly)->Unit(benchmark::kMillisecond);

// The same from imu.csv text (written once, removed at exit): one streaming
// pass, parse and analysis; bytes/s is of the text.
struct TempCsv {
  std::string path = (std::filesystem::temp_directory_path() /
                      ("simucal_noise_bench_" + std::to_string(getpid()) + ".csv")).string();
  TempCsv() { WriteImuCsv(InMemory(), path); }
  ~TempCsv() { std::filesystem::remove(path); }
};

void BM_NoiseFromCsv(benchmark::State& state) {
  static const TempCsv csv;
  CampaignConfig config;
  config.output = OutputKind::kIncrement;
  for (auto _ : state) {
    StaticLogNoise noise(OutputKind::kIncrement, NoiseOptions{}, csv.path);
    StreamImuSi(csv.path, config, "", [&](const ImuBlock& b) { return noise.Add(b); });
    const NoiseResult r = noise.Finish();
    benchmark::DoNotOptimize(r.channels[0].adev.back());
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) *
                          static_cast<int64_t>(std::filesystem::file_size(csv.path)));
}
BENCHMARK(BM_NoiseFromCsv)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace simucal
