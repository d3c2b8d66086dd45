// etsdre/verify/roa/sdre_loop_field.h — the continuous-time SDRE H-infinity closed loop as a vector
// field, in the coordinates of a region-of-attraction estimate.
//
// For a loop with a constant reference (z_d fixed, F_d = 0) the design state xi = [x; u]
// (u the actuator position when the input is augmented, paper (21)-(25)) obeys, in the limit of
// continuous transmission (sampling time T -> 0, every sample transmitted),
//     xdot = f(x) + b1(x) sat(u) (+ b2 w),   udot = u~ = -R^-1 B1^T P(X) X          (7), (25)
// with P(X) the game Riccati solution (8) at the current state. The field is written in
// the error coordinates
//     e = xi - H_d z_d - e_eq,
// centred on the closed-loop equilibrium e_eq, which is not e = 0 when the plant has a constant
// bias (the ROV's net buoyancy d1 leaves a steady depth offset): FindEquilibrium() locates it
// by Newton's method. Jacobians are central differences (P(X) has no closed-form derivative).
//
// The sampled-data, event-triggered loop is not this field: its Vdot depends on the held
// command, not on the state alone. Level sets computed on this field are proven for the
// continuous-time loop only; verify/roa/roa_validation.h checks the real loop by simulation.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "etsdre/synthesis/control/sdre_controller.h"
#include "etsdre/synthesis/control/tracking_form.h"
#include "etsdre/synthesis/simulation/simulation.h"
#include "etsdre/verify/roa/lyapunov_candidate.h"

namespace etsdre {

class SdreLoopField final : public VectorField {
 public:
  /// `spec` (and the models it borrows) must outlive the field. The reference must be
  /// constant (steps only, no step inside (0, t_ref]); its value at t_ref is used.
  /// @throws std::invalid_argument for a reference with oscillating components or bad sizes.
  explicit SdreLoopField(const LoopSpec& spec, double t_ref = 0.0);
  ~SdreLoopField() override;

  int dim() const override { return na_; }
  bool Eval(const VecRef& e, VecOut g) const override;
  std::vector<std::string> coordinate_names() const override { return names_; }

  /// Newton's method on g(e) = 0 from e = 0 (in the current coordinates); on success the
  /// coordinates are re-centred on the equilibrium and true is returned.
  bool FindEquilibrium(double tolerance = 1e-10, int max_iterations = 50);
  /// The equilibrium in unshifted error coordinates xi - H_d z_d.
  const Eigen::VectorXd& equilibrium() const { return e_eq_; }
  /// Design state xi = [x; u] at ROA coordinates e.
  Eigen::VectorXd DesignState(const VecRef& e) const;
  /// P11 of the Riccati solution (8) at ROA coordinates e (false when inadmissible).
  bool P11At(const VecRef& e, Eigen::MatrixXd* P) const;
  const LoopSpec& spec() const { return spec_; }
  int plant_states() const { return n_; }

 private:
  bool Control(const VecRef& e, Eigen::VectorXd* xi) const;
  const LoopSpec& spec_;
  int n_, m_, na_;
  Eigen::VectorXd zd_, xd_, e_eq_;
  std::vector<std::string> names_;
  std::vector<InputBound> bounds_;
  // Mutable workspace (the field is not thread-safe).
  std::unique_ptr<TrackingForm> form_;
  std::unique_ptr<SdreHinfController> ctrl_;
  mutable Eigen::VectorXd held_, f_, u_sat_, w_;
  mutable Eigen::MatrixXd b1_, b2_;
};

/// The paper's candidate restricted to the plant-error block: V(e) = e^T P11(X) e.
std::unique_ptr<StateDependentLyapunov> SdreCandidate(const SdreLoopField& field);
/// The same P11 frozen at the equilibrium: V(e) = e^T P11(X_eq) e (quadratic).
/// @throws std::runtime_error when (8) has no admissible solution there.
std::unique_ptr<PolynomialLyapunov> FrozenSdreCandidate(const SdreLoopField& field);

}  // namespace etsdre
