// etsdre/verify/montecarlo/monte_carlo.h — robustness of a design against parameter uncertainty
// (the paper's Fig. 6): the controller keeps the nominal (design) parameters while each run's
// plant draws, around the scenario's plant parameters, every uncertain parameter p independently
// and uniformly in
// [(1 - spread) p, (1 + spread) p] (zeros stay zero; the model's fixed_parameters(), e.g. the
// ROV's forward speed v, stay nominal). Run i uses the seed SplitMix64(seed + i), so results do
// not depend on the thread count or scheduling.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "etsdre/models/parameter_set.h"
#include "etsdre/synthesis/common/random.h"
#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/synthesis/simulation/simulation.h"

namespace etsdre {

struct MonteCarloOptions {
  int runs = 100;
  double spread = 0.5;     ///< relative half-width of the uniform draw
  std::uint64_t seed = 1;  ///< base seed
  int threads = 0;         ///< 0: all cores
  /// Groups of parameters drawn with one common factor (e.g. {W, B0}: weight and buoyancy
  /// of the same hull err together, so the net buoyancy keeps its sign). Empty: all
  /// independent, the paper's reading.
  std::vector<std::vector<std::string>> common_factor_groups;
  /// Spacing of the trajectory rows kept per run (0: none kept).
  double output_dt = 0.1;
  bool IsValid(std::string* error) const;
};

struct MonteCarloRun {
  int index = 0;
  std::uint64_t seed = 0;
  ParameterSet parameters;  ///< the plant's draw
  RunResult result;
};

struct MonteCarloSummary {
  int runs = 0;
  int ok = 0;               ///< runs that ended with status ok
  int tracked = 0;          ///< ok and |x - x_d| < band over the last window
  int with_infeasible = 0;  ///< runs that met at least one infeasible SDRE sample
  double mean_mse = 0;      ///< over ok runs
  double mean_reduction_percent = 0;
  double mean_cost = 0;
  double seconds = 0;
};

/// Runs the Monte Carlo on the scenario's loop (`base` from BuildLoop). `progress(done, total)`
/// is called from the calling thread.
std::vector<MonteCarloRun> RunMonteCarlo(const BuiltLoop& base, const MonteCarloOptions& o,
                                         const std::function<void(int, int)>& progress = {});

MonteCarloSummary Summarize(const std::vector<MonteCarloRun>& runs);

}  // namespace etsdre
