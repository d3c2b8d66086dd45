// etsdre/verify/roa/lyapunov_candidate.h — Lyapunov candidates V(x) for region-of-attraction
// estimates, and the closed-loop vector fields they are checked against.
//
// A region-of-attraction estimate is a sublevel set {x : V(x) <= c} of a positive definite V on
// which Vdot(x) = grad V(x) . g(x) < 0 (x != 0), g the closed-loop vector field. This header
// offers the candidates of issue 5:
//   * PolynomialLyapunov: V(y) = sum_k c_k y^{alpha_k}, y = x - center — quadratic forms
//     (LyapunovEquationCandidate: A^T P + P A = -Q of the linearization, Drake's default),
//     user polynomials and the fitted sum of squares of verify/roa/lyapunov_fit.h; exact
//     gradients and Hessians;
//   * StateDependentLyapunov: the paper's V(X) = X^T P(X) X with P(X) from a per-state solve
//     (the SDRE of the loop, or the SDC Lyapunov equation of an autonomous model); derivatives
//     by central differences;
// and the vector fields:
//   * ModelVectorField: xdot = f(x) of a Model with u = 0 (autonomous plants), exact
//     autodiff Jacobian;
//   * SdreLoopField (verify/roa/sdre_loop_field.h): the continuous-time SDRE closed loop.
//
//   auto field = etsdre::ModelVectorField(*etsdre::CreateModel("vanderpol_reversed"));
//   auto V = etsdre::LyapunovEquationCandidate(field);      // A^T P + P A = -I at 0
//   double vdot = etsdre::LyapunovDerivative(*V, field, x);
#pragma once

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "etsdre/models/model.h"

namespace etsdre {

/// A closed-loop vector field xdot = g(x) in the coordinates of the region-of-attraction
/// estimate (origin = the equilibrium under study). Implementations need not be thread-safe.
class VectorField {
 public:
  virtual ~VectorField() = default;
  virtual int dim() const = 0;
  /// g(x). Returns false when g is undefined at x (e.g. no admissible Riccati solution).
  virtual bool Eval(const VecRef& x, VecOut g) const = 0;
  /// dg/dx. The default is central differences of Eval (step `fd_step` (1 + |x_j|)).
  virtual bool Jacobian(const VecRef& x, MatOut J) const;
  /// True when Jacobian() is exact (automatic differentiation).
  virtual bool exact_jacobian() const { return false; }
  /// Names of the coordinates (for outputs).
  virtual std::vector<std::string> coordinate_names() const = 0;
  double fd_step = 1e-6;
};

/// xdot = f(x) of a Model with u = 0, w = 0 (f includes the model's constant bias b2 w0).
/// The Jacobian is the model's automatic-differentiation DriftJacobian.
class ModelVectorField final : public VectorField {
 public:
  /// `model` is borrowed and must outlive the field.
  explicit ModelVectorField(const Model& model) : model_(model) {}
  int dim() const override { return model_.num_states(); }
  bool Eval(const VecRef& x, VecOut g) const override;
  bool Jacobian(const VecRef& x, MatOut J) const override;
  bool exact_jacobian() const override { return true; }
  std::vector<std::string> coordinate_names() const override { return model_.state_names(); }
  const Model& model() const { return model_; }

 private:
  const Model& model_;
};

class LyapunovCandidate {
 public:
  virtual ~LyapunovCandidate() = default;
  virtual int dim() const = 0;
  /// "lyapunov_equation", "quadratic", "polynomial", "fitted", "sdre", "sdc_lyapunov".
  virtual std::string kind() const = 0;
  /// V(x); NaN when undefined at x.
  virtual double Value(const VecRef& x) const = 0;
  /// grad V(x). Default: central differences of Value.
  virtual void Gradient(const VecRef& x, VecOut g) const;
  /// Hessian of V at x. Default: central differences of Gradient.
  virtual void Hessian(const VecRef& x, MatOut H) const;
  /// True when Gradient and Hessian are exact.
  virtual bool exact_derivatives() const { return false; }
  /// When V(x) = x^T P x exactly, P (else nullptr). Used for exact sampling and plots.
  virtual const Eigen::MatrixXd* quadratic_form() const { return nullptr; }
  /// The Hessian at 0 divided by 2: the quadratic part P0 (V ~ x^T P0 x near 0).
  Eigen::MatrixXd QuadraticPart() const;
  double fd_step = 1e-5;
};

/// One term c * prod_i y_i^{e_i} of a polynomial.
struct PolynomialTerm {
  double coefficient = 0;
  std::vector<int> exponents;
};

/// prod_i x_i^{e_i}; with d1 (and d2) >= 0 its first (second) partial derivative with respect
/// to x_{d1} (and x_{d2}).
double EvaluateMonomial(const VecRef& x, const std::vector<int>& e, int d1 = -1, int d2 = -1);

/// All exponent vectors of n variables with total degree in [min_degree, max_degree], by
/// degree, then lexicographically descending (x1 before x2).
std::vector<std::vector<int>> MonomialExponents(int n, int min_degree, int max_degree);

/// V(x) = sum_k c_k prod_i x_i^{e_ki}: exact value, gradient and Hessian.
class PolynomialLyapunov final : public LyapunovCandidate {
 public:
  /// @throws std::invalid_argument when a term has the wrong number of exponents, a negative
  ///         exponent, a non-finite coefficient, or a constant or linear term (V(0) = 0 and
  ///         grad V(0) = 0 are needed of a Lyapunov function).
  PolynomialLyapunov(int n, std::vector<PolynomialTerm> terms, std::string kind = "polynomial");
  /// V(x) = x^T P x (P symmetrized). Throws when P is not square of size n.
  static std::unique_ptr<PolynomialLyapunov> Quadratic(const Eigen::MatrixXd& P,
                                                       std::string kind = "quadratic");

  int dim() const override { return n_; }
  std::string kind() const override { return kind_; }
  double Value(const VecRef& x) const override;
  void Gradient(const VecRef& x, VecOut g) const override;
  void Hessian(const VecRef& x, MatOut H) const override;
  bool exact_derivatives() const override { return true; }
  const Eigen::MatrixXd* quadratic_form() const override { return quadratic_ ? &P_ : nullptr; }
  const std::vector<PolynomialTerm>& terms() const { return terms_; }
  int degree() const;

 private:
  int n_;
  std::vector<PolynomialTerm> terms_;
  std::string kind_;
  bool quadratic_ = false;
  Eigen::MatrixXd P_;
};

/// V(x) = P(z(x)): a polynomial P in the lifted variables z = [x; sin x_j; 2 sin^2(x_j / 2)]
/// (j over `trig`, in order; 2 sin^2(x / 2) = 1 - cos x). z(0) = 0, so P without constant or
/// linear terms gives V(0) = 0 and grad V(0) = 0. Exact value, gradient and Hessian by the
/// chain rule (dz/dx_j: cos x_j and sin x_j; d2z/dx_j2: -sin x_j and cos x_j).
class LiftedPolynomialLyapunov final : public LyapunovCandidate {
 public:
  /// @throws std::invalid_argument when P's dimension is not n + 2 len(trig) or an index of
  ///         `trig` is out of range or repeated.
  LiftedPolynomialLyapunov(int n, std::vector<int> trig, PolynomialLyapunov P);
  int dim() const override { return n_; }
  std::string kind() const override { return P_.kind(); }
  double Value(const VecRef& x) const override;
  void Gradient(const VecRef& x, VecOut g) const override;
  void Hessian(const VecRef& x, MatOut H) const override;
  bool exact_derivatives() const override { return true; }
  /// z(x).
  Eigen::VectorXd Lift(const VecRef& x) const;
  const PolynomialLyapunov& polynomial() const { return P_; }
  const std::vector<int>& trig() const { return trig_; }

 private:
  int n_;
  std::vector<int> trig_;
  PolynomialLyapunov P_;
};

/// A copy of a fitted V (PolynomialLyapunov or LiftedPolynomialLyapunov).
std::unique_ptr<LyapunovCandidate> CloneFittedCandidate(const LyapunovCandidate& V);

/// A state-dependent quadratic form V(x) = x^T P(x) x, with P(x) computed per evaluation by
/// `p_of_x` (which returns false where no admissible P exists: V is then NaN). Derivatives by
/// central differences. Used for the paper's V(X) = X^T P(X) X.
class StateDependentLyapunov final : public LyapunovCandidate {
 public:
  using PFunction = std::function<bool(const VecRef& x, Eigen::MatrixXd* P)>;
  StateDependentLyapunov(int n, PFunction p_of_x, std::string kind)
      : n_(n), p_of_x_(std::move(p_of_x)), kind_(std::move(kind)) {}
  int dim() const override { return n_; }
  std::string kind() const override { return kind_; }
  double Value(const VecRef& x) const override;

 private:
  int n_;
  PFunction p_of_x_;
  std::string kind_;
};

/// P with A^T P + P A + Q = 0 (Q = I when empty). @throws std::runtime_error when A is not
/// Hurwitz (then no positive definite P exists) or the solve fails.
Eigen::MatrixXd SolveLyapunovEquation(const Eigen::MatrixXd& A, const Eigen::MatrixXd& Q = {});

/// Drake's default candidate: V = x^T P x with A^T P + P A = -Q, A = dg/dx(0) of `field`.
/// @throws std::runtime_error when the linearization is not Hurwitz.
std::unique_ptr<PolynomialLyapunov> LyapunovEquationCandidate(const VectorField& field,
                                                              const Eigen::MatrixXd& Q = {});

/// The autonomous analogue of the paper's V: V(x) = x^T P(x) x with F(x)^T P + P F(x) = -Q,
/// F the model's SDC factorization k (F(x) x = f(x)).
std::unique_ptr<StateDependentLyapunov> SdcLyapunovCandidate(const Model& model, int k,
                                                             const Eigen::MatrixXd& Q = {});

/// Vdot(x) = grad V(x) . g(x) (NaN when either is undefined).
double LyapunovDerivative(const LyapunovCandidate& V, const VectorField& g, const VecRef& x);

}  // namespace etsdre
