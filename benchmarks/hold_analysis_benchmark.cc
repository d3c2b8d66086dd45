// The pattern search of synthesis/control/hold_analysis.h on the paper's ROV loop at z* = -2.5
// (frozen SDRE gain at the trim, T = 0.2 s, k_max = L_max = period argument), and how the bound
// moves with L_max: counters bound_rate (the bound), rho (of its pattern), leaves, pruned.
//   build/benchmarks/hold_analysis_benchmark
#include <benchmark/benchmark.h>

#include "etsdre/synthesis/control/hold_analysis.h"
#include "etsdre/synthesis/control/tracking_form.h"
#include "etsdre/synthesis/scenario/scenario.h"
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
  const double z_star = -2.5;
  const TrimResult trim = FindTrim(*loop.design, {2}, Eigen::VectorXd::Constant(1, z_star),
                                   Eigen::VectorXd::Zero(4), Eigen::VectorXd::Zero(1));
  TrackingForm form(*loop.design, loop.spec.reference, loop.spec.sdc_weights,
                    loop.spec.augment_input, loop.spec.alpha);
  const GainResult g =
      SdreGainAt(form, loop.spec.Qa, loop.spec.R, loop.spec.controller.gamma, trim.x, trim.u,
                 Eigen::VectorXd::Constant(1, z_star), loop.spec.controller.gamma_margin);
  RovLoop r;
  AugmentedLinearization(trim, &r.A, &r.B);
  r.K = g.K;
  return r;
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
