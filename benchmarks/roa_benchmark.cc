// Region-of-attraction timings (docs/roa.md):
//   * c* of 2-state systems (Ipopt multi-start + NLopt radial check), target < 1 s;
//   * validation of the ROV event-triggered loop with 10^4 initial states sampled uniformly in
//     {V <= c}, all cores, target < 2 min on a 2-core machine;
//   * the fitted V's Levenberg-Marquardt (reversed Van der Pol mu = 3, degree 4, 196 parameters,
//     10 iterations): Ceres's dense normal equations against parallel_normal_cholesky on 1 and 2
//     threads (the fit that dominates vanderpol-reversed-mu3-fitted-dense).
// Run: build-roa/benchmarks/roa_benchmark [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <cstdio>
#include <filesystem>

#include "etsdre/models/registry.h"
#include "etsdre/verify/roa/level_set.h"
#include "etsdre/verify/roa/lyapunov_fit.h"
#include "etsdre/verify/roa/roa_analysis.h"
#include "etsdre/verify/roa/roa_validation.h"

namespace etsdre {
namespace {

// The source tree (benchmarks run from the build tree).
std::string Source(const std::string& rel) {
  return (std::filesystem::path(__FILE__).parent_path().parent_path() / rel).string();
}

void BM_LevelSetReversedVanDerPol(benchmark::State& state) {
  auto model = CreateModel("vanderpol_reversed");
  ModelVectorField field(*model);
  auto V = LyapunovEquationCandidate(field);
  LevelSetOptions o;
  o.domain_lower = {-4, -4};
  o.domain_upper = {4, 4};
  o.nlopt_check = state.range(0) != 0;
  double c = 0;
  for (auto _ : state) c = FindLevelSet(field, *V, o).c_star;
  state.counters["c_star"] = c;
}
BENCHMARK(BM_LevelSetReversedVanDerPol)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_LevelSetCubic(benchmark::State& state) {
  auto model = CreateModel("cubic_1d");
  ModelVectorField field(*model);
  auto V = PolynomialLyapunov::Quadratic(Eigen::MatrixXd::Identity(1, 1));
  double c = 0;
  for (auto _ : state) c = FindLevelSet(field, *V, {}).c_star;
  state.counters["c_star"] = c;
}
BENCHMARK(BM_LevelSetCubic)->Unit(benchmark::kMillisecond);

void BM_LevelSetRovLoop(benchmark::State& state) {
  const Scenario s =
      LoadScenario(Source("scenarios/rov-roa.yaml"), {"roa.validation.enabled=false"});
  RoaProblem p = BuildRoaProblem(s);
  double c = 0;
  for (auto _ : state) c = FindLevelSet(*p.field, *p.V, p.spec.level_set).c_star;
  state.counters["c_star"] = c;
}
BENCHMARK(BM_LevelSetRovLoop)->Unit(benchmark::kMillisecond)->Iterations(1);

// Arg: 0 Ceres DENSE_NORMAL_CHOLESKY (1 thread), 1 and 2: parallel_normal_cholesky on 1 and 2
// threads; training data from 3000 states uniform in {V0 <= 6 c0*}, 10 iterations from V0.
void BM_FitNormalEquations(benchmark::State& state) {
  const ParameterSet mu3{{"mu", 3.0}};
  auto model = CreateModel("vanderpol_reversed", &mu3);
  ModelVectorField field(*model);
  auto V0 = LyapunovEquationCandidate(field);
  LevelSetOptions lo;
  lo.domain_lower = {-4, -8};
  lo.domain_upper = {4, 8};
  const double c0 = FindLevelSet(field, *V0, lo).c_star;
  FitDataOptions fd;
  fd.threads = 2;
  const FitData data = SimulateFitData(field, SampleSublevelSet(*V0, 6 * c0, 3000, 1), fd);
  LyapunovFitOptions o;
  o.degree = 4;
  o.max_iterations = 10;
  o.linear_solver = state.range(0) == 0 ? "dense_normal_cholesky" : "parallel_normal_cholesky";
  o.threads = state.range(0) == 2 ? 2 : 1;
  LyapunovFitResult fit;
  for (auto _ : state) fit = FitLyapunov(field, data, *V0->quadratic_form(), o);
  state.counters["residuals"] = fit.residuals;
  state.counters["final_cost"] = fit.final_cost;
}
BENCHMARK(BM_FitNormalEquations)
    ->Arg(0)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();

// 10^4 runs of the sampled-data event-triggered ROV loop from states uniform in {V <= c}.
void BM_RovValidation(benchmark::State& state) {
  const Scenario s =
      LoadScenario(Source("scenarios/rov-roa.yaml"), {"roa.validation.enabled=false"});
  RoaProblem p = BuildRoaProblem(s);
  const double c = static_cast<double>(state.range(1));
  RoaValidationOptions o = p.spec.validation;
  o.threads = 0;
  LevelTrial t;
  for (auto _ : state) t = TestLevel(*p.oracle, *p.V, c, static_cast<int>(state.range(0)), 7, o);
  state.counters["runs"] = t.samples;
  state.counters["failures"] = t.failures;
  state.counters["c"] = c;
  state.counters["ms_per_run"] = 1e3 * t.seconds / t.samples;
}
BENCHMARK(BM_RovValidation)
    ->Args({10000, 5})
    ->Args({10000, 15})
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();

}  // namespace
}  // namespace etsdre

BENCHMARK_MAIN();
