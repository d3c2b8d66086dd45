// etsdre/verify/montecarlo/monte_carlo.h — robustness of a design against parameter uncertainty
// (the paper's Fig. 6): the controller keeps the nominal (design) parameters while each run's
// plant draws, around the scenario's plant parameters, every uncertain parameter p independently
// and uniformly in
// [(1 - spread) p, (1 + spread) p] (zeros stay zero; the model's fixed_parameters(), e.g. the
// ROV's forward speed v, stay nominal). Run i uses the seed SplitMix64(seed + i), so results do
// not depend on the thread count or scheduling.
//
// Which plants can be held. A drawn plant may be one no controller can make track: the ROV whose
// net buoyancy W - B0 exceeds what the fins can balance (v^2 Z_vv sat(u)) sinks or rises
// whatever the law. For a piecewise-constant reference the run's "can hold" verdict is computed
// from the plant alone, before the run, by the force balance at each set-point: FindTrim
// (synthesis/control/hold_analysis.h) solves
//     f(x) + b1(x) u + b2(x) d = 0,   x_tracked = set-point,
// for the other states and the inputs by Newton's method from the scenario's initial state, and
// the plant can hold when, at every set-point the reference takes before t_f, that trim exists
// and its inputs lie inside their bounds (|u_i| within [lower_i, upper_i]). For the ROV this is
// the heave and pitch balance with the fin at most at its limit. A reference that is not
// piecewise constant (a sine exosystem) has no set-points: verdict "not_applicable"; a trim
// Newton cannot find: "unknown". Independent draws then say how many runs failed for the plant
// (cannot hold) and how many for the controller (could hold, did not track).
//
// Whether a holdable miss was reachable at all. CheckHoldableMisses runs the transient check of
// transient_witness.h on those runs (after the batch, in the process that writes the outputs):
// from the law's state at the last set-point change before the tracking window, a local search
// for an input history within the bounds that meets the tracking criterion, re-simulated with the
// loop's integrator: "reachable" (a witness) or "no_witness_found" (evidence, not a proof).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "etsdre/models/parameter_set.h"
#include "etsdre/synthesis/common/batch.h"
#include "etsdre/synthesis/common/random.h"
#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/synthesis/simulation/simulation.h"
#include "etsdre/verify/montecarlo/transient_witness.h"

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
  /// Compute each run's "can hold" verdict (HoldVerdict) before its run.
  bool check_hold = true;
  /// The transient check of CheckHoldableMisses (transient_witness.h): at most this many of the
  /// runs whose plant the inputs can hold but that did not track are searched for a witness, in
  /// run order (0: none; RunMonteCarlo itself never checks).
  int witness_runs = 0;
  WitnessOptions witness;
  bool IsValid(std::string* error) const;
};

/// Whether a plant's inputs can hold it at the reference's set-points (see the top of the file).
enum class HoldVerdict {
  kCanHold,        ///< "yes": a trim inside the input bounds at every set-point
  kCannotHold,     ///< "no": at some set-point the trim needs an input beyond its bounds
  kUnknown,        ///< "unknown": Newton found no trim at some set-point
  kNotApplicable,  ///< "not_applicable": the reference is not piecewise constant, or not checked
};
const char* ToString(HoldVerdict v);

/// The verdict for `plant` tracking `reference` (piecewise constant) up to t_final, Newton started
/// from (x_guess, u_guess), constant external disturbance d (q or empty). `trim_input`, when not
/// null, receives the trim input of largest magnitude over the set-points (empty when no trim).
HoldVerdict CanHold(const Model& plant, const ReferenceExosystem& reference, double t_final,
                    const VecRef& x_guess, const VecRef& u_guess, const VecRef& d,
                    Eigen::VectorXd* trim_input = nullptr);

struct MonteCarloRun {
  int index = 0;
  std::uint64_t seed = 0;
  ParameterSet parameters;  ///< the plant's draw
  HoldVerdict can_hold = HoldVerdict::kNotApplicable;
  Eigen::VectorXd trim_input;  ///< the trim input behind the verdict (empty when none)
  RunResult result;
  /// CheckHoldableMisses' verdict (not_checked unless checked; not in SaveRun's bytes).
  WitnessResult witness;
};

struct MonteCarloSummary {
  int runs = 0;
  int ok = 0;                ///< runs that ended with status ok
  int tracked = 0;           ///< ok and |x - x_d| < band over the last window
  int with_infeasible = 0;   ///< runs that met at least one infeasible SDRE sample
  int can_hold = 0;          ///< runs whose plant the inputs can hold (HoldVerdict::kCanHold)
  int can_hold_tracked = 0;  ///< of those, the runs that tracked
  int cannot_hold = 0;       ///< HoldVerdict::kCannotHold
  int cannot_hold_tracked = 0;
  int hold_unknown = 0;  ///< kUnknown or kNotApplicable
  /// CheckHoldableMisses: holdable runs that did not track, searched for a witness; of those,
  /// reachable (a witness found), no_witness_found, not_applicable; holdable misses left
  /// unchecked by the witness_runs budget.
  int witness_checked = 0, witness_reachable = 0, witness_none = 0, witness_not_applicable = 0;
  int witness_unchecked = 0;
  double mean_mse = 0;  ///< over ok runs
  double mean_reduction_percent = 0;
  double mean_cost = 0;
  double seconds = 0;
};

/// A run as bytes (the batch layer's slot: MPI messages, shard files): everything but the
/// per-sample records (sample_time ... integrator_states), which the Monte Carlo outputs do not
/// read; doubles exactly. LoadRun(SaveRun(x)) == x on those fields.
void SaveRun(const MonteCarloRun& run, ByteWriter& w);
void LoadRun(ByteReader& r, MonteCarloRun* run);

/// Runs the Monte Carlo on the scenario's loop (`base` from BuildLoop) as one batch
/// ("montecarlo.runs", shardable) of the current batch engine (batch.h). `progress(done, total)`
/// is called from the calling thread.
std::vector<MonteCarloRun> RunMonteCarlo(const BuiltLoop& base, const MonteCarloOptions& o,
                                         const std::function<void(int, int)>& progress = {});

/// Whether run r is a holdable miss: HoldVerdict::kCanHold and not (status ok and tracked).
bool IsHoldableMiss(const MonteCarloRun& r);

/// The transient-feasibility verdict (SearchTrackingWitness, transient_witness.h) of the first
/// o.witness_runs holdable misses of `runs` (the runs of RunMonteCarlo(base, o)), each on its
/// drawn plant with the loop of `base`, on o.threads threads (0: all cores); nothing runs when
/// there is no holdable miss. Results do not depend on the thread count.
void CheckHoldableMisses(const BuiltLoop& base, const MonteCarloOptions& o,
                         std::vector<MonteCarloRun>* runs);

MonteCarloSummary Summarize(const std::vector<MonteCarloRun>& runs);

}  // namespace etsdre
