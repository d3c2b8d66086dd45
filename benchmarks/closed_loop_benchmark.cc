// One closed-loop run of the paper's ROV scenario (225 samples, T = 0.2 s, t_f = 45 s):
// event-triggered (sigma = 0.35) and periodic, with and without trajectory rows.
// Target (issue 3): at most 5 ms per run on the 2-core CI machine.
//   build/benchmarks/closed_loop_benchmark --benchmark_repetitions=5
//   --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/version.h"

namespace etsdre {
namespace {

BuiltLoop Paper(const std::vector<std::string>& sets) {
  const Scenario s =
      LoadScenario(std::string(ETSDRE_SOURCE_DIR) + "/scenarios/rov-paper.yaml", sets);
  return BuildLoop(s);
}

void Run(benchmark::State& state, const std::vector<std::string>& sets) {
  BuiltLoop b = Paper(sets);
  long evals = 0, tx = 0;
  for (auto _ : state) {
    const RunResult r = RunClosedLoop(b.spec);
    benchmark::DoNotOptimize(r.cost);
    evals = r.rhs_evaluations;
    tx = r.transmissions;
  }
  state.counters["rhs_evals"] = static_cast<double>(evals);
  state.counters["transmissions"] = static_cast<double>(tx);
}

void BM_PaperEventRows(benchmark::State& s) { Run(s, {}); }
void BM_PaperEventNoRows(benchmark::State& s) { Run(s, {"simulation.output_dt=0"}); }
void BM_PaperPeriodicRows(benchmark::State& s) { Run(s, {"controller.trigger=periodic"}); }
void BM_PaperPeriodicNoRows(benchmark::State& s) {
  Run(s, {"controller.trigger=periodic", "simulation.output_dt=0"});
}
BENCHMARK(BM_PaperEventRows)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PaperEventNoRows)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PaperPeriodicRows)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PaperPeriodicNoRows)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace etsdre

BENCHMARK_MAIN();
