// Integration accuracy and cost of the closed-loop simulation against the integrator tolerance,
// on the paper's scenario: the largest relative deviation of any state over all output rows from
// a reference run at rtol = 1e-13 (counter max_rel_err), the relative error of J, and the
// right-hand-side evaluations. The table in docs/simulation.md comes from
//   build/benchmarks/integration_accuracy_benchmark
#include <benchmark/benchmark.h>

#include <cmath>

#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/version.h"

namespace etsdre {
namespace {

RunResult Run(const std::string& trigger, const std::string& rtol, const std::string& atol) {
  const Scenario s = LoadScenario(
      std::string(ETSDRE_SOURCE_DIR) + "/scenarios/rov-paper.yaml",
      {"controller.trigger=" + trigger, "simulation.rtol=" + rtol, "simulation.atol=" + atol});
  BuiltLoop b = BuildLoop(s);
  return RunClosedLoop(b.spec);
}

void Accuracy(benchmark::State& state, const std::string& trigger, const std::string& rtol,
              const std::string& atol) {
  const RunResult ref = Run(trigger, "1e-13", "1e-15");
  RunResult r;
  for (auto _ : state) r = Run(trigger, rtol, atol);
  double worst = 0;
  for (size_t k = 0; k < r.rows.size() && k < ref.rows.size(); ++k)
    for (size_t c = 1; c <= 5; ++c)
      worst =
          std::max(worst, std::abs(r.rows[k][c] - ref.rows[k][c]) / (1 + std::abs(ref.rows[k][c])));
  state.counters["max_rel_err"] = worst;
  state.counters["J_rel_err"] = std::abs(r.cost - ref.cost) / ref.cost;
  state.counters["rhs_evals"] = static_cast<double>(r.rhs_evaluations);
  state.counters["same_tx"] = r.transmissions == ref.transmissions ? 1 : 0;
}

#define ACCURACY(name, trig, rt, at)                            \
  void name(benchmark::State& s) { Accuracy(s, trig, rt, at); } \
  BENCHMARK(name)->Unit(benchmark::kMillisecond)->Iterations(3)
ACCURACY(BM_Periodic_rtol1e8, "periodic", "1e-8", "1e-10");
ACCURACY(BM_Periodic_rtol1e9, "periodic", "1e-9", "1e-11");
ACCURACY(BM_Periodic_rtol1e10, "periodic", "1e-10", "1e-12");
ACCURACY(BM_Event_rtol1e8, "event", "1e-8", "1e-10");
ACCURACY(BM_Event_rtol1e9, "event", "1e-9", "1e-11");
ACCURACY(BM_Event_rtol1e10, "event", "1e-10", "1e-12");

}  // namespace
}  // namespace etsdre

BENCHMARK_MAIN();
