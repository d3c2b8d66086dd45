// etsdre/synthesis/control/tracking_form.h — the SDC tracking form (paper (5)-(6)) at one state.
//
// For a model xdot = F(x) x + b1(x) u + b2(x) (w0 + w) and a reference exosystem
// zdot_d = F_d z_d, x_d = H_d z_d, the error e = xi - H_d z_d of the design state xi obeys
//
//     d/dt [e; z_d] = ( [[A_p, A_p H_d - H_d F_d], [0, F_d]] - alpha I ) [e; z_d]
//                     + [B1a; 0] U + [B2a; 0] D,                              (5)-(6)
//
// which is the block-triangular form the structured Riccati solve exploits:
//     Aa = A_p - alpha I,  Aad = A_p H_d - H_d F_d,  Ad = F_d - alpha I.
//
// Without input augmentation xi = x, A_p = F(x), B1a = b1(x), B2a = b2(x).
// With input saturation by augmentation (paper (21)-(24)) the actuator position u becomes a
// state, its rate u~ the design input, and b1 u is replaced by b1 S(u) u:
//     xi = [x; u],  A_p = [[F(x), b1(x) S(u)], [0, 0]],  B1a = [0; I],  B2a = [b2(x); 0],
// with S(u) = diag(sat(u_i)/u_i) (1 at u_i = 0). F(x) may be a convex combination of the
// model's factorizations (weights on the simplex). Evaluate() does not allocate.
//
// Disturbance states (offset-free tracking, scenario key controller.offset_free:
// disturbance_model; models with q > 0). The constant disturbance D of (6) (the model's w0 plus
// any constant external w) is written D = d_hat + w~ with an estimate d_hat (q states, held
// constant by the exosystem: F_d block 0) and a remainder w~ left to the H-infinity design. The
// exosystem becomes z = [z_d; d_hat] with
//     F_d,ext = blkdiag(F_d, 0),  H_d,ext = [H_d, 0]   (the estimate is no reference for a state),
// so, with e = xi - H_d z_d as before,
//     e' = A_p e + (A_p H_d - H_d F_d) z_d + B2a d_hat + B1a U + B2a w~,
// i.e. the same form (5)-(6) with
//     Aad = [A_p H_d - H_d F_d, B2a],  Ad = blkdiag(F_d - alpha I, -alpha I),  B2a unchanged.
// The structured Riccati solve then returns P12 = [P12_z, P12_d] and the law
// U = -R^-1 B1a^T (P11 e + P12_z z_d + P12_d d_hat) feeds the estimate forward.
//
// What it guarantees. The 12-block of the game Riccati equation (8) reads, with
// S = B1a R^-1 B1a^T - gamma^-2 B2a B2a^T and A_c = A_p - S P11 (A_p frozen at the state),
//     (A_c - alpha I)^T P12 + P12 (F_d,ext - alpha I) + P11 Aad = 0,
// so for the constant states P12_d = -(A_c - 2 alpha I)^-T P11 B2a. In the real loop (w~ = 0,
// no worst-case disturbance) with d_hat = D and a constant z_d (steps: F_d = 0), an equilibrium
// satisfies  A_k e + (Aad_z - B1a K2_z) z_d + (B2a - B1a K2_d) D = 0,  A_k = A_p - B1a K1, so
//     e_ss = -A_k^-1 [(Aad_z - B1a K2_z) z_d + (B2a - B1a K2_d) D].
// The estimate thus removes the open-loop offset A_k^-1 B2a D of `none` up to the feed-forward
// residual, which is not zero in general: with augmentation B1a = [0; I], so B2a D is not in the
// range of B1a, and the loop rests where the discounted game cost does. As alpha -> 0 (and for
// the LQ limit gamma -> inf) the steady state tends to the equilibrium minimizing e^T Qa e (the
// design input u~ is 0 at any equilibrium); with Qa weighting only the tracked error (the ROV
// paper scenario: Q on z only) that equilibrium has e_tracked = 0, so the residual offset is
// O(alpha) and O(gamma^-2) (the worst-case w* = gamma^-2 B2a^T P X is designed against but
// absent). tests/tracking_form_test.cc and tests/closed_loop_test.cc check the numbers.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "etsdre/models/model.h"
#include "etsdre/synthesis/control/reference.h"

namespace etsdre {

/// sat(u) = clamp(u, lower, upper).
double Saturate(double u, const InputBound& b);

class TrackingForm {
 public:
  /// `weights` has one entry per model factorization (non-negative, summing to 1).
  /// Throws std::invalid_argument on inconsistent sizes.
  /// `disturbance_states` adds the q constant estimate states d_hat to the exosystem (see
  /// above; std::invalid_argument when the model has no disturbance channel).
  TrackingForm(const Model& design_model, const ReferenceExosystem& reference,
               std::vector<double> weights, bool augment_input, double alpha,
               bool disturbance_states = false);

  int na() const { return na_; }  ///< design plant states (n, or n + m when augmented)
  int nd() const { return nd_; }  ///< exosystem states (nr, plus q with disturbance states)
  int nr() const { return nr_; }  ///< reference exosystem states z_d
  bool disturbance_states() const { return nd_ > nr_; }  ///< z = [z_d; d_hat]
  int m() const { return m_; }                           ///< design inputs
  int q() const { return q_; }                           ///< disturbance channels
  bool augmented() const { return augment_; }
  double alpha() const { return alpha_; }
  const Eigen::MatrixXd& Hd() const { return Hd_; }  ///< na x nd (the d_hat columns zero)
  const Model& model() const { return model_; }

  /// Evaluates the blocks at plant state x and actuator state u (u ignored when not augmented).
  void Evaluate(const VecRef& x, const VecRef& u);
  const Eigen::MatrixXd& Aa() const { return Aa_; }
  const Eigen::MatrixXd& Aad() const { return Aad_; }
  const Eigen::MatrixXd& Ad() const { return Ad_; }
  const Eigen::MatrixXd& B1a() const { return B1a_; }
  const Eigen::MatrixXd& B2a() const { return B2a_; }

  /// Full (na + nd) matrices A, B1, B2 of (6) from the last Evaluate (allocates; for tests,
  /// the CLI and reference solvers).
  Eigen::MatrixXd FullA() const;
  Eigen::MatrixXd FullB1() const;
  Eigen::MatrixXd FullB2() const;

 private:
  const Model& model_;
  std::vector<double> weights_;
  std::vector<InputBound> bounds_;
  bool augment_;
  double alpha_;
  int n_, na_, nd_, nr_, m_, q_;
  Eigen::MatrixXd Hd_, Fd_;
  Eigen::MatrixXd F_, Fk_, b1_, b2_, Ap_;
  Eigen::MatrixXd Aa_, Aad_, Ad_, B1a_, B2a_;
};

}  // namespace etsdre
