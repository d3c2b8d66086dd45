// Expression models (scenarios/*-expr.yaml, formulas evaluated by tapes) against the compiled
// built-ins they transcribe, side by side in one run:
//   * ClosedLoop: one closed-loop run; the counter per_sample is the time per sample (the
//     SDRE solve, the trigger and the integration between samples, all model calls included);
//   * ModelCalls: the model work of one sample outside the loop, Drift + InputMatrix +
//     DisturbanceMatrix + DriftJacobian + Sdc of the scenario's factorization, at a fixed state.
// Target (issue 14): expression per-sample time within 2x of the compiled model's.
//   build/benchmarks/expression_model_benchmark --benchmark_repetitions=5
//   --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/version.h"

namespace etsdre {
namespace {

Scenario Load(const char* file) {
  return LoadScenario(std::string(ETSDRE_SOURCE_DIR) + "/scenarios/" + file, {});
}

void ClosedLoop(benchmark::State& state, const char* file) {
  const Scenario s = Load(file);
  BuiltLoop b = BuildLoop(s);
  long samples = 0;
  for (auto _ : state) {
    const RunResult r = RunClosedLoop(b.spec);
    benchmark::DoNotOptimize(r.cost);
    samples = r.samples;
  }
  state.counters["per_sample"] = benchmark::Counter(
      static_cast<double>(samples),
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void ModelCalls(benchmark::State& state, const char* file) {
  const Scenario s = Load(file);
  const Model& m = *s.design;
  const int n = m.num_states(), k = m.FactorizationIndex(s.spec.model.factorization[0].first);
  Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(n, -0.3, 0.4), f(n);
  Eigen::MatrixXd b1(n, m.num_inputs()), b2(n, m.num_disturbances()), J(n, n), F(n, n);
  for (auto _ : state) {
    m.Drift(x, f);
    m.InputMatrix(x, b1);
    m.DisturbanceMatrix(x, b2);
    m.DriftJacobian(x, J);
    m.Sdc(k, x, F);
    benchmark::DoNotOptimize(f.data());
    benchmark::DoNotOptimize(F.data());
    benchmark::ClobberMemory();
  }
}

void BM_ClosedLoopRovCompiled(benchmark::State& s) { ClosedLoop(s, "rov-paper.yaml"); }
void BM_ClosedLoopRovExpression(benchmark::State& s) { ClosedLoop(s, "rov-expr.yaml"); }
void BM_ClosedLoopPendulumCompiled(benchmark::State& s) { ClosedLoop(s, "pendulum.yaml"); }
void BM_ClosedLoopPendulumExpression(benchmark::State& s) { ClosedLoop(s, "pendulum-expr.yaml"); }
void BM_ModelCallsRovCompiled(benchmark::State& s) { ModelCalls(s, "rov-paper.yaml"); }
void BM_ModelCallsRovExpression(benchmark::State& s) { ModelCalls(s, "rov-expr.yaml"); }
void BM_ModelCallsPendulumCompiled(benchmark::State& s) { ModelCalls(s, "pendulum.yaml"); }
void BM_ModelCallsPendulumExpression(benchmark::State& s) { ModelCalls(s, "pendulum-expr.yaml"); }
BENCHMARK(BM_ClosedLoopRovCompiled)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ClosedLoopRovExpression)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ClosedLoopPendulumCompiled)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ClosedLoopPendulumExpression)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ModelCallsRovCompiled);
BENCHMARK(BM_ModelCallsRovExpression);
BENCHMARK(BM_ModelCallsPendulumCompiled);
BENCHMARK(BM_ModelCallsPendulumExpression);

}  // namespace
}  // namespace etsdre

BENCHMARK_MAIN();
