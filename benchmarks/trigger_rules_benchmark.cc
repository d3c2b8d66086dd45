// The cost of one trigger decision per rule (controller.trigger_rule, event_trigger.h) on an
// ROV-sized tracking form (na = 5, nd = 4, m = 1, q = 2; tests/riccati_test_problems.h).
//   build/benchmarks/trigger_rules_benchmark
#include <benchmark/benchmark.h>

#include <cmath>

#include "etsdre/synthesis/control/event_trigger.h"
#include "trigger_test_problem.h"

namespace etsdre {
namespace {

void BM_Decide(benchmark::State& state) {
  const TriggerRule rule = static_cast<TriggerRule>(state.range(0));
  testing::TriggerProblem p;
  if (!p.ok) {
    state.SkipWithError("no admissible solution");
    return;
  }
  TriggerInputs& in = p.in;
  TriggerRuleOptions o;
  o.rule = rule;
  o.floor = 1e-3;
  o.sampling_time = 0.2;
  TriggerRuleEvaluator ev(5, 4, 1, 2, o);
  int k = 0;
  for (auto _ : state) {
    in.t = 0.2 * k;
    p.uh(0) = p.uc(0) + 0.1 * std::sin(0.7 * k);
    benchmark::DoNotOptimize(ev.Decide(in, k == 0, k == 0));
    ++k;
  }
  state.SetLabel(ToString(rule));
}
BENCHMARK(BM_Decide)->DenseRange(0, 3);

}  // namespace
}  // namespace etsdre

BENCHMARK_MAIN();
