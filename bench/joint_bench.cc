// Benchmarks of one run of the paper's plan (issue 4, issue 6): the data
// are simulated into memory first; what is timed is what a refit does with
// them. Run: build/simucal_bench --benchmark_filter=Joint
#include <map>

#include <benchmark/benchmark.h>

#include "problems/joint_calibration.h"
#include <filesystem>
#include <unistd.h>

#include "src/closed_form.h"
#include "src/io/campaign_io.h"
#include "src/segmentation.h"
#include "src/simulator.h"

namespace simucal {
namespace {

// One simulated run per sample rate, made once.
const SimulatedCampaign& Campaign(double rate_hz) {
  static std::map<double, SimulatedCampaign> cache;
  auto it = cache.find(rate_hz);
  if (it == cache.end()) {
    SimulatorOptions o;
    o.seed = 99;
    o.rate_hz = rate_hz;
    it = cache.emplace(rate_hz, Simulate(o)).first;
  }
  return it->second;
}

// The whole refit from samples in memory: one pass over the samples
// (measurements), the closed-form start, the joint solve and covariance.
void BM_JointRefit(benchmark::State& state) {
  const SimulatedCampaign& c = Campaign(static_cast<double>(state.range(0)));
  const SimulatedRun& run = c.runs[0];
  for (auto _ : state) {
    const RunMeasurements m = ExtractMeasurements(run.log, run.segments, c.plan, "bench");
    const JointRun r = CalibrateJoint(m, &c.plan, c.config, c.site, JointOptions{});
    benchmark::DoNotOptimize(r.result.params.acc.bias[0]);
  }
  state.counters["samples"] = static_cast<double>(run.log.size());
}
BENCHMARK(BM_JointRefit)->Arg(100)->Arg(1000)->Unit(benchmark::kMillisecond);

// The parts: the pass over the samples, the closed-form start, the solve.
void BM_ExtractMeasurements(benchmark::State& state) {
  const SimulatedCampaign& c = Campaign(static_cast<double>(state.range(0)));
  for (auto _ : state) {
    const RunMeasurements m = ExtractMeasurements(c.runs[0].log, c.runs[0].segments, c.plan, "bench");
    benchmark::DoNotOptimize(m.statics.size());
  }
}
BENCHMARK(BM_ExtractMeasurements)->Arg(100)->Arg(1000)->Unit(benchmark::kMillisecond);

void BM_ClosedForm(benchmark::State& state) {
  const SimulatedCampaign& c = Campaign(static_cast<double>(state.range(0)));
  const RunMeasurements m = ExtractMeasurements(c.runs[0].log, c.runs[0].segments, c.plan, "bench");
  const ClosedFormMethod method = state.range(1) == 0 ? ClosedFormMethod::kSequential : ClosedFormMethod::kScalar;
  for (auto _ : state) {
    const ClosedFormResult r = CalibrateClosedForm(method, m, c.plan, c.site, ClosedFormOptions{});
    benchmark::DoNotOptimize(r.parameters.acc.bias[0]);
  }
  state.SetLabel(ClosedFormMethodName(method));
}
BENCHMARK(BM_ClosedForm)->Args({100, 0})->Args({100, 1})->Args({1000, 0})->Args({1000, 1})->Unit(benchmark::kMillisecond);

// The joint solve and covariance alone, from the closed-form start: the
// turns are preintegrated once (plus a re-integration when the solve moves
// far), the iterations touch only per-static and per-turn summaries.
void BM_JointSolve(benchmark::State& state) {
  const SimulatedCampaign& c = Campaign(static_cast<double>(state.range(0)));
  const RunMeasurements m = ExtractMeasurements(c.runs[0].log, c.runs[0].segments, c.plan, "bench");
  const Params start = CalibrateClosedForm(ClosedFormMethod::kScalar, m, c.plan, c.site, {}).parameters;
  JointInput in;
  in.measurements = &m;
  in.plan = &c.plan;
  in.site = c.site;
  in.noise = ResolveNoise(c.config.noise, m);
  in.turntable_accuracy_deg = c.config.turntable_accuracy_deg;
  in.expected = c.config.expected;
  in.initial = start;
  in.initial_attitudes = InitialAttitudes(m, &c.plan, start, true);
  JointResult r;
  for (auto _ : state) {
    r = SolveJoint(in, JointOptions{});
    benchmark::DoNotOptimize(r.params.acc.bias[0]);
  }
  // The split of the last solve: the Ceres iterations touch only summaries,
  // so solve_ms is flat in the sample rate; preint_ms is the passes over the
  // turn samples.
  state.counters["reintegrations"] = r.relinearizations;
  state.counters["preint_ms"] = 1e3 * r.preintegration_s;
  state.counters["solve_ms"] = 1e3 * r.solve_s;
  state.counters["cov_ms"] = 1e3 * r.covariance_s;
}
BENCHMARK(BM_JointSolve)->Arg(100)->Arg(1000)->Unit(benchmark::kMillisecond);

void BM_Simulate(benchmark::State& state) {
  SimulatorOptions o;
  o.rate_hz = static_cast<double>(state.range(0));
  for (auto _ : state) {
    const SimulatedCampaign c = Simulate(o);
    benchmark::DoNotOptimize(c.runs[0].log.t.back());
  }
}
BENCHMARK(BM_Simulate)->Arg(100)->Unit(benchmark::kMillisecond);

// Reading imu.csv (plain or gzip) of one 1 kHz run (1.57 M samples, about
// 200 MB as text), written once to a temporary folder; bytes/s is of the
// text as parsed.
std::string LogFile(OutputKind kind, bool gzip) {
  static std::map<std::pair<int, bool>, std::string> files;
  auto key = std::make_pair(static_cast<int>(kind), gzip);
  auto it = files.find(key);
  if (it == files.end()) {
    ImuLog log = Campaign(1000.0).runs[0].log;
    if (kind == OutputKind::kRate) {
      for (size_t i = 1; i < log.size(); ++i) {
        const double dt = log.t[i] - log.t[i - 1];
        for (double& v : log.v[i]) v /= dt;
      }
    }
    log.kind = kind;
    const std::string path = (std::filesystem::temp_directory_path() /
                              ("simucal_bench_" + std::to_string(getpid()) + "_" +
                               OutputKindName(kind) + (gzip ? ".csv.gz" : ".csv"))).string();
    WriteImuCsv(log, path);
    it = files.emplace(key, path).first;
  }
  return it->second;
}

void BM_ReadImuCsv(benchmark::State& state) {
  const OutputKind kind = state.range(0) == 0 ? OutputKind::kIncrement : OutputKind::kRate;
  const bool gzip = state.range(1) != 0;
  const std::string path = LogFile(kind, gzip);
  const std::string plain = LogFile(kind, false);
  const auto text_bytes = std::filesystem::file_size(plain);
  for (auto _ : state) {
    const ImuLog log = ReadImuCsv(path, kind);
    benchmark::DoNotOptimize(log.t.back());
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(text_bytes));
  state.SetLabel(std::string(OutputKindName(kind)) + (gzip ? " .gz" : " plain"));
}
BENCHMARK(BM_ReadImuCsv)->Args({0, 0})->Args({1, 0})->Args({0, 1})->Unit(benchmark::kMillisecond);

// Automatic segmentation of one run against the plan.
void BM_FindSegments(benchmark::State& state) {
  const SimulatedCampaign& c = Campaign(static_cast<double>(state.range(0)));
  for (auto _ : state) {
    const Segments s = FindSegments(c.runs[0].log, &c.plan, SegmentationOptions{}, "bench");
    benchmark::DoNotOptimize(s.rows.size());
  }
}
BENCHMARK(BM_FindSegments)->Arg(100)->Arg(1000)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace simucal

BENCHMARK_MAIN();
