// etsdre/synthesis/simulation/loop_hold_analysis.h — the bound no trigger can beat, for a loop.
//
// AnalyzeLoopHold applies the hold analysis of synthesis/control/hold_analysis.h to the loop a
// scenario describes (LoopSpec), at a regulated set-point of its tracked state:
//   1. the trim (x_eq, u_eq) of the design model with the tracked state at the set-point, and
//      the open-loop (input held) eigenvalues there;
//   2. the SDRE gain frozen at the trim, K = R^-1 B1a^T P11, and the bound of its zero-order-held
//      loop (FindHoldBound on Phi_k = e^{A kT} - int_0^{kT} e^{A s} ds B K);
//   3. the equilibrium at which the SDRE loop itself comes to rest (where the design does not
//      reject a constant disturbance, it rests away from the set-point), the linearization of
//      the SDRE law there, and the bound of that loop.
// Both bounds are the lowest transmission rate of a periodic spacing pattern (period <= L_max
// samples) under which the held linearized loop contracts; docs/simulation.md says what they
// cover and what not. Needs input augmentation (the actuator holds the rate command u~) and a
// reference whose tracked state is driven by a steps component (a set-point).
//
//   const LoopHoldAnalysis a = AnalyzeLoopHold(built.spec, -2.5, {});
//   if (a.ok()) std::cout << a.frozen.best.rate << "\n";
#pragma once

#include <Eigen/Core>
#include <string>

#include "etsdre/synthesis/control/hold_analysis.h"
#include "etsdre/synthesis/simulation/simulation.h"

namespace etsdre {

struct LoopHoldOptions {
  /// The pattern search (its sampling_time is replaced by the loop's).
  HoldBoundOptions bound;
  /// Also find the SDRE loop's own equilibrium and bound its law's linearization there.
  bool law_at_equilibrium = true;
  bool IsValid(std::string* error) const { return bound.IsValid(error); }
};

struct LoopHoldAnalysis {
  HoldStatus status = HoldStatus::kOk;
  std::string message;
  int tracked_state = -1;  ///< index of the tracked (fixed) state
  double set_point = 0;
  double gamma_scenario = 0;   ///< the loop's gamma
  TrimResult trim;             ///< 1.
  GainResult gain;             ///< 2. frozen SDRE gain at the trim
  Eigen::MatrixXd A, B;        ///< augmented linearization at the trim
  HoldBoundResult frozen;      ///< 2. bound with the frozen gain
  TrimResult equilibrium;      ///< 3. the SDRE loop's equilibrium (if law_at_equilibrium)
  GainResult law;              ///< 3. linearization of the SDRE law there
  Eigen::MatrixXd A_eq, B_eq;  ///< augmented linearization there
  HoldBoundResult law_bound;   ///< 3. bound with the law's linearization
  bool ok() const { return status == HoldStatus::kOk; }
};

/// The analysis at `set_point` of the tracked state. Throws std::invalid_argument when the loop
/// is not of the supported kind (no input augmentation, not exactly one tracked state, invalid
/// options); numerical outcomes are a status.
LoopHoldAnalysis AnalyzeLoopHold(const LoopSpec& loop, double set_point,
                                 const LoopHoldOptions& options = {});

}  // namespace etsdre
