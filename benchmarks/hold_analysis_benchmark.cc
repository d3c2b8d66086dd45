// The pattern search of synthesis/control/hold_analysis.h on the paper's ROV loop at z* = -2.5
// (frozen SDRE gain at the trim, T = 0.2 s, k_max = L_max = period argument), and how the bound
// moves with L_max: counters bound_rate (the bound), rho (of its pattern), leaves, pruned.
//   build/benchmarks/hold_analysis_benchmark
#include <benchmark/benchmark.h>

#include <stdexcept>

#include "etsdre/synthesis/control/hold_analysis.h"
#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/synthesis/simulation/loop_hold_analysis.h"
#include "etsdre/version.h"

namespace etsdre {
namespace {

/// A, B of the augmented linearization and the frozen gain K at the ROV trim.
struct RovLoop {
  Eigen::MatrixXd A, B, K;
};

RovLoop MakeRovLoop() {
  const Scenario s = LoadScenario(std::string(ETSDRE_SOURCE_DIR) + "/scenarios/rov-paper.yaml");
  const BuiltLoop loop = BuildLoop(s);
  LoopHoldOptions o;
  o.law_at_equilibrium = false;
  o.bound.max_spacing = o.bound.max_period = 1;  // the search is what is timed below
  const LoopHoldAnalysis a = AnalyzeLoopHold(loop.spec, -2.5, o);
  if (!a.ok()) throw std::runtime_error("hold analysis of the ROV failed: " + a.message);
  return {a.A, a.B, a.gain.K};
}

void BM_RovHoldBound(benchmark::State& state) {
  static const RovLoop loop = MakeRovLoop();
  HoldBoundOptions o;
  o.max_spacing = o.max_period = static_cast<int>(state.range(0));
  HoldBoundResult r;
  for (auto _ : state) {
    r = FindHoldBound(loop.A, loop.B, loop.K, o);
    benchmark::DoNotOptimize(
        r.leaves);  // DoNotOptimize(r.best.rate) returned garbage here (GCC 12)
  }
  state.counters["bound_rate"] = r.best.rate;
  state.counters["rho"] = r.best.spectral_radius;
  state.counters["leaves"] = static_cast<double>(r.leaves);
  state.counters["pruned"] = static_cast<double>(r.pruned);
  state.counters["proven"] = r.proven;
}

BENCHMARK(BM_RovHoldBound)
    ->Arg(12)
    ->Arg(20)
    ->Arg(25)
    ->Arg(30)
    ->Arg(34)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

}  // namespace
}  // namespace etsdre

BENCHMARK_MAIN();
