// The tuner on the paper's ROV scenario (scenarios/rov-tune.yaml): one design evaluation, the
// full 15-point front with the NLopt path (the default) and with the Ipopt path, and the smooth
// periodic subproblem (J over Q and gamma / gamma*) with NLopt BOBYQA against Ipopt.
//   build-tune/benchmarks/tune_benchmark --benchmark_filter=Front
// Counters: front size, best reduction at <= 1.1 x the periodic baseline's J, simulations.
#include <benchmark/benchmark.h>

#include <filesystem>

#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/synthesis/tuning/ipopt_search.h"
#include "etsdre/synthesis/tuning/nlopt_search.h"
#include "etsdre/synthesis/tuning/objectives.h"
#include "etsdre/synthesis/tuning/tuner.h"

namespace etsdre {
namespace {

std::string RovTune() {
  return (std::filesystem::path(__FILE__).parent_path().parent_path() / "scenarios" /
          "rov-tune.yaml")
      .string();
}

void ReportFront(benchmark::State& state, const TuneResult& r) {
  const double base = r.references[0].eval.objective;
  double best = 0;
  for (const TunePoint& p : r.front)
    if (p.eval.objective <= 1.1 * base) best = std::max(best, 100 * (1 - p.eval.rate));
  state.counters["front"] = static_cast<double>(r.front.size());
  state.counters["best_reduction_pct_at_1.1J"] = best;
  state.counters["simulations"] = static_cast<double>(r.evaluations);
  state.counters["seconds"] = r.seconds;
  const TunePoint& s35 = r.references.back();
  int dominating = 0;
  for (const TunePoint& p : r.front)
    dominating += p.eval.rate <= s35.eval.rate && p.eval.objective <= s35.eval.objective &&
                  (p.eval.rate < s35.eval.rate || p.eval.objective < s35.eval.objective);
  state.counters["dominating_sigma_0.35"] = dominating;
}

void BM_EvaluateRovDesign(benchmark::State& state) {
  const Scenario s = LoadScenario(RovTune());
  const BuiltLoop b = BuildLoop(s);
  const Evaluator ev(TuneSpec{}, b);
  const Design d = DesignFromLoop(b, true);
  for (auto _ : state) benchmark::DoNotOptimize(ev.Evaluate(d).cost);
}
BENCHMARK(BM_EvaluateRovDesign)->Unit(benchmark::kMillisecond);

void BM_RovFront(benchmark::State& state, const char* method) {
  const Scenario s = LoadScenario(RovTune(), {std::string("tune.search.method=") + method});
  const TuneSpec spec = ParseTuneSpec(s.resolved["tune"], s.source);
  TuneResult r;
  for (auto _ : state) r = Tune(s, spec);
  ReportFront(state, r);
}
BENCHMARK_CAPTURE(BM_RovFront, nlopt, "nlopt")
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_RovFront, ipopt, "ipopt")
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();

// The periodic controller's cost over (Q, gamma / gamma*): smooth, so Ipopt with difference
// gradients applies directly. Same start, same evaluation budget for both.
void BM_PeriodicSubproblem(benchmark::State& state, const char* method) {
  const Scenario s = LoadScenario(RovTune(), {"controller.trigger=periodic"});
  TuneSpec spec = ParseTuneSpec(s.resolved["tune"], s.source);
  spec.sigma = TuneRange{};
  spec.sigma.value = 1;
  spec.free_factorization = false;
  const BuiltLoop b = BuildLoop(s);
  const Evaluator ev(spec, b);
  const DesignSpace space(spec, s, b);
  const std::vector<double> z0 = space.Encode(space.base());
  double best = 1e300;
  long evals = 0;
  for (auto _ : state) {
    best = 1e300;
    evals = 0;
    auto eval = [&](const std::vector<double>& z) {
      const Evaluation e = ev.Evaluate(space.Decode(z));
      ++evals;
      if (e.feasible()) best = std::min(best, e.cost);
      return e;
    };
    if (std::string(method) == "nlopt") {
      LocalPolishOptions o;
      o.method = "bobyqa";
      o.max_evaluations = 80;
      o.step = 0.1;
      NloptPolish(eval, z0, o);
    } else {
      SmoothProblem p;
      p.dimension = space.dimension();
      p.constraints = 0;
      p.batch = [&](const std::vector<std::vector<double>>& zs) {
        std::vector<std::vector<double>> v;
        for (const auto& z : zs) v.push_back({eval(z).cost / 80.0});
        return v;
      };
      IpoptSearchOptions o;
      o.max_iterations = 80 / (space.dimension() + 1);
      o.fd_step = 1e-3;
      IpoptMinimize(p, z0, o);
    }
  }
  state.counters["best_J"] = best;
  state.counters["simulations"] = static_cast<double>(evals);
}
BENCHMARK_CAPTURE(BM_PeriodicSubproblem, nlopt_bobyqa, "nlopt")
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_PeriodicSubproblem, ipopt, "ipopt")
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();

}  // namespace
}  // namespace etsdre

BENCHMARK_MAIN();
