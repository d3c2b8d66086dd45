// etsdre/verify/roa/roa_validation.h — region-of-attraction estimates checked by simulation.
//
// For the sampled-data, event-triggered loop Vdot is not a function of the state alone (it
// depends on the held command and the time since the last transmission), so a level set of V
// proven for the continuous-time field is not a proof for the real loop. This module samples
// initial states uniformly inside {V <= c} (exactly, for quadratic V; by rejection from a
// bounding box otherwise), runs the true loop from each (saturation, sampling and trigger
// included) and counts those that converge:
//   * TestLevel: one level c, N samples;
//   * ValidateRegion: the analytic c* checked, then the largest c with no observed failure by
//     bisection, then a confirmation run at that c. A state seen to fail rejects every level
//     that contains it without new runs.
// With N runs and 0 failures, the probability p that a uniformly drawn initial state of the set
// fails satisfies p < 1 - (1 - confidence)^(1/N) (~ 3/N at 95 %) with that confidence: a
// statement about sampled states, not a proof. Sample i of a batch uses the seed
// SplitMix64(seed + i): results do not depend on the thread count.
//
//   AutonomousOracle oracle(*model);
//   RoaValidationResult v = ValidateRegion(oracle, *V, c_star, {});
//   // v.c_validated, v.final.samples, v.final.failures, v.statement
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "etsdre/models/model.h"
#include "etsdre/synthesis/simulation/simulation.h"
#include "etsdre/verify/roa/lyapunov_candidate.h"

namespace etsdre {

class SdreLoopField;

/// Outcome of one run from one initial state.
struct TrialOutcome {
  bool converged = false;
  std::string status;  ///< converged | not_converged | diverged | <RunResult status>
};

/// Runs the true system from an initial state given in ROA coordinates. Run() is called
/// concurrently from worker threads and must be thread-safe.
class ConvergenceOracle {
 public:
  virtual ~ConvergenceOracle() = default;
  virtual int dim() const = 0;
  virtual TrialOutcome Run(const VecRef& x0) const = 0;
  /// What "converged" means, for reports.
  virtual std::string description() const = 0;
};

struct AutonomousOracleOptions {
  double horizon = 50.0;           ///< simulated time [s]
  double converge_radius = 1e-3;   ///< |x| below this: converged
  double divergence_radius = 1e3;  ///< |x| above this: diverged
  double rtol = 1e-9, atol = 1e-12;
};

/// xdot = f(x) of an autonomous model (u = 0), Dormand-Prince; converged when |x(t)| reaches
/// converge_radius within the horizon.
class AutonomousOracle final : public ConvergenceOracle {
 public:
  AutonomousOracle(const Model& model, const AutonomousOracleOptions& options = {})
      : model_(model), options_(options) {}
  int dim() const override { return model_.num_states(); }
  TrialOutcome Run(const VecRef& x0) const override;
  std::string description() const override;

 private:
  const Model& model_;
  AutonomousOracleOptions options_;
};

/// The event-triggered SDRE loop (RunClosedLoop) from the design state
/// xi = e + e_eq + H_d z_d of `field`'s coordinates; converged = status ok and
/// RunResult.tracked_at_end. `base` (and the field) must outlive the oracle.
class LoopOracle final : public ConvergenceOracle {
 public:
  LoopOracle(const LoopSpec& base, const SdreLoopField& field);
  int dim() const override;
  TrialOutcome Run(const VecRef& x0) const override;
  std::string description() const override;
  /// The spec of the run from x0 (for reruns and plots).
  LoopSpec SpecFor(const VecRef& x0) const;

 private:
  LoopSpec base_;
  const SdreLoopField& field_;
};

struct SublevelSamplingOptions {
  /// Domain box (empty: unbounded). Samples outside are rejected (uniform on {V <= c} ∩ D).
  std::vector<double> domain_lower, domain_upper;
  /// Non-quadratic V: directions used to find the bounding box, its relative margin, and the
  /// largest radius searched.
  int bounding_directions = 2000;
  double bounding_margin = 0.1;
  double max_radius = 1e3;
  /// Rejection attempts per sample before giving up (std::runtime_error).
  int max_attempts = 1000000;
};

/// `count` states uniform in {V <= c} (∩ domain), sample i from seed SplitMix64(seed + i).
/// @throws std::runtime_error when rejection sampling cannot find points.
std::vector<Eigen::VectorXd> SampleSublevelSet(const LyapunovCandidate& V, double c, int count,
                                               std::uint64_t seed,
                                               const SublevelSamplingOptions& options = {});

struct RoaValidationOptions {
  /// Samples run at the analytic c* (0: skip that check).
  int samples_at_c_star = 1000;
  /// Samples per bisection level and bisection steps.
  int samples_per_level = 200;
  int bisection_steps = 8;
  /// Upper end of the bisection bracket as a multiple of c* (or absolute when c_upper > 0).
  double c_upper_factor = 4.0;
  double c_upper = 0;
  /// Samples of the confirmation run at the validated c (the N of the confidence bound).
  int final_samples = 1000;
  /// Confirmation runs that found a failure shrink c to confirmation_shrink times the smallest
  /// failing V and try again, this many times.
  int max_confirmations = 3;
  double confirmation_shrink = 0.99;
  double confidence = 0.95;
  int threads = 0;  ///< 0: all cores
  std::uint64_t seed = 1;
  SublevelSamplingOptions sampling;
  bool IsValid(std::string* error) const;
};

/// Which step of ValidateRoa tested a level (ToString gives the roa.json "phase" text).
enum class LevelPhase {
  kNone,          ///< "": not run
  kCStar,         ///< "c_star"
  kBisection,     ///< "bisection"
  kConfirmation,  ///< "confirmation"
};
const char* ToString(LevelPhase p);

struct LevelTrial {
  LevelPhase phase = LevelPhase::kNone;
  double c = 0;
  int samples = 0;  ///< runs made at this level
  int converged = 0;
  int failures = 0;
  /// Earlier failing states inside {V <= c} (the level was rejected without runs when > 0).
  int known_failures_inside = 0;
  bool passed() const { return failures == 0 && known_failures_inside == 0; }
  double seconds = 0;
};

struct RoaValidationResult {
  std::vector<LevelTrial> levels;  ///< in the order run
  bool c_star_checked = false;
  bool c_star_passed = false;  ///< no failure among the samples at the analytic c*
  double c_validated = 0;      ///< largest c with no observed failure (confirmed)
  double c_rejected = std::numeric_limits<double>::quiet_NaN();  ///< smallest failing c seen
  LevelTrial final;                        ///< the confirmation run at c_validated
  double failure_probability_bound = 1.0;  ///< at `confidence`, from final
  double confidence = 0.95;
  std::string statement;
  /// Initial states and outcomes of the last confirmation run and every failure seen.
  std::vector<Eigen::VectorXd> final_states;
  std::vector<char> final_converged;
  std::vector<Eigen::VectorXd> failures;
  long runs = 0;
  double seconds = 0;
};

/// Runs `count` samples of {V <= c} as one batch ("roa.samples") of the current batch engine
/// (synthesis/common/batch.h); the first one a command runs is the one `--shard` slices. States and
/// outcomes are appended when the pointers are not null. `progress(done, count)` is called from the
/// calling thread.
LevelTrial TestLevel(const ConvergenceOracle& oracle, const LyapunovCandidate& V, double c,
                     int count, std::uint64_t seed, const RoaValidationOptions& options,
                     std::vector<Eigen::VectorXd>* states = nullptr,
                     std::vector<char>* converged = nullptr,
                     const std::function<void(int, int)>& progress = {});

/// 1 - (1 - confidence)^(1/N): with N runs and 0 failures, an upper bound on the failure
/// probability at that confidence (~ 3/N at 95 %).
double ZeroFailureBound(int runs, double confidence);

/// The validation of ValidateRegion's file comment. `c_star` may be NaN or +inf when no analytic
/// level is available; then options.c_upper must be positive.
/// @throws std::invalid_argument for invalid options.
RoaValidationResult ValidateRegion(const ConvergenceOracle& oracle, const LyapunovCandidate& V,
                                   double c_star, const RoaValidationOptions& options,
                                   const std::function<void(int, int)>& progress = {});

}  // namespace etsdre
