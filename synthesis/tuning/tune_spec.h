// etsdre/synthesis/tuning/tune_spec.h — the `tune:` section of a scenario: which controller
// parameters the tuner searches, over which ranges, under which constraints, and how.
//
//   tune:
//     objective: cost              # cost (J of (4) with the scenario's Q, R) | mse
//     parameters:                  # a number fixes a value; {min, max[, scale]} frees it
//       sigma: {min: 0.02, max: 1}
//       gamma_ratio: {min: 1.05, max: 20}   # gamma / gamma*(X0), log scale
//       Q: {min: 1, max: 1000}              # scalar weight, log scale
//       factorization: free                 # mixing weights on the simplex (or: fixed)
//       hold: [zoh, generator, packet]      # a list searches, a word fixes (categorical)
//       trigger_rule: [static, mixed]
//       disturbance_observer_gain: {min: 0.3, max: 1}
//       trigger_floor: {min: 0, max: 1}     # mixed / predictive floor eps
//       packet_length: {min: 2, max: 20}    # rounded to an integer
//     constraints: {max_infeasible: 0, tracked_at_end: true, input_bound_fraction: 1}
//     front: {points: 15, min_rate: 0.05, max_rate: 1}
//     search: {method: nlopt, explore: 384, local: cobyla, local_evaluations: 120, rounds: 2}
//
// ParseTuneSpec validates strictly: unknown key, wrong type or out-of-range value throws
// ScenarioError "<file>: key 'tune.x': expected ...". docs/tuning.md lists every key.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <string>
#include <vector>

namespace etsdre {

/// One scalar controller parameter: fixed (lower == upper == value) or searched in
/// [lower, upper], on a log scale when `log`.
struct TuneRange {
  bool free = false;
  double lower = 0, upper = 0;
  bool log = false;
  double value = 0;  ///< the fixed value (when !free); NaN: keep the scenario's value
};

struct TuneSpec {
  /// First objective: "cost" (J of (4) measured with the scenario's Q, R) or "mse".
  std::string objective = "cost";

  // ---- searched parameters (defaults: the scenario's values, fixed) ----
  TuneRange sigma;        ///< triggering factor, (0, 1]
  TuneRange gamma_ratio;  ///< gamma / gamma*(X0) (> 1; log); written as gamma: auto + margin
  TuneRange alpha;        ///< discount of (3) (>= 0)
  TuneRange Q;  ///< scalar multiplier: Qa = (Q / q0) Qa0, q0 = max diag of the scenario's Qa
  TuneRange R;  ///< same for R
  TuneRange sampling_time;
  TuneRange observer_gain;          ///< controller.disturbance_observer_gain, (0, 1]
  TuneRange trigger_floor;          ///< controller.trigger_floor eps >= 0 (mixed, predictive)
  TuneRange trigger_rate;           ///< controller.trigger_rate lambda > 0 (dynamic; log)
  TuneRange packet_length;          ///< controller.packet_length >= 1, rounded to an integer
  bool free_factorization = false;  ///< search the SDC mixing weights on the simplex
  /// Categorical knobs: empty keeps the scenario's word, one word fixes it, two or more are
  /// searched (one unit-interval coordinate split into equal bins, docs/tuning.md).
  std::vector<std::string> holds;          ///< controller.hold: zoh | generator | packet
  std::vector<std::string> trigger_rules;  ///< controller.trigger_rule: static | mixed | ...

  // ---- constraints ----
  int max_infeasible = 0;             ///< infeasible SDRE samples allowed per run
  bool tracked_at_end = true;         ///< |x - x_d| < band over the last window
  double input_bound_fraction = 1.0;  ///< max |applied input| <= fraction * bound

  // ---- front ----
  int points = 15;         ///< epsilon-constraint subproblems (budgets)
  double min_rate = 0.05;  ///< smallest transmission-rate budget (per baseline sample)
  double max_rate = 1.0;

  // ---- search ----
  std::string method = "nlopt";  ///< nlopt | ipopt
  int explore = 384;             ///< seeded Latin-hypercube designs evaluated first (parallel)
  std::string local = "cobyla";  ///< NLopt local method: cobyla | sbplx | bobyqa | neldermead
  int local_evaluations = 120;   ///< per subproblem and round
  int rounds = 2;                ///< sweeps over the budgets, each warm-started from the last
  std::uint64_t seed = 1;
  int threads = 0;  ///< 0: all cores

  // ---- robustness: nominal plant plus seeded parameter draws ----
  int robust_plants = 0;  ///< extra plants drawn (0: nominal only)
  double robust_spread = 0.5;
  std::uint64_t robust_seed = 7;
  std::string robust_aggregate = "max";  ///< max | mean over the plants
  /// Parameters drawn with one common factor (Monte Carlo's --common-factor): each group a list
  /// of parameter names of the model, each name in at most one group. Empty: all independent.
  std::vector<std::vector<std::string>> robust_common_factor;

  // ---- reference designs drawn with the front ----
  std::vector<double> reference_sigmas{1.0, 0.9, 0.5, 0.35};  ///< paper Table III

  /// Number of searched coordinates (the simplex of K factorizations counts K - 1).
  int Dimension(int num_factorizations) const;
};

/// Parses and validates the `tune:` node (absent or null: defaults). `source` names the file.
/// @throws ScenarioError for bad input.
TuneSpec ParseTuneSpec(const YAML::Node& tune, const std::string& source);

/// Every key of the tune: section, dotted ("tune.search.explore").
std::vector<std::string> TuneKeys();

/// The constraints, front, search and robust sections of `spec` with every default filled in,
/// written by the key tables ParseTuneSpec reads (tune_spec.cc: TuneSections).
YAML::Node TuneSectionsToYaml(const TuneSpec& spec);

}  // namespace etsdre
