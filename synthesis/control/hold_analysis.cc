#include "etsdre/synthesis/control/hold_analysis.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>
#include <unsupported/Eigen/MatrixFunctions>

#include "etsdre/synthesis/riccati/gamma_star.h"
#include "etsdre/synthesis/riccati/tracking_riccati.h"

namespace etsdre {

const char* ToString(HoldStatus s) {
  switch (s) {
    case HoldStatus::kOk:
      return "ok";
    case HoldStatus::kInvalidInput:
      return "invalid_input";
    case HoldStatus::kNoConvergence:
      return "no_convergence";
    case HoldStatus::kInfeasible:
      return "infeasible";
    case HoldStatus::kTruncated:
      return "truncated";
  }
  return "unknown";
}

namespace {

bool Fail(std::string* error, const std::string& m) {
  if (error) *error = m;
  return false;
}

/// f(x) + b1(x) u + b2(x) d.
Eigen::VectorXd TrimResidual(const Model& model, const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                             const Eigen::VectorXd& d) {
  const int n = model.num_states();
  Eigen::VectorXd r(n);
  Eigen::MatrixXd b1(n, model.num_inputs()), b2(n, model.num_disturbances());
  Eigen::VectorXd w = d.size() > 0 ? d : Eigen::VectorXd::Zero(0);
  model.Dynamics(x, u, w, r, b1, b2);
  return r;
}

/// d/dx [f(x) + b1(x) u + b2(x) d]: df/dx from the model, the rest by central differences.
Eigen::MatrixXd TrimJacobian(const Model& model, const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                             const Eigen::VectorXd& d, double step) {
  const int n = model.num_states();
  Eigen::MatrixXd J(n, n);
  model.DriftJacobian(x, J);
  Eigen::VectorXd f0(n), f1(n);
  const Eigen::VectorXd zero_u = Eigen::VectorXd::Zero(model.num_inputs());
  Eigen::VectorXd xp = x, xm = x;
  for (int j = 0; j < n; ++j) {
    const double h = step * std::max(1.0, std::abs(x(j)));
    xp(j) = x(j) + h;
    xm(j) = x(j) - h;
    // Input and disturbance terms only: the drift cancels in the difference of the differences.
    const Eigen::VectorXd dp = TrimResidual(model, xp, u, d) - TrimResidual(model, xp, zero_u, {});
    const Eigen::VectorXd dm = TrimResidual(model, xm, u, d) - TrimResidual(model, xm, zero_u, {});
    J.col(j) += (dp - dm) / (2 * h);
    xp(j) = xm(j) = x(j);
  }
  return J;
}

Eigen::VectorXcd SortedEigenvalues(const Eigen::MatrixXd& M) {
  Eigen::EigenSolver<Eigen::MatrixXd> es(M, false);
  Eigen::VectorXcd ev = es.eigenvalues();
  std::sort(ev.data(), ev.data() + ev.size(),
            [](const std::complex<double>& a, const std::complex<double>& b) {
              return a.real() != b.real() ? a.real() > b.real() : a.imag() > b.imag();
            });
  return ev;
}

bool CheckTrimInputs(const Model& model, const std::vector<int>& fixed, const VecRef& values,
                     const VecRef& xg, const VecRef& ug, const VecRef& d, std::string* error) {
  const int n = model.num_states();
  if (xg.size() != n) return Fail(error, "x_guess: expected " + std::to_string(n) + " entries");
  if (ug.size() != model.num_inputs()) return Fail(error, "u_guess: wrong size");
  if (d.size() != 0 && d.size() != model.num_disturbances()) return Fail(error, "d: wrong size");
  if (values.size() != static_cast<int>(fixed.size()))
    return Fail(error, "fixed_values: one value per fixed state expected");
  for (int i : fixed)
    if (i < 0 || i >= n) return Fail(error, "fixed_states: index out of range");
  if (!xg.allFinite() || !ug.allFinite() || !values.allFinite() || !d.allFinite())
    return Fail(error, "non-finite input");
  return true;
}

/// The linearization, eigenvalues and convergence status at the final (x, u) of a Newton run.
void FinishTrim(const Model& model, const Eigen::VectorXd& d, const TrimOptions& options,
                TrimResult* res) {
  res->J = TrimJacobian(model, res->x, res->u, d, options.difference_step);
  res->b1.resize(model.num_states(), model.num_inputs());
  model.InputMatrix(res->x, res->b1);
  res->open_loop_eigenvalues = SortedEigenvalues(res->J);
  if (!(res->residual_norm <= options.tolerance)) {
    res->status = HoldStatus::kNoConvergence;
    std::ostringstream os;
    os << "Newton stopped after " << res->iterations << " steps at residual " << res->residual_norm;
    res->message = os.str();
  }
}

}  // namespace

bool TrimOptions::IsValid(std::string* error) const {
  if (!(tolerance > 0)) return Fail(error, "tolerance: expected a positive number");
  if (max_iterations < 1) return Fail(error, "max_iterations: expected >= 1");
  if (!(difference_step > 0 && difference_step < 1))
    return Fail(error, "difference_step: expected a number in (0, 1)");
  return true;
}

TrimResult FindTrim(const Model& model, const std::vector<int>& fixed_states,
                    const VecRef& fixed_values, const VecRef& x_guess, const VecRef& u_guess,
                    const VecRef& d_in, const TrimOptions& options) {
  TrimResult res;
  std::string error;
  if (!options.IsValid(&error) ||
      !CheckTrimInputs(model, fixed_states, fixed_values, x_guess, u_guess, d_in, &error)) {
    res.status = HoldStatus::kInvalidInput;
    res.message = error;
    return res;
  }
  const int n = model.num_states(), m = model.num_inputs();
  res.x = x_guess;
  res.u = u_guess;
  const Eigen::VectorXd d = d_in;
  for (size_t i = 0; i < fixed_states.size(); ++i) res.x(fixed_states[i]) = fixed_values(i);
  for (int j = 0; j < n; ++j)
    if (std::find(fixed_states.begin(), fixed_states.end(), j) == fixed_states.end())
      res.free_states.push_back(j);
  const int nf = static_cast<int>(res.free_states.size());
  Eigen::MatrixXd b1(n, m), jac(n, nf + m);
  res.residual = TrimResidual(model, res.x, res.u, d);
  for (res.iterations = 0; res.iterations < options.max_iterations; ++res.iterations) {
    if (res.residual.lpNorm<Eigen::Infinity>() <= options.tolerance) break;
    const Eigen::MatrixXd J = TrimJacobian(model, res.x, res.u, d, options.difference_step);
    model.InputMatrix(res.x, b1);
    for (int c = 0; c < nf; ++c) jac.col(c) = J.col(res.free_states[c]);
    jac.rightCols(m) = b1;
    const Eigen::VectorXd step = jac.completeOrthogonalDecomposition().solve(-res.residual);
    // Backtracking: halve the step while the residual grows (at most 20 times).
    double lambda = 1;
    for (int h = 0; h < 20; ++h, lambda /= 2) {
      Eigen::VectorXd x = res.x, u = res.u + lambda * step.tail(m);
      for (int c = 0; c < nf; ++c) x(res.free_states[c]) += lambda * step(c);
      const Eigen::VectorXd r = TrimResidual(model, x, u, d);
      if (r.allFinite() &&
          (r.lpNorm<Eigen::Infinity>() < res.residual.lpNorm<Eigen::Infinity>() || h == 19)) {
        res.x = x;
        res.u = u;
        res.residual = r;
        break;
      }
    }
  }
  res.residual_norm = res.residual.lpNorm<Eigen::Infinity>();
  FinishTrim(model, d, options, &res);
  return res;
}

void AugmentedLinearization(const TrimResult& trim, Eigen::MatrixXd* A, Eigen::MatrixXd* B) {
  const int n = static_cast<int>(trim.J.rows()), m = static_cast<int>(trim.b1.cols());
  A->setZero(n + m, n + m);
  A->topLeftCorner(n, n) = trim.J;
  A->topRightCorner(n, m) = trim.b1;
  B->setZero(n + m, m);
  B->bottomRows(m).setIdentity();
}

namespace {

/// K1, K2 and the candidate from the solver's P11, P12.
void FillGain(const TrackingForm& form, const TrackingRiccatiSolver& solver,
              const Eigen::MatrixXd& R, const VecRef& x, const VecRef& u, const VecRef& zd,
              GainResult* g) {
  const Eigen::MatrixXd Rinv = R.llt().solve(Eigen::MatrixXd::Identity(R.rows(), R.cols()));
  g->K = Rinv * form.B1a().transpose() * solver.P11();
  g->K2 = Rinv * form.B1a().transpose() * solver.P12();
  Eigen::VectorXd xi(form.na());
  xi.head(x.size()) = x;
  if (form.augmented()) xi.tail(u.size()) = u;
  g->candidate = -g->K * (xi - form.Hd() * zd) - g->K2 * zd;
}

}  // namespace

GainResult SdreGainAt(TrackingForm& form, const Eigen::MatrixXd& Qa, const Eigen::MatrixXd& R,
                      double gamma, const VecRef& x, const VecRef& u, const VecRef& zd,
                      double gamma_margin) {
  GainResult g;
  if (Qa.rows() != form.na() || Qa.cols() != form.na() || R.rows() != form.m() ||
      R.cols() != form.m() || zd.size() != form.nd() || !(gamma > 0)) {
    g.status = HoldStatus::kInvalidInput;
    g.message = "SdreGainAt: wrong sizes of Qa, R or zd, or gamma <= 0";
    return g;
  }
  form.Evaluate(x, u);
  TrackingRiccatiSolver solver(form.na(), form.nd(), form.m(), form.q());
  auto solve = [&](double gm) {
    return solver.Solve(form.Aa(), form.Aad(), form.Ad(), form.B1a(), form.B2a(), Qa, R, gm);
  };
  g.gamma = gamma;
  GameRiccatiSummary s = solve(gamma);
  g.riccati_status = s.status;
  if (!s.ok() && gamma_margin > 0) {
    const GammaStarResult gs = FindGammaStar(form.Aa(), form.Aad(), form.Ad(), form.B1a(),
                                             form.B2a(), Qa, R, {}, {}, gamma);
    if (gs.found) {
      g.gamma = (1 + gamma_margin) * gs.gamma_star;
      g.raised_gamma = true;
      solver.ResetWarmStart();
      s = solve(g.gamma);
    }
  }
  if (!s.ok()) {
    g.status = HoldStatus::kInfeasible;
    g.message = "no admissible Riccati solution at the point: " + s.BriefReport();
    return g;
  }
  FillGain(form, solver, R, x, u, zd, &g);
  return g;
}

GainResult SdreLawLinearization(TrackingForm& form, const Eigen::MatrixXd& Qa,
                                const Eigen::MatrixXd& R, double gamma, const VecRef& x,
                                const VecRef& u, const VecRef& zd, double step) {
  GainResult g = SdreGainAt(form, Qa, R, gamma, x, u, zd, 0);
  if (!g.ok()) return g;
  if (!form.augmented()) {
    g.status = HoldStatus::kInvalidInput;
    g.message = "SdreLawLinearization: the tracking form must be input-augmented";
    return g;
  }
  const int n = static_cast<int>(x.size()), na = form.na();
  Eigen::VectorXd xi(na);
  xi << x, u;
  Eigen::MatrixXd K(form.m(), na);
  for (int j = 0; j < na; ++j) {
    const double h = step * std::max(1.0, std::abs(xi(j)));
    Eigen::VectorXd side[2];
    for (int s = 0; s < 2; ++s) {
      Eigen::VectorXd p = xi;
      p(j) += s == 0 ? h : -h;
      const GainResult gp = SdreGainAt(form, Qa, R, gamma, p.head(n), p.tail(na - n), zd, 0);
      if (!gp.ok()) return gp;
      side[s] = gp.candidate;
    }
    K.col(j) = -(side[0] - side[1]) / (2 * h);
  }
  form.Evaluate(x, u);  // leave the form at the point
  g.K = K;
  g.K2.resize(0, 0);
  return g;
}

TrimResult FindSdreEquilibrium(TrackingForm& form, const Eigen::MatrixXd& Qa,
                               const Eigen::MatrixXd& R, double gamma, const VecRef& zd,
                               const VecRef& x_guess, const VecRef& u_guess, const VecRef& d_in,
                               const TrimOptions& options) {
  const Model& model = form.model();
  TrimResult res;
  std::string error;
  if (!options.IsValid(&error) ||
      !CheckTrimInputs(model, {}, Eigen::VectorXd(), x_guess, u_guess, d_in, &error) ||
      !form.augmented()) {
    res.status = HoldStatus::kInvalidInput;
    res.message = error.empty() ? "FindSdreEquilibrium: the form must be input-augmented" : error;
    return res;
  }
  const int n = model.num_states(), m = model.num_inputs();
  const Eigen::VectorXd d = d_in;
  res.x = x_guess;
  res.u = u_guess;
  for (int j = 0; j < n; ++j) res.free_states.push_back(j);
  Eigen::VectorXd r(n + m);
  for (res.iterations = 0;; ++res.iterations) {
    const GainResult g =
        SdreLawLinearization(form, Qa, R, gamma, res.x, res.u, zd, options.difference_step);
    if (!g.ok()) {
      res.status = g.status;
      res.message = g.message;
      return res;
    }
    r << TrimResidual(model, res.x, res.u, d), g.candidate;
    if (r.lpNorm<Eigen::Infinity>() <= options.tolerance ||
        res.iterations == options.max_iterations)
      break;
    Eigen::MatrixXd jac(n + m, n + m), b1(n, m);
    model.InputMatrix(res.x, b1);
    jac << TrimJacobian(model, res.x, res.u, d, options.difference_step), b1, -g.K;
    const Eigen::VectorXd step = jac.completeOrthogonalDecomposition().solve(-r);
    res.x += step.head(n);
    res.u += step.tail(m);
  }
  res.residual = r;
  res.residual_norm = r.lpNorm<Eigen::Infinity>();
  FinishTrim(model, d, options, &res);
  return res;
}

namespace {

/// e^{[[A, B], [0, 0]] t}: its top blocks are e^{A t} and (int_0^t e^{A s} ds) B.
Eigen::MatrixXd VanLoanExponential(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double t) {
  const int n = static_cast<int>(A.rows()), m = static_cast<int>(B.cols());
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n + m, n + m);
  M.topLeftCorner(n, n) = A * t;
  M.topRightCorner(n, m) = B * t;
  return M.exp();
}

}  // namespace

void HeldExponentials(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double t,
                      Eigen::MatrixXd* Phi, Eigen::MatrixXd* Gamma) {
  const int n = static_cast<int>(A.rows()), m = static_cast<int>(B.cols());
  const Eigen::MatrixXd E = VanLoanExponential(A, B, t);
  if (Phi) *Phi = E.topLeftCorner(n, n);
  if (Gamma) *Gamma = E.topRightCorner(n, m);
}

namespace {

// The sums and squarings of HeldInputResponse in the given matrices: fixed-size ones for the
// dimensions of the shipped models (Eigen unrolls the tiny products) or the caller's dynamic work
// matrices. The products are coefficient-based (lazyProduct), which sum over the inner index in
// the same order at either size.
template <class MatA, class MatC, class MatE, class MatG>
void HeldResponseSums(const MatA& A, const Eigen::MatrixXd& B, double h, double a, int s,
                      MatC& term, MatC& next, MatE& E, MatE& EE, MatG& G, MatG& EG) {
  const Eigen::Index n = A.rows(), m = B.cols();
  constexpr double kTailBound = 0x1p-55;
  // term_k = [(A h)^k, (A h)^(k-1) B h] / k!; sum in E (the E - I part) and G.
  term.resize(n, n + m);
  term.leftCols(n) = h * A;
  term.rightCols(m) = h * B;
  E = term.leftCols(n);
  G = term.rightCols(m);
  double c = a;  // a^k / k!, the bound on ||(A h)^k|| / k!
  for (int k = 2;; ++k) {
    // Tail after term k - 1: a^(k-1) / k! / (1 - a/(k+1)) (both blocks).
    if (c / k / (1 - a / (k + 1)) <= kTailBound) break;
    next.noalias() = A.lazyProduct(term);  // coefficient-wise: these are tiny products
    term.noalias() = (h / k) * next;
    E += term.leftCols(n);
    G += term.rightCols(m);
    c *= a / k;
  }
  E.diagonal().array() += 1.0;
  for (int i = 0; i < s; ++i) {
    EG.noalias() = E.lazyProduct(G);
    G += EG;
    EE.noalias() = E.lazyProduct(E);
    E = EE;
  }
}

}  // namespace

bool HeldInputResponse(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double t,
                       Eigen::MatrixXd& Gamma, HeldResponseWork& w) {
  const double norm = std::abs(t) * A.cwiseAbs().colwise().sum().maxCoeff();
  if (!std::isfinite(norm) || !B.allFinite() || norm > 0x1p20) return false;
  int s = 0;
  double a = norm;
  while (a > 0.5) {
    a *= 0.5;
    ++s;
  }
  const double h = std::ldexp(t, -s);
  if (A.rows() == 4 && B.cols() == 2) {  // the ROV: 4 states, 2 disturbance channels
    const Eigen::Matrix4d A4 = A;
    Eigen::Matrix<double, 4, 6> term, next;
    Eigen::Matrix4d E, EE;
    Eigen::Matrix<double, 4, 2> G, EG;
    HeldResponseSums(A4, B, h, a, s, term, next, E, EE, G, EG);
    Gamma = G;
  } else {
    HeldResponseSums(A, B, h, a, s, w.term, w.next, w.E, w.EE, w.G, w.EG);
    Gamma = w.G;
  }
  return true;
}

Eigen::MatrixXd HeldTransition(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                               const Eigen::MatrixXd& K, double t) {
  const int n = static_cast<int>(A.rows()), m = static_cast<int>(B.cols());
  const Eigen::MatrixXd E = VanLoanExponential(A, B, t);
  return E.topLeftCorner(n, n) - E.topRightCorner(n, m) * K;
}

double SpectralRadius(const Eigen::MatrixXd& M) {
  if (M.size() == 0) return 0;
  Eigen::EigenSolver<Eigen::MatrixXd> es(M, false);
  return es.eigenvalues().cwiseAbs().maxCoeff();
}

bool HoldBoundOptions::IsValid(std::string* error) const {
  if (!(sampling_time > 0) || !std::isfinite(sampling_time))
    return Fail(error, "sampling_time: expected a positive number");
  if (max_spacing < 1) return Fail(error, "max_spacing: expected >= 1");
  if (max_period < 1) return Fail(error, "max_period: expected >= 1");
  if (max_blocks < 0) return Fail(error, "max_blocks: expected >= 0 (0: no limit)");
  if (!(contraction_margin >= 0 && contraction_margin < 1))
    return Fail(error, "contraction_margin: expected a number in [0, 1)");
  if (max_leaves < 1) return Fail(error, "max_leaves: expected >= 1");
  return true;
}

namespace {

/// Depth-first search over the necklaces of one (m, L) (see the header).
class PatternSearch {
 public:
  PatternSearch(const std::vector<Eigen::MatrixXd>& Phi, const HoldBoundOptions& o, int m_max)
      : phi_(Phi), o_(o), n_(static_cast<int>(Phi[0].rows())), kmax_(o.max_spacing), es_(n_) {
    log_det_.resize(kmax_ + 1);
    for (int k = 1; k <= kmax_; ++k) log_det_[k] = std::log(std::abs(Phi[k - 1].determinant()));
    // D[r][R]: min over compositions of R into r parts in [1, kmax] of sum log|det Phi_k|.
    const double inf = std::numeric_limits<double>::infinity();
    D_.assign(m_max + 1, std::vector<double>(o.max_period + 1, inf));
    D_[0][0] = 0;
    for (int r = 1; r <= m_max; ++r)
      for (int R = r; R <= o.max_period; ++R)
        for (int k = 1; k <= std::min(kmax_, R - r + 1); ++k)
          D_[r][R] = std::min(D_[r][R], D_[r - 1][R - k] + log_det_[k]);
    threshold_ = n_ * std::log(1 - o.contraction_margin);
    stack_.assign(m_max + 1, Eigen::MatrixXd::Identity(n_, n_));
  }

  /// Visits every necklace of L into m parts; false when the leaf budget ran out.
  bool Run(int m, int L) {
    m_ = m;
    seq_.assign(m, 0);
    const int k_hi = std::min(kmax_, L - (m - 1)), k_lo = (L + m - 1) / m;
    for (int k1 = k_hi; k1 >= k_lo; --k1) {
      if (!Visit(0, k1, L, 0.0, k1)) return false;
    }
    return true;
  }

  long long leaves = 0, pruned = 0;
  HoldPattern best, closest;  // of the current rate group / of every non-contracting leaf

 private:
  /// Places part k at depth j; `remaining` is L minus the parts before j.
  bool Visit(int j, int k, int remaining, double log_det, int k1) {
    seq_[j] = k;
    stack_[j + 1].noalias() = phi_[k - 1] * stack_[j];
    log_det += log_det_[k];
    remaining -= k;
    const int r = m_ - j - 1;
    if (r == 0) return Leaf();
    if (log_det + D_[r][remaining] >= threshold_) {
      ++pruned;
      return true;
    }
    for (int kn = std::min(k1, remaining - (r - 1)); kn >= 1; --kn) {
      if (remaining - kn > (r - 1) * k1) break;
      if (!Visit(j + 1, kn, remaining, log_det, k1)) return false;
    }
    return true;
  }

  /// True if seq_ is the lexicographically largest of its rotations and not a power.
  bool Canonical() const {
    for (int s = 1; s < m_; ++s) {
      int c = 0;
      for (int i = 0; i < m_ && c == 0; ++i) c = seq_[(i + s) % m_] - seq_[i];
      if (c >= 0) return false;  // a larger rotation, or equal (a power of a shorter pattern)
    }
    return true;
  }

  bool Leaf() {
    if (!Canonical()) return true;
    if (++leaves > o_.max_leaves) return false;
    es_.compute(stack_[m_], false);
    const double rho = es_.eigenvalues().cwiseAbs().maxCoeff();
    HoldPattern& slot = rho < 1 - o_.contraction_margin ? best : closest;
    if (!(slot.spectral_radius <= rho)) {
      slot.spacings = seq_;
      slot.spectral_radius = rho;
      slot.rate = static_cast<double>(m_) / std::accumulate(seq_.begin(), seq_.end(), 0);
    }
    return true;
  }

  const std::vector<Eigen::MatrixXd>& phi_;
  const HoldBoundOptions& o_;
  int n_, kmax_, m_ = 0;
  Eigen::EigenSolver<Eigen::MatrixXd> es_;
  std::vector<double> log_det_;
  std::vector<std::vector<double>> D_;
  double threshold_ = 0;
  std::vector<Eigen::MatrixXd> stack_;
  std::vector<int> seq_;
};

/// Every (m, L) of the class, sorted by rate m / L (then L), grouped by equal rate.
std::vector<std::vector<std::pair<int, int>>> RateGroups(int m_max, const HoldBoundOptions& o) {
  std::vector<std::pair<int, int>> all;
  for (int L = 1; L <= o.max_period; ++L)
    for (int m = 1; m <= std::min(L, m_max); ++m)
      if (L <= static_cast<long long>(m) * o.max_spacing) all.emplace_back(m, L);
  std::sort(all.begin(), all.end(), [](auto a, auto b) {
    const long long l = 1LL * a.first * b.second, r = 1LL * b.first * a.second;
    return l != r ? l < r : a.second < b.second;
  });
  std::vector<std::vector<std::pair<int, int>>> groups;
  for (const auto& p : all) {
    if (groups.empty() ||
        1LL * groups.back()[0].first * p.second != 1LL * p.first * groups.back()[0].second)
      groups.emplace_back();
    groups.back().push_back(p);
  }
  return groups;
}

std::string DescribePattern(const HoldPattern& p) {
  std::ostringstream os;
  os << "(";
  for (size_t i = 0; i < p.spacings.size(); ++i) os << (i ? ", " : "") << p.spacings[i];
  os << ") rate " << p.rate << " rho " << p.spectral_radius;
  return os.str();
}

}  // namespace

HoldBoundResult FindHoldBound(const std::vector<Eigen::MatrixXd>& Phi,
                              const HoldBoundOptions& options) {
  HoldBoundResult res;
  std::string error;
  if (!options.IsValid(&error) || static_cast<int>(Phi.size()) != options.max_spacing ||
      Phi[0].rows() != Phi[0].cols() || Phi[0].size() == 0) {
    res.status = HoldStatus::kInvalidInput;
    res.message = error.empty() ? "Phi: expected max_spacing square matrices" : error;
    return res;
  }
  for (const auto& P : Phi) {
    if (P.rows() != Phi[0].rows() || P.cols() != Phi[0].cols() || !P.allFinite()) {
      res.status = HoldStatus::kInvalidInput;
      res.message = "Phi: matrices of different sizes or non-finite entries";
      return res;
    }
    res.rho_single.push_back(SpectralRadius(P));
  }
  const int m_max = options.max_blocks > 0 ? std::min(options.max_blocks, options.max_period)
                                           : options.max_period;
  PatternSearch search(Phi, options, m_max);
  HoldPattern closest_below;  // over the groups below the bound only
  for (const auto& group : RateGroups(m_max, options)) {
    for (const auto& [m, L] : group) {
      if (!search.Run(m, L)) {
        res.status = HoldStatus::kTruncated;
        res.message = "max_leaves reached: the search is incomplete, nothing is proven";
        break;
      }
    }
    if (res.status == HoldStatus::kTruncated || !search.best.spacings.empty()) break;
    closest_below = search.closest;
  }
  res.leaves = std::min(search.leaves, options.max_leaves);
  res.pruned = search.pruned;
  res.found = !search.best.spacings.empty();
  res.best = search.best;
  res.closest_below = closest_below;
  res.proven = res.status == HoldStatus::kOk;
  if (res.status == HoldStatus::kOk)
    res.message = res.found ? "lowest contracting pattern " + DescribePattern(res.best)
                            : "no pattern of the class contracts";
  return res;
}

HoldBoundResult FindHoldBound(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                              const Eigen::MatrixXd& K, const HoldBoundOptions& options) {
  std::string error;
  if (!options.IsValid(&error) || A.rows() != A.cols() || B.rows() != A.rows() ||
      K.rows() != B.cols() || K.cols() != A.rows()) {
    HoldBoundResult res;
    res.status = HoldStatus::kInvalidInput;
    res.message = error.empty() ? "A, B, K: inconsistent sizes" : error;
    return res;
  }
  std::vector<Eigen::MatrixXd> Phi;
  for (int k = 1; k <= options.max_spacing; ++k)
    Phi.push_back(HeldTransition(A, B, K, k * options.sampling_time));
  return FindHoldBound(Phi, options);
}

}  // namespace etsdre
