// etsdre/verify/montecarlo/transient_witness.h — can any admissible input history make a plant
// meet the run's tracking criterion? The verdict of `etsdre montecarlo` for the plants whose
// trim the inputs can hold (CanHold, monte_carlo.h) but that the law did not make track.
//
// The criterion (RunResult::tracked_at_end) is |x_k(t) - x_d,k(t)| < band over the last window
// [t_f - W, t_f] for every tracked state k (W = simulation.tracking_window, band =
// simulation.tracking_band). The search looks for an input history that meets it:
//
// - Start. t_s is the last reference jump at or before t_f - W (0 when none). On [0, t_s) the
//   loop's own law runs (RunClosedLoop to t_final = t_s); from its state x(t_s) (and actuator
//   position u(t_s) when the input is augmented) the history below replaces the law. A witness
//   is therefore a whole history: the law up to t_s, then an open-loop input.
// - Inputs. The scenario's actuator with its bounds: with input augmentation (udot = u~, the
//   plant sees sat(u)) the position is piecewise linear between knots u_k at t_s + kT,
//   k = 1..N (u~ constant over each sampling interval, as the loop's actuator), each knot within
//   [lower, upper], so the position is inside the bounds at every instant; without augmentation
//   the input is piecewise constant over the sampling intervals, within its bounds.
// - Search. Minimize s subject to -s <= x_k(t_c) - x_d,k(t_c) <= s at the check points t_c of
//   the window (the ends of the search integrator's steps) over the knots and s, by NLopt's SLSQP
//   (Kraft 1988) with exact gradients of the search model: the plant integrated by classical RK4
//   with `substeps` steps per sampling interval and its forward sensitivities dx/dknots (the
//   drift Jacobian of the model, the x-derivatives of b1(x) sat(u) + b2(x) w by central
//   differences). Starts: the "stop, then trim" histories (every input at one of its bounds for
//   the first k intervals, then at the trim of the last set-point, FindTrim; every k and both
//   bounds, evaluated without sensitivities), the best `starts` of them. The search stops at
//   s <= target band or after `max_evaluations` evaluations per start.
// - Where the search begins (WitnessOptions::from). `last_step` (the default): as above.
//   `rest`: from rest at t_s instead of the law's state, x(t_s) the trim of the set-point
//   before t_s (FindTrim; "not_applicable" when its input is beyond the bounds) with the
//   actuator at its trim input: the state of a law that settled there, so a miss from rest is
//   not the earlier transient's fault. Its starts add the law itself started at that rest on
//   the last set-point. `start`: from x(0), u(0) over [0, t_f], checked over every settled
//   window (the last W seconds before each set-point change t_j whose segment is that long,
//   and [t_f - W, t_f]), non-anticipative: for each change t_j a branch that follows the
//   reference without the changes from t_j on, shares the history decided before t_j with the
//   branch of t_j+1 (the scenario's for the last) and must hold its set-point over the settled
//   windows after t_j; the verdict is the worst branch. Starts: the trim of each segment's
//   set-point, the law's own history on each branch's reference, and segment by segment "stop,
//   then trim" with the stop and length that meet the segment's last window best. The
//   knowledge of the change times remains (a branch knows when the change would come).
// - Verdict. The best history found is re-simulated from x(t_s) with the loop's integrator
//   (DormandPrince at simulation.integrator's tolerances, the actuator an ODE state as in
//   RunClosedLoop), and its error is observed at the sampling instants and every output_dt
//   (T / 10 when output_dt is 0) inside the window, as RunClosedLoop's window error:
//   "reachable" when that error is below the band (the history is a witness), otherwise
//   "no_witness_found". SLSQP finds local optima from a few starts: no witness is evidence,
//   never a proof, that no admissible history tracks.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

#include "etsdre/synthesis/simulation/simulation.h"

namespace etsdre {

/// Where the search takes over from the law (see the top of the file).
enum class WitnessFrom {
  kLastStep,  ///< "last_step": from the law's state at t_s, the last window
  kRest,      ///< "rest": from rest at the trim of the set-point before t_s, the last window
  kStart,     ///< "start": from t = 0, every settled window, non-anticipative branches
};
const char* ToString(WitnessFrom f);
/// "last_step", "rest" or "start"; false for anything else.
bool ParseWitnessFrom(const std::string& text, WitnessFrom* f);

struct WitnessOptions {
  WitnessFrom from = WitnessFrom::kLastStep;
  /// Evaluations (search-model trajectories with sensitivities) per SLSQP start.
  int max_evaluations = 150;
  /// SLSQP starts (the best "stop, then trim" histories).
  int starts = 2;
  /// RK4 steps per sampling interval in the search model.
  int substeps = 4;
  /// The search stops when its model's s is at most target * band.
  double target = 0.8;
  bool IsValid(std::string* error) const;
};

enum class WitnessVerdict {
  kNotChecked,     ///< "not_checked": tracked, not holdable, or beyond the check's run budget
  kReachable,      ///< "reachable": a history re-simulated inside the band (a witness)
  kNoWitness,      ///< "no_witness_found": the local search found none
  kNotApplicable,  ///< "not_applicable": no piecewise-constant reference, or the prefix failed
};
const char* ToString(WitnessVerdict v);

struct WitnessResult {
  WitnessVerdict verdict = WitnessVerdict::kNotChecked;
  std::string message;  ///< why not applicable
  double t_start = 0;   ///< t_s
  /// The search model's best s, and max |x_k - x_d,k| over the window of the re-simulated best
  /// history (the verdict's number).
  double search_error = std::numeric_limits<double>::quiet_NaN();
  double witness_error = std::numeric_limits<double>::quiet_NaN();
  int evaluations = 0;  ///< search-model trajectories (scan and SLSQP)
  /// The best history: m x (N + 1) knots u_0 .. u_N (augmented; u_0 = u(t_s)), or m x N levels.
  Eigen::MatrixXd inputs;
  /// Its re-simulation from t_s: rows t, x (n), input (m: the actuator position when augmented)
  /// at t_s and every output_dt.
  std::vector<std::vector<double>> trajectory;
};

/// The search above for the loop `spec` (its plant, reference, actuator, simulation options).
/// Never throws for numerical outcomes; throws std::invalid_argument for bad options.
WitnessResult SearchTrackingWitness(const LoopSpec& spec, const WitnessOptions& options = {});

/// max |x_k - x_d,k| over the window of `inputs` (as WitnessResult::inputs) applied from x(t_s),
/// u(t_s) on, integrated by DormandPrince at spec.simulation.integrator's tolerances; +inf when
/// the integration fails.
double ReplayWitness(const LoopSpec& spec, double t_start, const VecRef& x_start,
                     const VecRef& u_start, const Eigen::MatrixXd& inputs);

}  // namespace etsdre
