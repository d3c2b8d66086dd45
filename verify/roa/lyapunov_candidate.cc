#include "etsdre/verify/roa/lyapunov_candidate.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <stdexcept>

#include "etsdre/synthesis/riccati/lyapunov.h"

namespace etsdre {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

// Exponents are small: repeated multiplication is exact enough and fast.
double EvaluateMonomial(const VecRef& x, const std::vector<int>& e, int d1, int d2) {
  double coef = 1.0;
  double v = 1.0;
  for (int i = 0; i < static_cast<int>(e.size()); ++i) {
    int p = e[i];
    if (i == d1) {
      coef *= p;
      --p;
    }
    if (i == d2) {
      coef *= p;
      --p;
    }
    if (p < 0) return 0.0;
    for (int k = 0; k < p; ++k) v *= x[i];
  }
  return coef * v;
}

std::vector<std::vector<int>> MonomialExponents(int n, int min_degree, int max_degree) {
  std::vector<std::vector<int>> out;
  std::vector<int> e(n, 0);
  for (int deg = min_degree; deg <= max_degree; ++deg) {
    // Compositions of deg into n parts, lexicographically descending.
    std::function<void(int, int)> rec = [&](int i, int left) {
      if (i == n - 1) {
        e[i] = left;
        out.push_back(e);
        return;
      }
      for (int k = left; k >= 0; --k) {
        e[i] = k;
        rec(i + 1, left - k);
      }
    };
    rec(0, deg);
  }
  return out;
}

bool VectorField::Jacobian(const VecRef& x, MatOut J) const {
  const int n = dim();
  Eigen::VectorXd xp = x, gp(n), gm(n);
  for (int j = 0; j < n; ++j) {
    const double h = fd_step * (1.0 + std::abs(x[j]));
    xp[j] = x[j] + h;
    if (!Eval(xp, gp)) return false;
    xp[j] = x[j] - h;
    if (!Eval(xp, gm)) return false;
    xp[j] = x[j];
    J.col(j) = (gp - gm) / (2 * h);
  }
  return true;
}

bool ModelVectorField::Eval(const VecRef& x, VecOut g) const {
  model_.Drift(x, g);
  return g.allFinite();
}

bool ModelVectorField::Jacobian(const VecRef& x, MatOut J) const {
  model_.DriftJacobian(x, J);
  return J.allFinite();
}

void LyapunovCandidate::Gradient(const VecRef& x, VecOut g) const {
  Eigen::VectorXd xp = x;
  for (int j = 0; j < dim(); ++j) {
    const double h = fd_step * (1.0 + std::abs(x[j]));
    xp[j] = x[j] + h;
    const double vp = Value(xp);
    xp[j] = x[j] - h;
    const double vm = Value(xp);
    xp[j] = x[j];
    g[j] = (vp - vm) / (2 * h);
  }
}

void LyapunovCandidate::Hessian(const VecRef& x, MatOut H) const {
  const int n = dim();
  Eigen::VectorXd xp = x, gp(n), gm(n);
  for (int j = 0; j < n; ++j) {
    const double h = 10 * fd_step * (1.0 + std::abs(x[j]));
    xp[j] = x[j] + h;
    Gradient(xp, gp);
    xp[j] = x[j] - h;
    Gradient(xp, gm);
    xp[j] = x[j];
    H.col(j) = (gp - gm) / (2 * h);
  }
  H = (0.5 * (H + H.transpose())).eval();
}

Eigen::MatrixXd LyapunovCandidate::QuadraticPart() const {
  Eigen::MatrixXd H(dim(), dim());
  Hessian(Eigen::VectorXd::Zero(dim()), H);
  return 0.5 * H;
}

PolynomialLyapunov::PolynomialLyapunov(int n, std::vector<PolynomialTerm> terms, std::string kind)
    : n_(n), kind_(std::move(kind)) {
  if (n < 1) throw std::invalid_argument("PolynomialLyapunov: n must be >= 1");
  // Merge equal monomials, check every term.
  std::map<std::vector<int>, double> merged;
  for (const PolynomialTerm& t : terms) {
    if (static_cast<int>(t.exponents.size()) != n)
      throw std::invalid_argument("PolynomialLyapunov: a term has " +
                                  std::to_string(t.exponents.size()) + " exponents, expected " +
                                  std::to_string(n));
    int deg = 0;
    for (int e : t.exponents) {
      if (e < 0) throw std::invalid_argument("PolynomialLyapunov: negative exponent");
      deg += e;
    }
    if (!std::isfinite(t.coefficient))
      throw std::invalid_argument("PolynomialLyapunov: non-finite coefficient");
    if (deg < 2 && t.coefficient != 0)
      throw std::invalid_argument(
          "PolynomialLyapunov: constant and linear terms are not allowed (V(0) = 0, grad V(0) = "
          "0)");
    merged[t.exponents] += t.coefficient;
  }
  quadratic_ = true;
  P_ = Eigen::MatrixXd::Zero(n, n);
  for (const auto& [e, c] : merged) {
    if (c == 0) continue;
    terms_.push_back({c, e});
    int deg = 0;
    std::vector<int> idx;
    for (int i = 0; i < n; ++i) {
      deg += e[i];
      for (int k = 0; k < e[i]; ++k) idx.push_back(i);
    }
    if (deg != 2) {
      quadratic_ = false;
      continue;
    }
    if (idx[0] == idx[1]) {
      P_(idx[0], idx[0]) += c;
    } else {
      P_(idx[0], idx[1]) += 0.5 * c;
      P_(idx[1], idx[0]) += 0.5 * c;
    }
  }
}

std::unique_ptr<PolynomialLyapunov> PolynomialLyapunov::Quadratic(const Eigen::MatrixXd& P,
                                                                  std::string kind) {
  if (P.rows() != P.cols() || P.rows() < 1)
    throw std::invalid_argument("PolynomialLyapunov::Quadratic: P must be square");
  if (!P.allFinite()) throw std::invalid_argument("PolynomialLyapunov::Quadratic: P is not finite");
  const int n = static_cast<int>(P.rows());
  const Eigen::MatrixXd S = 0.5 * (P + P.transpose());
  std::vector<PolynomialTerm> terms;
  for (int i = 0; i < n; ++i)
    for (int j = i; j < n; ++j) {
      std::vector<int> e(n, 0);
      ++e[i];
      ++e[j];
      terms.push_back({i == j ? S(i, i) : 2 * S(i, j), e});
    }
  return std::make_unique<PolynomialLyapunov>(n, std::move(terms), std::move(kind));
}

int PolynomialLyapunov::degree() const {
  int d = 0;
  for (const auto& t : terms_) {
    int s = 0;
    for (int e : t.exponents) s += e;
    d = std::max(d, s);
  }
  return d;
}

double PolynomialLyapunov::Value(const VecRef& x) const {
  if (quadratic_) return x.dot(P_ * x);
  double v = 0;
  for (const auto& t : terms_) v += t.coefficient * EvaluateMonomial(x, t.exponents);
  return v;
}

void PolynomialLyapunov::Gradient(const VecRef& x, VecOut g) const {
  if (quadratic_) {
    g = 2.0 * P_ * x;
    return;
  }
  g.setZero();
  for (const auto& t : terms_)
    for (int i = 0; i < n_; ++i)
      if (t.exponents[i] > 0) g[i] += t.coefficient * EvaluateMonomial(x, t.exponents, i);
}

void PolynomialLyapunov::Hessian(const VecRef& x, MatOut H) const {
  if (quadratic_) {
    H = 2.0 * P_;
    return;
  }
  H.setZero();
  for (const auto& t : terms_)
    for (int i = 0; i < n_; ++i) {
      if (t.exponents[i] == 0) continue;
      for (int j = i; j < n_; ++j) {
        if (t.exponents[j] == 0) continue;
        const double h = t.coefficient * EvaluateMonomial(x, t.exponents, i, j);
        H(i, j) += h;
        if (j != i) H(j, i) += h;
      }
    }
}

LiftedPolynomialLyapunov::LiftedPolynomialLyapunov(int n, std::vector<int> trig,
                                                   PolynomialLyapunov P)
    : n_(n), trig_(std::move(trig)), P_(std::move(P)) {
  if (P_.dim() != n_ + 2 * static_cast<int>(trig_.size()))
    throw std::invalid_argument("LiftedPolynomialLyapunov: P must have n + 2 len(trig) variables");
  for (size_t a = 0; a < trig_.size(); ++a) {
    if (trig_[a] < 0 || trig_[a] >= n_)
      throw std::invalid_argument("LiftedPolynomialLyapunov: trig index out of range");
    for (size_t b = 0; b < a; ++b)
      if (trig_[a] == trig_[b])
        throw std::invalid_argument("LiftedPolynomialLyapunov: repeated trig index");
  }
}

Eigen::VectorXd LiftedPolynomialLyapunov::Lift(const VecRef& x) const {
  const int t = static_cast<int>(trig_.size());
  Eigen::VectorXd z(n_ + 2 * t);
  z.head(n_) = x;
  for (int a = 0; a < t; ++a) {
    const double h = std::sin(0.5 * x[trig_[a]]);
    z[n_ + 2 * a] = std::sin(x[trig_[a]]);
    z[n_ + 2 * a + 1] = 2 * h * h;
  }
  return z;
}

double LiftedPolynomialLyapunov::Value(const VecRef& x) const { return P_.Value(Lift(x)); }

void LiftedPolynomialLyapunov::Gradient(const VecRef& x, VecOut g) const {
  const Eigen::VectorXd z = Lift(x);
  Eigen::VectorXd gz(z.size());
  P_.Gradient(z, gz);
  g = gz.head(n_);
  for (size_t a = 0; a < trig_.size(); ++a) {
    const int j = trig_[a];
    g[j] += gz[n_ + 2 * a] * std::cos(x[j]) + gz[n_ + 2 * a + 1] * std::sin(x[j]);
  }
}

void LiftedPolynomialLyapunov::Hessian(const VecRef& x, MatOut H) const {
  const Eigen::VectorXd z = Lift(x);
  const int m = static_cast<int>(z.size());
  Eigen::VectorXd gz(m);
  Eigen::MatrixXd Hz(m, m);
  P_.Gradient(z, gz);
  P_.Hessian(z, Hz);
  // dz/dx (m x n) and the second derivatives of the trig variables.
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(m, n_);
  D.topRows(n_).setIdentity();
  for (size_t a = 0; a < trig_.size(); ++a) {
    const int j = trig_[a];
    D(n_ + 2 * a, j) = std::cos(x[j]);
    D(n_ + 2 * a + 1, j) = std::sin(x[j]);
  }
  H = D.transpose() * Hz * D;
  for (size_t a = 0; a < trig_.size(); ++a) {
    const int j = trig_[a];
    H(j, j) += -gz[n_ + 2 * a] * std::sin(x[j]) + gz[n_ + 2 * a + 1] * std::cos(x[j]);
  }
}

std::unique_ptr<LyapunovCandidate> CloneFittedCandidate(const LyapunovCandidate& V) {
  if (const auto* p = dynamic_cast<const PolynomialLyapunov*>(&V))
    return std::make_unique<PolynomialLyapunov>(*p);
  if (const auto* l = dynamic_cast<const LiftedPolynomialLyapunov*>(&V))
    return std::make_unique<LiftedPolynomialLyapunov>(*l);
  throw std::invalid_argument("CloneFittedCandidate: not a fitted candidate (" + V.kind() + ")");
}

double StateDependentLyapunov::Value(const VecRef& x) const {
  Eigen::MatrixXd P(n_, n_);
  if (!p_of_x_(x, &P)) return kNaN;
  return x.dot(P * x);
}

Eigen::MatrixXd SolveLyapunovEquation(const Eigen::MatrixXd& A, const Eigen::MatrixXd& Q_in) {
  const int n = static_cast<int>(A.rows());
  if (A.cols() != n || n < 1)
    throw std::invalid_argument("SolveLyapunovEquation: A must be square");
  const Eigen::MatrixXd Q = Q_in.size() ? Q_in : Eigen::MatrixXd::Identity(n, n);
  if (Q.rows() != n || Q.cols() != n)
    throw std::invalid_argument("SolveLyapunovEquation: Q must be " + std::to_string(n) + "x" +
                                std::to_string(n));
  const Eigen::VectorXcd eig = A.eigenvalues();
  const double max_re = eig.real().maxCoeff();
  if (!(max_re < 0))
    throw std::runtime_error("the linearization at the equilibrium is not Hurwitz (max Re(eig) = " +
                             std::to_string(max_re) +
                             "): A^T P + P A = -Q has no positive definite solution");
  LyapunovSolver solver(n);
  Eigen::MatrixXd P(n, n);
  if (!solver.Solve(A, Q, P)) throw std::runtime_error("the Lyapunov equation solve failed");
  return 0.5 * (P + P.transpose());
}

std::unique_ptr<PolynomialLyapunov> LyapunovEquationCandidate(const VectorField& field,
                                                              const Eigen::MatrixXd& Q) {
  const int n = field.dim();
  Eigen::MatrixXd A(n, n);
  if (!field.Jacobian(Eigen::VectorXd::Zero(n), A))
    throw std::runtime_error("the vector field is undefined at the equilibrium");
  return PolynomialLyapunov::Quadratic(SolveLyapunovEquation(A, Q), "lyapunov_equation");
}

std::unique_ptr<StateDependentLyapunov> SdcLyapunovCandidate(const Model& model, int k,
                                                             const Eigen::MatrixXd& Q_in) {
  const int n = model.num_states();
  if (k < 0 || k >= model.num_factorizations())
    throw std::invalid_argument("SdcLyapunovCandidate: bad factorization index");
  const Eigen::MatrixXd Q = Q_in.size() ? Q_in : Eigen::MatrixXd::Identity(n, n);
  auto solver = std::make_shared<LyapunovSolver>(n);
  auto p_of_x = [&model, k, Q, solver, n](const VecRef& x, Eigen::MatrixXd* P) {
    Eigen::MatrixXd F(n, n);
    model.Sdc(k, x, F);
    if (!(F.eigenvalues().real().maxCoeff() < 0)) return false;
    if (!solver->Solve(F, Q, *P)) return false;
    return true;
  };
  return std::make_unique<StateDependentLyapunov>(n, p_of_x, "sdc_lyapunov");
}

double LyapunovDerivative(const LyapunovCandidate& V, const VectorField& g, const VecRef& x) {
  const int n = V.dim();
  Eigen::VectorXd grad(n), gx(n);
  if (!g.Eval(x, gx)) return kNaN;
  V.Gradient(x, grad);
  return grad.dot(gx);
}

}  // namespace etsdre
