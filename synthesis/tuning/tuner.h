// etsdre/synthesis/tuning/tuner.h — the auto-tuner: a Pareto front of controller designs
// trading the transmission rate against the tracking cost, by closed-loop simulation.
//
//   Scenario s = LoadScenario("scenarios/rov-tune.yaml");
//   TuneSpec spec = ParseTuneSpec(s.resolved["tune"], s.source);
//   TuneResult r = Tune(s, spec);
//   for (const TunePoint& p : r.front) ... p.eval.rate, p.eval.cost, p.yaml;
//
// Algorithm (docs/tuning.md):
//  1. explore: `explore` seeded Latin-hypercube designs of the cube, plus the scenario's own,
//     evaluated as one parallel batch;
//  2. `rounds` sweeps over `points` epsilon-constraint subproblems
//         minimize objective  s.t.  rate <= r_k  (r_k geometric in [min_rate, max_rate]),
//     each warm-started from the best design of the archive so far within its budget and
//     polished by an NLopt local method (subproblems run concurrently, one per thread), or by
//     Ipopt on the smooth-rate formulation (sequential, its difference steps in parallel);
//  3. the epsilon-solutions are written as scenarios, re-evaluated from that text (so that
//     `etsdre simulate` reproduces them exactly) and filtered to the non-dominated ones.
// Every phase consumes results in index order, so the front depends on the seed only, not on
// the thread count.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/synthesis/tuning/objectives.h"
#include "etsdre/synthesis/tuning/tune_spec.h"

namespace etsdre {

struct TunePoint {
  std::string label;  ///< "pareto-03", "periodic", "sigma=0.35", ...
  Design design;
  Evaluation eval;
  std::string yaml;  ///< the point's scenario (resolved, tuned keys set, no tune: section)
};

struct TuneProgress {
  long evaluations = 0;
  long planned = 0;           ///< evaluations planned (the local methods may stop earlier)
  double best_objective = 0;  ///< least objective of a feasible design so far
  int front_size = 0;         ///< non-dominated feasible designs so far
  std::string phase;
};

struct TuneOptions {
  int threads = -1;  ///< -1: the spec's; 0: all cores
  /// Truth models to evaluate every design on (robustness); empty: the scenario's plant.
  std::vector<std::shared_ptr<const Model>> plants;
  std::function<void(const TuneProgress&)> progress;
};

struct TuneResult {
  std::vector<TunePoint> front;              ///< non-dominated, by increasing rate
  std::vector<TunePoint> references;         ///< periodic baseline and the reference sigmas
  std::vector<std::string> parameter_names;  ///< the searched coordinates
  long evaluations = 0;
  double seconds = 0;
  int threads = 1;
  std::string method;
};

/// Runs the search. @throws ScenarioError for bad input, std::runtime_error when the base
/// design has no admissible gamma.
TuneResult Tune(const Scenario& s, const TuneSpec& spec, const TuneOptions& options = {});

/// The robust plants of `spec`: the nominal plant's parameters drawn spec.robust_plants times
/// with spread spec.robust_spread (Monte Carlo's draw, seeds SplitMix64(robust_seed + i)); the
/// nominal plant itself is not included. The groups of spec.robust_common_factor share one
/// factor per draw. @throws ScenarioError "<source>: key 'tune.robust.common_factor': ..." for a
/// name that is not a parameter of the plant.
std::vector<std::shared_ptr<const Model>> RobustPlants(const BuiltLoop& nominal,
                                                       const TuneSpec& spec,
                                                       const std::string& source = "<tune>");

/// The scenario text of a design: the resolved scenario with the tuned keys overridden.
std::string DesignScenarioYaml(const Scenario& s, const Evaluator& ev, const Design& d,
                               const std::string& name);

/// Evaluates a design through its scenario text exactly as `etsdre simulate` runs it
/// (LoadScenarioText + BuildLoop + RunClosedLoop) and scores it with `ev`.
Evaluation EvaluateScenarioText(const std::string& yaml, const Evaluator& ev,
                                const std::vector<std::shared_ptr<const Model>>& plants);

}  // namespace etsdre
