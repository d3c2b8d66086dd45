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
  TrackingForm(const Model& design_model, const ReferenceExosystem& reference,
               std::vector<double> weights, bool augment_input, double alpha);

  int na() const { return na_; }  ///< design plant states (n, or n + m when augmented)
  int nd() const { return nd_; }  ///< exosystem states
  int m() const { return m_; }    ///< design inputs
  int q() const { return q_; }    ///< disturbance channels
  bool augmented() const { return augment_; }
  double alpha() const { return alpha_; }
  const Eigen::MatrixXd& Hd() const { return Hd_; }  ///< na x nd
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
  int n_, na_, nd_, m_, q_;
  Eigen::MatrixXd Hd_, Fd_;
  Eigen::MatrixXd F_, Fk_, b1_, b2_, Ap_;
  Eigen::MatrixXd Aa_, Aad_, Ad_, B1a_, B2a_;
};

}  // namespace etsdre
