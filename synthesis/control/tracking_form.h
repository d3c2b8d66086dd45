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
// What it guarantees. Let the exosystem be constant (steps: F_d = 0, so F_d,ext = 0) and
// c = Aad z = A_p H_d z_d + B2a d_hat. The 12-block of the game Riccati equation (8) is, with
// S = B1a R^-1 B1a^T - gamma^-2 B2a B2a^T and A_c = A_p - S P11 (A_p frozen at the state),
//     (A_c - 2 alpha I)^T P12 + P11 Aad = 0,   so   P12 z = -(A_c - 2 alpha I)^-T P11 c,
// and the 11-block (A_p - alpha I)^T P11 + P11 (A_p - alpha I) + Qa - P11 S P11 = 0 gives
// (A_c - 2 alpha I)^T P11 = -P11 A_p - Qa. Hence at any e where the frozen error dynamics rest
// under U = 0 (A_p e + c = 0; the fin rate is zero at rest, the SDC identity makes this the plant
// at rest when d_hat = D),
//     P11 e + P12 z = P11 e + (A_c - 2 alpha I)^-T P11 A_p e = -(A_c - 2 alpha I)^-T Qa e,
//     u~_c = -R^-1 B1a^T (P11 e + P12 z) = R^-1 B1a^T (A_c - 2 alpha I)^-T Qa e.
// So, for every alpha >= 0 and admissible gamma: (i) a rest point with Qa e = 0 (the ROV: Q on
// the depth error only, so z = beta with w, theta, u at their trim) is an equilibrium of the law;
// (ii) at any equilibrium of the loop, B1a^T (A_c - 2 alpha I)^-T Qa e = 0, which for a scalar
// tracked error forces e_tracked = 0 whenever g = B1a^T (A_c - 2 alpha I)^-T Qa e_tracked != 0
// (generic; the ROV: yes). alpha enters the rate of convergence, not the steady state. Without
// the d_hat states (offset_free: none) the same algebra with c missing B2a D leaves
// u~_c = R^-1 B1a^T (A_c - 2 alpha I)^-T (Qa e + P11 B2a D) at rest, and the equilibrium has a
// tracked error proportional to D (the ROV: 6.6 cm). The guarantee needs d_hat = D: the estimate
// (disturbance_estimator.h) converges to the plant's equivalent constant disturbance at the rest
// point. Checked numerically in tests/tracking_form_test.cc (the identity) and
// tests/closed_loop_test.cc (the ROV settles to |z - beta| < 1e-7 m by t = 60 s, alpha = 1e-4
// and 1e-3 alike).
//
// Integrator states (offset-free tracking, scenario key controller.offset_free: integral; every
// model). For the nt tracked design states (the reference's tracked states, selected by the
// nt x np matrix C_t, np = n or n + m the design plant states) the controller carries
//     q = int (C_t (xi - H_d z_d)) dt = int C_t e dt,      q' = C_t e,
// an error state whose reference is 0: the design error becomes e_I = [e; q] (na = np + nt), and
//     e_I' = [[A_p, 0], [C_t, 0]] e_I + [A_p H_d - H_d F_d; 0] z_d + [B1a; 0] U + [B2a; 0] D,
// the same form (5)-(6) with
//     Aa = [[A_p, 0], [C_t, 0]] - alpha I,   Aad = [A_p H_d - H_d F_d; 0],
//     B1a = [B1a_p; 0],   B2a = [B2a_p; 0],   H_d = [H_d,p; 0]   (Ad and the exosystem unchanged).
// The design weight is Q = blkdiag(Qa, Q_I) with Q_I = integral_weight I (sdre_controller.h); the
// game Riccati equation (8) is solved on the enlarged state and the law
//     U = -R^-1 B1a^T (P11 [e; q] + P12 z_d)
// feeds back the integral. Reference steps enter through e only: z_d jumps, e jumps with it,
// q is continuous (it integrates the error; its own reference is 0, never stepped).
//
// What it guarantees. At an equilibrium of the loop every state is constant, q among them, so
// q' = C_t e = 0: the tracked states equal the reference exactly, for any constant D (the
// model's w0 and any external w, known or not) and any model error that leaves an equilibrium,
// for every alpha, gamma and Q_I > 0 -- the integrator absorbs D in its value q, not in the
// error. The controller integrates the sampled error, q_{i+1} = q_i + (t_{i+1} - t_i) C_t e_i
// (SdreHinfController), and the same holds for the sampled loop: q_{i+1} = q_i iff C_t e_i = 0
// for an integrator that is not frozen by anti-windup, so at a sampled equilibrium the tracked
// states equal the reference at the samples (and, the plant being at rest, in between). The
// guarantee is about equilibria: it does not give one, nor its stability (that is the design's,
// checked along runs in tests/integral_action_test.cc). An integrator frozen at saturation
// (anti-windup, sdre_controller.h) may rest with C_t e != 0: at a set-point the actuator cannot
// hold, no law tracks. Checked in tests/integral_action_test.cc (the enlarged blocks against
// hand-built ones, the ROV and the pendulum settling without offset).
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
  /// `integral_states` appends the integrators q of the tracked errors to the design state (see
  /// above); both extensions may be combined.
  TrackingForm(const Model& design_model, const ReferenceExosystem& reference,
               std::vector<double> weights, bool augment_input, double alpha,
               bool disturbance_states = false, bool integral_states = false);

  int na() const { return na_; }        ///< design error states (np, plus nt integrators)
  int np() const { return np_; }        ///< design plant states xi (n, or n + m when augmented)
  int ni() const { return na_ - np_; }  ///< integrator states (nt or 0)
  bool integral_states() const { return na_ > np_; }  ///< e_I = [e; q]
  /// The design-plant index of integrator k's tracked state (C_t(k, tracked()[k]) = 1).
  const std::vector<int>& tracked() const { return tracked_; }
  int nd() const { return nd_; }  ///< exosystem states (nr, plus q with disturbance states)
  int nr() const { return nr_; }  ///< reference exosystem states z_d
  bool disturbance_states() const { return nd_ > nr_; }  ///< z = [z_d; d_hat]
  int m() const { return m_; }                           ///< design inputs
  int q() const { return q_; }                           ///< disturbance channels
  bool augmented() const { return augment_; }
  double alpha() const { return alpha_; }
  /// na x nd (the d_hat columns and the integrator rows zero).
  const Eigen::MatrixXd& Hd() const { return Hd_; }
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
  int n_, np_, na_, nd_, nr_, m_, q_;
  std::vector<int> tracked_;
  Eigen::MatrixXd Hd_, Fd_;
  Eigen::MatrixXd F_, Fk_, b1_, b2_, Ap_;
  Eigen::MatrixXd Aa_, Aad_, Ad_, B1a_, B2a_;
};

}  // namespace etsdre
