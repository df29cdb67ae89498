// Benchmarks of campaign design (issue 18): `plan evaluate` and `plan
// require` on the nav unit (datasets/units/nav.yaml) and the paper's plan,
// on one thread, and the parts of the evaluation. Run:
// taskset -c 0 build/simucal_bench --benchmark_filter=Plan
#include <benchmark/benchmark.h>

#include "problems/plan_evaluate.h"
#include "problems/plan_require.h"
#include "src/data/unit_spec.h"

namespace simucal {
namespace {

const UnitSpec& NavUnit() {
  static const UnitSpec unit = ReadUnitYaml(SIMUCAL_SOURCE_DIR "/datasets/units/nav.yaml");
  return unit;
}

// What `plan evaluate --unit datasets/units/nav.yaml --threads 1` computes.
void BM_PlanEvaluate(benchmark::State& state) {
  EvaluateOptions o;
  o.threads = 1;
  for (auto _ : state) {
    const PlanEvaluation ev = EvaluatePlan(BenchSettings{}, NavUnit(), o);
    benchmark::DoNotOptimize(ev.methods.back().params[0].sigma);
  }
}
BENCHMARK(BM_PlanEvaluate)->Unit(benchmark::kMillisecond)->Iterations(1)->MeasureProcessCPUTime();

// Its parts: 0 the joint CRB with the instability sandwich and g, 1 the
// closed-form roughness part (both methods), 2 and 3 the noise model of the
// sequential and the scalar method; 4 and 5 the roughness part of the
// sequential method alone (analytic relations only) and of the scalar
// method alone (its relations where first order, the rest simulated).
void BM_PlanEvaluatePart(benchmark::State& state) {
  EvaluateOptions o;
  o.threads = 1;
  const BenchSettings bench;
  for (auto _ : state) {
    switch (state.range(0)) {
      case 0:
        benchmark::DoNotOptimize(PredictJoint(bench, NavUnit(), o).params[0].sigma);
        break;
      case 1:
      case 4:
      case 5: {
        if (state.range(0) == 4) o.closed_form = {ClosedFormMethod::kSequential};
        if (state.range(0) == 5) o.closed_form = {ClosedFormMethod::kScalar};
        benchmark::DoNotOptimize(ClosedFormRoughness(bench, NavUnit(), {bench.roughness_deg}, o)[0].rms[1][0][0]);
        break;
      }
      default: {
        const ClosedFormMethod m = state.range(0) == 2 ? ClosedFormMethod::kSequential : ClosedFormMethod::kScalar;
        benchmark::DoNotOptimize(BuildClosedFormModel(m, bench, NavUnit(), o).jacobian[0](0, 0));
      }
    }
  }
}
BENCHMARK(BM_PlanEvaluatePart)->DenseRange(0, 5)->Unit(benchmark::kMillisecond)->Iterations(1)->MeasureProcessCPUTime();

// One method's prediction from its parts at another static length (what
// plan require does at every step of its search): the noise and the bias
// instability's covariance over that timeline.
void BM_PlanCombine(benchmark::State& state) {
  EvaluateOptions o;
  o.threads = 1;
  o.cf_trials = 2;
  BenchSettings bench;
  const ClosedFormParts parts = BuildClosedFormParts(bench, NavUnit(), o);
  for (auto _ : state) {
    bench.static_s = 300.0;
    benchmark::DoNotOptimize(CombineClosedForm(parts.models[0], parts.roughness, 2, bench, NavUnit()).params[0].sigma);
  }
}
BENCHMARK(BM_PlanCombine)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

// What `plan require --unit datasets/units/nav.yaml --target
// datasets/targets/nav.yaml --threads 1` computes (three methods).
void BM_PlanRequire(benchmark::State& state) {
  const TargetSpec target = ReadTargetYaml(SIMUCAL_SOURCE_DIR "/datasets/targets/nav.yaml");
  RequireOptions o;
  o.evaluate.threads = 1;
  for (auto _ : state) {
    const std::vector<MethodRequirement> r = RequireBench(BenchSettings{}.plan, NavUnit(), target, 20.0, o);
    benchmark::DoNotOptimize(r.back().static_s);
  }
}
BENCHMARK(BM_PlanRequire)->Unit(benchmark::kMillisecond)->Iterations(1)->MeasureProcessCPUTime();

}  // namespace
}  // namespace simucal
