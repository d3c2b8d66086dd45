#include "etsdre/verify/montecarlo/monte_carlo.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <stdexcept>

#include "etsdre/synthesis/common/parallel.h"
#include "etsdre/synthesis/common/random.h"

namespace etsdre {

bool MonteCarloOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (runs < 1) return fail("runs: expected a positive integer");
  if (!(spread >= 0 && spread < 1)) return fail("spread: expected a number in [0, 1)");
  if (!(output_dt >= 0)) return fail("output_dt: expected a number >= 0");
  return true;
}

std::vector<MonteCarloRun> RunMonteCarlo(const BuiltLoop& base, const MonteCarloOptions& o,
                                         const std::function<void(int, int)>& progress) {
  std::string err;
  if (!o.IsValid(&err)) throw std::invalid_argument("montecarlo: " + err);
  std::vector<MonteCarloRun> runs(o.runs);
  const Model& nominal = *base.plant;  // draws are around the scenario's plant parameters
  const std::vector<std::string> fixed = nominal.fixed_parameters();
  ParallelFor(
      o.runs, o.threads,
      [&](int i) {
        MonteCarloRun& run = runs[i];
        run.index = i;
        run.seed = SplitMix64(o.seed + static_cast<std::uint64_t>(i));
        run.parameters =
            DrawParameters(nominal.parameters(), fixed, o.spread, run.seed, o.common_factor_groups);
        std::shared_ptr<const Model> plant(nominal.WithParameters(run.parameters));
        LoopSpec spec = base.spec;
        spec.plant = plant.get();
        spec.design = base.design.get();
        spec.simulation.record_trajectory = o.output_dt > 0;
        if (o.output_dt > 0) spec.simulation.output_dt = o.output_dt;
        run.result = RunClosedLoop(spec);
      },
      progress);
  return runs;
}

MonteCarloSummary Summarize(const std::vector<MonteCarloRun>& runs) {
  MonteCarloSummary s;
  s.runs = static_cast<int>(runs.size());
  for (const MonteCarloRun& r : runs) {
    s.seconds += r.result.seconds;
    if (!r.result.infeasible.empty()) ++s.with_infeasible;
    if (r.result.status != RunStatus::kOk) continue;
    ++s.ok;
    if (r.result.tracked_at_end) ++s.tracked;
    s.mean_mse += r.result.mse;
    s.mean_reduction_percent += r.result.reduction_percent;
    s.mean_cost += r.result.cost;
  }
  if (s.ok > 0) {
    s.mean_mse /= s.ok;
    s.mean_reduction_percent /= s.ok;
    s.mean_cost /= s.ok;
  }
  return s;
}

}  // namespace etsdre
