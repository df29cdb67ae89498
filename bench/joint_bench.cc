// Benchmarks of one run of the paper's plan (issue 4, issue 6): the data
// are simulated into memory first; what is timed is what a refit does with
// them. Run: build/simucal_bench (all), or e.g.
// taskset -c 0 build/simucal_bench --benchmark_filter=Joint
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <tuple>

#include <benchmark/benchmark.h>

#include "problems/joint_calibration.h"
#include "problems/joint_study.h"
#include "src/methods/closed_form.h"
#include "src/data/io/campaign_io.h"
#include "src/data/segmentation.h"
#include "src/sim/simulator.h"

namespace simucal {
namespace {

// One simulated campaign per sample rate, static length and run count,
// made once.
const SimulatedCampaign& Campaign(double rate_hz, double static_s = 60.0, int runs = 1) {
  static std::map<std::tuple<double, double, int>, SimulatedCampaign> cache;
  const auto key = std::make_tuple(rate_hz, static_s, runs);
  auto it = cache.find(key);
  if (it == cache.end()) {
    SimulatorOptions o;
    o.seed = 99;
    o.rate_hz = rate_hz;
    o.static_s = static_s;
    o.runs = runs;
    it = cache.emplace(key, Simulate(o)).first;
  }
  return it->second;
}

// The whole refit from samples in memory: one pass over the samples
// (measurements), the closed-form start, the joint solve and covariance.
void Refit(benchmark::State& state, const SimulatedCampaign& c) {
  const SimulatedRun& run = c.runs[0];
  for (auto _ : state) {
    const RunMeasurements m = ExtractMeasurements(run.log, run.segments, c.plan, "bench");
    const JointRun r = CalibrateJoint(m, &c.plan, c.config, c.site, JointOptions{});
    benchmark::DoNotOptimize(r.result.params.acc.bias[0]);
  }
  state.counters["samples"] = static_cast<double>(run.log.size());
}

void BM_JointRefit(benchmark::State& state) { Refit(state, Campaign(static_cast<double>(state.range(0)))); }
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

// Each closed-form method with its default 2 iterations, from the
// measurements (each iteration re-integrates the turn samples).
void BM_ClosedForm(benchmark::State& state, ClosedFormMethod method) {
  const SimulatedCampaign& c = Campaign(static_cast<double>(state.range(0)));
  const RunMeasurements m = ExtractMeasurements(c.runs[0].log, c.runs[0].segments, c.plan, "bench");
  for (auto _ : state) {
    const ClosedFormResult r = CalibrateClosedForm(method, m, c.plan, c.site, ClosedFormOptions{});
    benchmark::DoNotOptimize(r.parameters.acc.bias[0]);
  }
}
BENCHMARK_CAPTURE(BM_ClosedForm, sequential, ClosedFormMethod::kSequential)
    ->Arg(100)->Arg(1000)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ClosedForm, scalar, ClosedFormMethod::kScalar)
    ->Arg(100)->Arg(1000)->Unit(benchmark::kMillisecond);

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
  state.counters["reintegrations"] = r.solver.relinearizations;
  state.counters["preint_ms"] = 1e3 * r.preintegration_s;
  state.counters["solve_ms"] = 1e3 * r.solve_s;
  state.counters["cov_ms"] = 1e3 * r.covariance_s;
}
BENCHMARK(BM_JointSolve)->Arg(100)->Arg(1000)->Arg(2000)->Unit(benchmark::kMillisecond);

// The covariance and rank analysis of one run (one BDCSVD of the
// column-scaled whitened Jacobian, parameters and attitudes), timed inside
// the solve: manual time is its covariance_s.
void BM_Covariance(benchmark::State& state) {
  const SimulatedCampaign& c = Campaign(100.0);
  const RunMeasurements m = ExtractMeasurements(c.runs[0].log, c.runs[0].segments, c.plan, "bench");
  for (auto _ : state) {
    const JointRun r = CalibrateJoint(m, &c.plan, c.config, c.site, JointOptions{});
    state.SetIterationTime(r.result.covariance_s);
  }
}
BENCHMARK(BM_Covariance)->UseManualTime()->Unit(benchmark::kMillisecond);

// How the refit grows with the log length: statics of 30 to 480 s at
// 100 Hz (the pass over the samples grows, the solve does not).
void BM_JointRefitLength(benchmark::State& state) {
  Refit(state, Campaign(100.0, static_cast<double>(state.range(0))));
}
BENCHMARK(BM_JointRefitLength)->Arg(30)->Arg(60)->Arg(120)->Arg(240)->Arg(480)->Unit(benchmark::kMillisecond);

// The pooled refit of N runs (shared scale factors and angles): one problem
// of 15 shared and 6 N own calibration parameters and 21 N attitudes,
// covariance included.
void BM_PooledRefit(benchmark::State& state) {
  const int runs = static_cast<int>(state.range(0));
  const SimulatedCampaign& c = Campaign(100.0, 60.0, runs);
  std::vector<RunMeasurements> m;
  for (const SimulatedRun& run : c.runs) m.push_back(ExtractMeasurements(run.log, run.segments, c.plan, "bench"));
  std::vector<const RunMeasurements*> ptrs;
  for (const RunMeasurements& x : m) ptrs.push_back(&x);
  std::vector<JointResult> r;
  for (auto _ : state) {
    r = CalibratePooled(ptrs, &c.plan, c.config, c.site, JointOptions{});
    benchmark::DoNotOptimize(r[0].params.acc.bias[0]);
  }
  state.counters["solve_ms"] = 1e3 * r[0].solve_s;
  state.counters["cov_ms"] = 1e3 * r[0].covariance_s;
}
BENCHMARK(BM_PooledRefit)->Arg(1)->Arg(3)->Arg(7)->Unit(benchmark::kMillisecond);

// The Monte Carlo study of `simucal consistency`: per trial, simulate one
// run (100 Hz, 60 s statics), the closed-form methods (4 iterations each)
// and the joint solve with covariance; trials on 1 or 2 threads. Wall time;
// trial_ms is per trial, s_per_1000 the study of 1000 trials.
void BM_MonteCarlo(benchmark::State& state) {
  JointStudyOptions o;
  o.trials = static_cast<int>(state.range(0));
  o.threads = static_cast<int>(state.range(1));
  o.seed = 5;
  double wall_s = 0.0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    const std::vector<JointTrial> t = RunJointStudy(o, [](int, int) {});
    benchmark::DoNotOptimize(t.back().nees);
    wall_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  const double per_trial_s = wall_s / static_cast<double>(state.iterations() * o.trials);
  state.counters["trial_ms"] = 1e3 * per_trial_s;
  state.counters["s_per_1000"] = 1000.0 * per_trial_s;
}
BENCHMARK(BM_MonteCarlo)->Args({20, 1})->Args({20, 2})->Iterations(1)->UseRealTime()->Unit(benchmark::kSecond);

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
// The files are removed at exit.
struct TempFiles : std::map<std::pair<int, bool>, std::string> {
  ~TempFiles() {
    for (const auto& [key, path] : *this) std::filesystem::remove(path);
  }
};

std::string LogFile(OutputKind kind, bool gzip) {
  static TempFiles files;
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

// The same 1 kHz run read back from the binary cache (--cache_dir), after
// one parse that writes it; bytes/s is of the text it replaces.
void BM_ReadImuCache(benchmark::State& state) {
  const std::string path = LogFile(OutputKind::kIncrement, false);
  const std::string dir = path + ".cache";
  std::string warning;
  ReadImuCsvCached(path, OutputKind::kIncrement, dir, &warning);
  for (auto _ : state) {
    const ImuLog log = ReadImuCsvCached(path, OutputKind::kIncrement, dir, &warning);
    benchmark::DoNotOptimize(log.t.back());
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) *
                          static_cast<int64_t>(std::filesystem::file_size(path)));
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_ReadImuCache)->Unit(benchmark::kMillisecond);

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
