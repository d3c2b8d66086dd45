// One closed-loop run of the paper's ROV scenario (225 samples, T = 0.2 s, t_f = 45 s):
// event-triggered (sigma = 0.35) and periodic, with and without trajectory rows; and the
// offset-free event-triggered run (scenarios/rov-offset-free.yaml) with each actuator hold
// (controller.hold: zoh, generator, packet), without rows; the zoh and packet runs also with
// controller.packet_plan: stops (stops_plan.h) beside the default plan, for the ratio in one run;
// the offset-free zoh run and scenarios/rov-robust-packet.yaml with controller.input_gain_estimate:
// scalar beside the default.
// Targets: at most 5 ms per paper run (issue 3), 3 ms per offset-free event run (issue 12) on
// the 2-core CI machine.
//   build/benchmarks/closed_loop_benchmark --benchmark_repetitions=5
//   --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/version.h"

namespace etsdre {
namespace {

BuiltLoop Load(const char* file, const std::vector<std::string>& sets) {
  const Scenario s = LoadScenario(std::string(ETSDRE_SOURCE_DIR) + "/scenarios/" + file, sets);
  return BuildLoop(s);
}

void Run(benchmark::State& state, const std::vector<std::string>& sets,
         const char* file = "rov-paper.yaml", bool reference_estimator = false) {
  BuiltLoop b = Load(file, sets);
  b.spec.controller.disturbance_estimator.reference_computation = reference_estimator;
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
void OffsetFree(benchmark::State& s, const char* hold, bool reference = false,
                const char* plan = "sdre") {
  Run(s,
      {std::string("controller.hold=") + hold, "simulation.output_dt=0",
       std::string("controller.packet_plan=") + plan},
      "rov-offset-free.yaml", reference);
}
void BM_OffsetFreeEventZoh(benchmark::State& s) { OffsetFree(s, "zoh"); }
void BM_OffsetFreeEventGenerator(benchmark::State& s) { OffsetFree(s, "generator"); }
void BM_OffsetFreeEventPacket(benchmark::State& s) { OffsetFree(s, "packet"); }
// The same with the estimator's reference computation (5th-order pair, Van Loan exponential at
// every sample; disturbance_estimator.h), for the ratio in one run.
void BM_OffsetFreeEventZohReference(benchmark::State& s) { OffsetFree(s, "zoh", true); }
void BM_OffsetFreeEventGeneratorReference(benchmark::State& s) { OffsetFree(s, "generator", true); }
void BM_OffsetFreeEventPacketReference(benchmark::State& s) { OffsetFree(s, "packet", true); }
void BM_OffsetFreeEventZohStopsPlan(benchmark::State& s) { OffsetFree(s, "zoh", false, "stops"); }
void BM_OffsetFreeEventPacketStopsPlan(benchmark::State& s) {
  OffsetFree(s, "packet", false, "stops");
}
// The robust packet design (scenarios/rov-robust-packet.yaml) without and with the estimate of
// the input effectiveness (controller.input_gain_estimate: scalar), for the ratio in one run.
void Robust(benchmark::State& s, const char* gain) {
  Run(s, {"simulation.output_dt=0", std::string("controller.input_gain_estimate=") + gain},
      "rov-robust-packet.yaml");
}
void BM_OffsetFreeEventZohInputGain(benchmark::State& s) {
  Run(s, {"controller.hold=zoh", "simulation.output_dt=0", "controller.input_gain_estimate=scalar"},
      "rov-offset-free.yaml");
}
void BM_RobustPacket(benchmark::State& s) { Robust(s, "none"); }
void BM_RobustPacketInputGain(benchmark::State& s) { Robust(s, "scalar"); }
BENCHMARK(BM_PaperEventRows)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PaperEventNoRows)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PaperPeriodicRows)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PaperPeriodicNoRows)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OffsetFreeEventZoh)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OffsetFreeEventGenerator)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OffsetFreeEventPacket)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OffsetFreeEventZohReference)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OffsetFreeEventGeneratorReference)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OffsetFreeEventPacketReference)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OffsetFreeEventZohStopsPlan)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OffsetFreeEventPacketStopsPlan)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OffsetFreeEventZohInputGain)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RobustPacket)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RobustPacketInputGain)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace etsdre

BENCHMARK_MAIN();
