#include "etsdre/synthesis/riccati/internal/riccati_internal.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstddef>
#include <cstdio>
#include <limits>
#include <vector>

extern "C" {
void dgees_(const char* jobvs, const char* sort, int (*select)(const double*, const double*),
            const int* n, double* a, const int* lda, int* sdim, double* wr, double* wi, double* vs,
            const int* ldvs, double* work, const int* lwork, int* bwork, int* info, std::size_t,
            std::size_t);
void dtrsen_(const char* job, const char* compq, const int* select, const int* n, double* t,
             const int* ldt, double* q, const int* ldq, double* wr, double* wi, int* m, double* s,
             double* sep, double* work, const int* lwork, int* iwork, const int* liwork, int* info,
             std::size_t, std::size_t);
}

namespace etsdre::internal {

std::string Format(const char* fmt, ...) {
  char buf[512];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  return buf;
}

CandidateChecker::CandidateChecker(int n) { Resize(n); }

void CandidateChecker::Resize(int n) {
  closed_loop.resize(n, n);
  AtP_.resize(n, n);
  GP_.resize(n, n);
  PGP_.resize(n, n);
  res_.resize(n, n);
  // Computed once on I rather than assigned from RealSchur(n) / SelfAdjointEigenSolver(n): a
  // solver that has not computed leaves its info() unset, and copying it reads that
  // uninitialized enum (UBSan: invalid load of ComputationInfo). Storage is sized for n.
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(std::max(n, 1), std::max(n, 1));
  schur_.compute(I, /*computeU=*/false);
  eig_.compute(I, Eigen::EigenvaluesOnly);
}

double CandidateChecker::RelativeResidual(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                          const Eigen::Ref<const Eigen::MatrixXd>& G,
                                          const Eigen::Ref<const Eigen::MatrixXd>& Q,
                                          const Eigen::Ref<const Eigen::MatrixXd>& P, int rows) {
  AtP_.noalias() = A.transpose() * P;
  for (Eigen::Index j = 0; j < AtP_.cols(); ++j)  // A^T P + P A = A^T P + (A^T P)^T, in place
    for (Eigen::Index i = 0; i <= j; ++i) AtP_(i, j) = AtP_(j, i) = AtP_(i, j) + AtP_(j, i);
  GP_.noalias() = G * P;
  PGP_.noalias() = P * GP_;
  res_ = AtP_ - PGP_ + Q;
  const double den = Q.topRows(rows).norm() + AtP_.topRows(rows).norm() + PGP_.topRows(rows).norm();
  const double num = res_.topRows(rows).norm();
  return den > 0 ? num / den : num;
}

double CandidateChecker::MaxRealEigenvalue(const Eigen::Ref<const Eigen::MatrixXd>& M) {
  const Eigen::Index n = M.rows();
  if (n == 0) return -std::numeric_limits<double>::infinity();
  schur_.compute(M, /*computeU=*/false);
  if (schur_.info() != Eigen::Success) return std::numeric_limits<double>::quiet_NaN();
  const Eigen::MatrixXd& T = schur_.matrixT();
  double best = -std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < n; ++i) {
    if (i + 1 < n && T(i + 1, i) != 0.0) {  // 2 x 2 block: a complex pair with Re = trace / 2
      best = std::max(best, 0.5 * (T(i, i) + T(i + 1, i + 1)));
      ++i;
    } else {
      best = std::max(best, T(i, i));
    }
  }
  return best;
}

double CandidateChecker::MinEigenvalue(const Eigen::Ref<const Eigen::MatrixXd>& P) {
  if (P.rows() == 0) return 0;
  eig_.compute(P, Eigen::EigenvaluesOnly);
  if (eig_.info() != Eigen::Success) return std::numeric_limits<double>::quiet_NaN();
  return eig_.eigenvalues()(0);
}

RiccatiStatus Judge(const CandidateMetrics& m, bool has_b2, const RiccatiCheckOptions& o,
                    std::string* message) {
  if (!m.finite || std::isnan(m.residual_rel) || std::isnan(m.max_real) || std::isnan(m.min_eig)) {
    *message = "the computed P has non-finite entries or an eigenvalue iteration failed";
    return RiccatiStatus::kIllConditioned;
  }
  if (!(m.residual_rel <= o.max_residual_rel)) {
    *message = Format("relative residual %.3e exceeds max_residual_rel = %.3e", m.residual_rel,
                      o.max_residual_rel);
    return RiccatiStatus::kResidualTooLarge;
  }
  if (!(m.max_real < -o.hurwitz_tolerance * std::max(1.0, m.closed_loop_norm))) {
    *message =
        Format("the computed P is not stabilizing: max Re(lambda(A - G P)) = %.6e", m.max_real);
    return RiccatiStatus::kIllConditioned;
  }
  if (has_b2 && !(m.min_eig >= -o.psd_tolerance * std::max(1.0, m.p_norm))) {
    *message = Format(
        "the stabilizing solution is indefinite (lambda_min(P) = %.6e): gamma is below gamma*",
        m.min_eig);
    return RiccatiStatus::kIndefinite;
  }
  return RiccatiStatus::kOk;
}

CandidateMetrics Evaluate(CandidateChecker* checker, const Eigen::Ref<const Eigen::MatrixXd>& A,
                          const Eigen::Ref<const Eigen::MatrixXd>& G,
                          const Eigen::Ref<const Eigen::MatrixXd>& Q,
                          const Eigen::Ref<const Eigen::MatrixXd>& P) {
  CandidateMetrics m;
  m.finite = P.allFinite();
  if (!m.finite) return m;
  const int n = static_cast<int>(P.rows());
  m.residual_rel = checker->RelativeResidual(A, G, Q, P, n);
  checker->closed_loop.noalias() = -G * P;
  checker->closed_loop += A;
  m.closed_loop_norm = checker->closed_loop.norm();
  m.max_real = checker->MaxRealEigenvalue(checker->closed_loop);
  m.min_eig = checker->MinEigenvalue(P);
  m.p_norm = P.norm();
  return m;
}

void ApplyVerdict(const CandidateMetrics& m, bool has_b2, const RiccatiCheckOptions& o,
                  GameRiccatiSummary* s) {
  s->residual_rel = m.residual_rel;
  s->max_real_closed_loop = m.max_real;
  s->min_eig_P = m.min_eig;
  s->status = Judge(m, has_b2, o, &s->message);
  if (s->ok()) s->message = "ok";
}

const char* NewtonKleinman::ToString(Outcome o) {
  switch (o) {
    case Outcome::kConverged:
      return "converged";
    case Outcome::kSingular:
      return "singular Lyapunov equation (A - G P_k has lambda_i + lambda_j = 0)";
    case Outcome::kNonFinite:
      return "non-finite iterate";
    case Outcome::kMaxIterations:
      return "no convergence within max_newton_iterations";
    case Outcome::kNoContraction:
      return "the Newton steps stopped contracting (no nearby solution)";
  }
  return "?";
}

NewtonKleinman::NewtonKleinman(int n, const LinearMatrixEquationOptions& o) : lyap_(0, o) {
  Resize(n);
}

void NewtonKleinman::Resize(int n) {
  Ak_.resize(n, n);
  GP_.resize(n, n);
  C_.resize(n, n);
  X_.resize(n, n);
  lyap_.Resize(n);
}

NewtonKleinman::Outcome NewtonKleinman::Run(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                            const Eigen::Ref<const Eigen::MatrixXd>& G,
                                            const Eigen::Ref<const Eigen::MatrixXd>& Q,
                                            int max_iterations, double step_tolerance,
                                            Eigen::Ref<Eigen::MatrixXd> P, int* iterations) {
  *iterations = 0;
  // Near a solution Newton's steps shrink quadratically; once past the first few steps, a step
  // that is not at most half the previous one means the iteration is not converging (typically:
  // no admissible solution at this gamma) and the caller's fallback should take over at once.
  double previous_step = std::numeric_limits<double>::infinity();
  for (int k = 1; k <= max_iterations; ++k) {
    *iterations = k;
    GP_.noalias() = G * P;
    Ak_ = A - GP_;           // A_k = A - G P_k
    C_.noalias() = P * GP_;  // Q + P_k G P_k
    C_ += Q;
    if (!lyap_.Solve(Ak_, C_, X_)) return Outcome::kSingular;
    if (!X_.allFinite()) return Outcome::kNonFinite;
    const double step = (X_ - P).norm();
    P = X_;
    if (step <= step_tolerance * X_.norm()) return Outcome::kConverged;
    if (k >= 4 && step > 0.5 * previous_step) return Outcome::kNoContraction;
    previous_step = step;
  }
  return Outcome::kMaxIterations;
}

template <int N>
WarmRiccatiIterationT<N>::WarmRiccatiIterationT(int n, const LinearMatrixEquationOptions& o)
    : lyap_(n, o) {
  Resize(n);
}

template <int N>
void WarmRiccatiIterationT<N>::Resize(int n) {
  if constexpr (kFixed) n = N;
  for (Mat* M : {&Acl_, &GP_, &S_, &PGP_, &Res_, &D_, &certificate_, &q_}) M->setZero(n, n);
  identity_.setIdentity(n, n);
  g_diagonal_.setZero(n);
  g_support_.setZero(n);
  g_support_size_ = -1;
  lyap_.Resize(n);
  Invalidate();
}

template <int N>
auto WarmRiccatiIterationT<N>::LyapunovCertificate() -> const Mat* {
  if (!factor_valid_) return nullptr;
  if (certificate_state_ == 0) {
    certificate_state_ = -1;
    if (lyap_.SolveFactored(identity_, certificate_)) {
      D_ = certificate_;  // D_ is free between Runs
      if (PositiveDefiniteInPlace(D_)) certificate_state_ = 1;
    }
  }
  return certificate_state_ == 1 ? &certificate_ : nullptr;
}

template <int N>
auto WarmRiccatiIterationT<N>::RefineCertificate(const Mat& Acl) -> const Mat* {
  if (!LyapunovCertificate()) return nullptr;
  certificate_state_ = -1;
  Gemm<true, false>(1.0, Acl, certificate_, 0.0, D_);  // D_ is free between Runs
  const Eigen::Index n = D_.rows();
  for (Eigen::Index j = 0; j < n; ++j)  // Acl^T X0 + X0 Acl + I, symmetric
    for (Eigen::Index i = 0; i <= j; ++i)
      D_(i, j) = D_(j, i) = D_(i, j) + D_(j, i) + (i == j ? 1.0 : 0.0);
  if constexpr (kFixed) {
    if (!lyap_.SolveFactored(D_, certificate_, /*add=*/true)) return nullptr;
  } else {
    if (!lyap_.SolveFactored(D_, D_)) return nullptr;
    certificate_ += D_;
  }
  D_ = certificate_;
  if (PositiveDefiniteInPlace(D_)) certificate_state_ = 1;
  return certificate_state_ == 1 ? &certificate_ : nullptr;
}

template <int N>
void WarmRiccatiIterationT<N>::Evaluate(const In& A, const In& G, const In& Q, const In& P) {
  q_ = 0.5 * (Q + Q.transpose());
  q_norm = q_.norm();
  AnalyzeG(G);
  EvaluateSymmetricQ(A, G, P, /*all_norms=*/true);
  Acl_ = A - GP_;
}

template <int N>
void WarmRiccatiIterationT<N>::AnalyzeG(const In& G) {
  const Eigen::Index n = G.rows();
  g_support_size_ = -1;
  for (Eigen::Index j = 0; j < n; ++j)
    for (Eigen::Index i = 0; i < n; ++i)
      if (i != j && G(i, j) != 0.0) return;
  g_support_size_ = 0;
  for (Eigen::Index k = 0; k < n; ++k) {
    g_diagonal_(k) = G(k, k);
    if (G(k, k) != 0.0) g_support_(g_support_size_++) = static_cast<int>(k);
  }
}

template <int N>
void WarmRiccatiIterationT<N>::EvaluateSymmetricQ(const In& A, const In& G, const In& P,
                                                  bool all_norms) {
  if (g_support_size_ >= 0) {
    // G diagonal: G P scales the rows of P, and P G P = sum of g_k p_k p_k^T over the nonzero
    // g_k (p_k = P(:, k), P symmetric): n^2 operations per nonzero instead of two n^3 products.
    const Eigen::Index n = P.rows();
    for (Eigen::Index j = 0; j < n; ++j)
      for (Eigen::Index i = 0; i < n; ++i) GP_(i, j) = g_diagonal_(i) * P(i, j);
    if constexpr (kFixed) {
      const Mat t = A.transpose().lazyProduct(P);
      S_ = t + t.transpose();
      if (g_support_size_ == 0) {
        PGP_.setZero();
      } else {
        PGP_.noalias() = P.col(g_support_(0)).lazyProduct(GP_.row(g_support_(0)));
        for (int s = 1; s < g_support_size_; ++s)
          PGP_.noalias() += P.col(g_support_(s)).lazyProduct(GP_.row(g_support_(s)));
      }
    } else {
      SmallGemm(true, false, 1.0, A, P, 0.0, S_);  // A^T P, then S = A^T P + (A^T P)^T
      for (Eigen::Index j = 0; j < n; ++j)
        for (Eigen::Index i = 0; i <= j; ++i) S_(i, j) = S_(j, i) = S_(i, j) + S_(j, i);
      for (Eigen::Index j = 0; j < n; ++j)  // the lower triangle, then mirrored
        for (Eigen::Index i = j; i < n; ++i) {
          double x = 0;
          for (int s = 0; s < g_support_size_; ++s) {
            const Eigen::Index k = g_support_(s);
            x += P(i, k) * GP_(k, j);
          }
          PGP_(i, j) = PGP_(j, i) = x;
        }
    }
  } else if constexpr (kFixed) {
    // Compile-time size: Eigen unrolls the products (several times faster than loops for n <= 8).
    GP_.noalias() = G.lazyProduct(P);
    const Mat t = A.transpose().lazyProduct(P);
    S_ = t + t.transpose();
    PGP_.noalias() = P.lazyProduct(GP_);
  } else {
    const Eigen::Index n = P.rows();
    SmallGemm(false, false, 1.0, G, P, 0.0, GP_);  // G P
    SmallGemm(true, false, 1.0, A, P, 0.0, S_);    // A^T P, then S = A^T P + (A^T P)^T
    for (Eigen::Index j = 0; j < n; ++j)
      for (Eigen::Index i = 0; i <= j; ++i) S_(i, j) = S_(j, i) = S_(i, j) + S_(j, i);
    SmallGemm(false, false, 1.0, P, GP_, 0.0, PGP_);  // P G P
    SymmetrizeInPlace(PGP_);
  }
  Res_ = S_ - PGP_ + q_;
  residual_sq_ = Res_.squaredNorm();
  residual_norm = std::sqrt(residual_sq_);
  if (!all_norms) return;
  lyapunov_norm = S_.norm();
  pgp_norm = PGP_.norm();
}

template <int N>
double WarmRiccatiIterationT<N>::residual_rel() const {
  const double den = q_norm + lyapunov_norm + pgp_norm;
  return den > 0 ? residual_norm / den : residual_norm;
}

template <int N>
auto WarmRiccatiIterationT<N>::Run(const In& A, const In& G, const In& Q, int max_iterations,
                                   double residual_target, double refresh_ratio, InOut P,
                                   int* iterations) -> Outcome {
  *iterations = 0;
  refactorizations_ = 0;
  // The tests compare squared residual norms (no square root or division between an evaluation
  // and the decision it feeds): ||F||^2 against (residual_target den)^2 and against the previous
  // iterate's ||F||^2 times the squared ratios.
  double previous2 = std::numeric_limits<double>::infinity(), threshold2 = 0;
  const double refresh2 = refresh_ratio * refresh_ratio;
  bool last_was_newton = false;
  q_ = 0.5 * (Q + Q.transpose());
  q_norm = q_.norm();
  AnalyzeG(G);
  // Between the first and the last iterate the tests use the denominator of residual_rel at the
  // start (the norms of A^T P + P A and P G P move by O(||D|| / ||P||)); a pass is confirmed
  // with the exact one, so the final iterate's norms and residual_rel() are exact.
  double den = 0;
  const auto exact_rel = [&] {
    lyapunov_norm = S_.norm();
    pgp_norm = PGP_.norm();
    return residual_rel();
  };
  // The closed loop A - G P is formed only where it is used: for a factorization and at the
  // exit (closed_loop() is then the final iterate's).
  const auto done = [&](Outcome o) {
    Acl_ = A - GP_;
    return o;
  };
  for (int k = 0;; ++k) {
    EvaluateSymmetricQ(A, G, P, /*all_norms=*/k == 0);
    if (k == 0) {
      den = q_norm + lyapunov_norm + pgp_norm;
      const double t = residual_target * (den > 0 ? den : 1.0);
      threshold2 = t * t;
    }
    const double r2 = residual_sq_;
    if (!std::isfinite(r2)) return done(Outcome::kNonFinite);
    if (r2 <= threshold2 && exact_rel() <= residual_target) return done(Outcome::kConverged);
    if (last_was_newton && k >= 3 && r2 > 0.25 * previous2)  // not halved
      return done(exact_rel() <= 100 * residual_target ? Outcome::kConverged
                                                       : Outcome::kNoContraction);
    if (k == max_iterations) return done(Outcome::kMaxIterations);
    last_was_newton = !factor_valid_ || r2 > refresh2 * previous2;
    if (last_was_newton) {
      Acl_ = A - GP_;
      certificate_state_ = 0;
      factor_valid_ = lyap_.Factor(Acl_, /*many_solves=*/true);
      if (!factor_valid_) return done(Outcome::kSingular);
      ++refactorizations_;
    }
    if constexpr (kFixed) {
      if (!lyap_.SolveFactored(Res_, P, /*add=*/true)) return done(Outcome::kNonFinite);
    } else {
      if (!lyap_.SolveFactored(Res_, D_)) return done(Outcome::kNonFinite);
      P += D_;
    }
    *iterations = k + 1;
    previous2 = r2;
  }
}

template class WarmRiccatiIterationT<Eigen::Dynamic>;
template class WarmRiccatiIterationT<2>;
template class WarmRiccatiIterationT<3>;
template class WarmRiccatiIterationT<4>;
template class WarmRiccatiIterationT<5>;
template class WarmRiccatiIterationT<6>;
template class WarmRiccatiIterationT<7>;
template class WarmRiccatiIterationT<8>;
static_assert(kMaxFixedSize == 8, "instantiate WarmRiccatiIterationT for every fixed size");

namespace {

using Complex = std::complex<double>;

/// Eliminates the columns of B from [T B] (T upper triangular, n x n, B n x m, both overwritten)
/// by unitary column rotations: afterwards T is upper triangular with T T^* = (T B)(T B)^*, so
/// T has the singular values of [T B] (the n x (n + m) matrix). O(m n^2).
void AbsorbColumns(Eigen::MatrixXcd& T, Eigen::MatrixXcd& B) {
  const Eigen::Index n = T.rows();
  for (Eigen::Index k = 0; k < B.cols(); ++k)
    for (Eigen::Index i = n - 1; i >= 0; --i) {
      // [a b] G = [r 0] with G = [conj(a) -b; conj(b) a] / r, on rows 0..i (T(:, i) and B(:, k)
      // are zero below row i).
      const Complex a = T(i, i), b = B(i, k);
      if (b == Complex(0)) continue;
      const double r = std::hypot(std::abs(a), std::abs(b));
      const Complex ca = std::conj(a) / r, cb = std::conj(b) / r, sa = a / r, sb = b / r;
      for (Eigen::Index l = 0; l <= i; ++l) {
        const Complex t = T(l, i), u = B(l, k);
        T(l, i) = t * ca + u * cb;
        B(l, k) = u * sa - t * sb;
      }
      B(i, k) = 0;
    }
}

/// sigma_min of the upper triangular U, decided against `threshold`: min |U(i, i)| when that is
/// <= threshold (sigma_min <= |lambda_min| <= min |U(i, i)|), otherwise three steps of inverse
/// iteration on U U^* from a LINPACK-style start (the estimate ||x|| / ||U^-1 x|| is an upper
/// bound of sigma_min that decreases monotonically); an estimate within a factor 100 of the
/// threshold is replaced by the exact value (SVD). O(n^2) a step.
double SmallestSingularValue(const Eigen::MatrixXcd& U, double threshold) {
  const Eigen::Index n = U.rows();
  const double min_diagonal = U.diagonal().cwiseAbs().minCoeff();
  if (!(min_diagonal > threshold)) return min_diagonal;
  // Start: solve U y = x with |x_i| = 1, the phase of x_i chosen to grow |y_i| (LINPACK).
  Eigen::VectorXcd y(n);
  for (Eigen::Index i = n - 1; i >= 0; --i) {
    Complex s = 0;
    for (Eigen::Index l = i + 1; l < n; ++l) s += U(i, l) * y(l);
    const Complex x = std::abs(s) > 0 ? -s / std::abs(s) : Complex(1);
    y(i) = (x - s) / U(i, i);
  }
  double estimate = std::sqrt(double(n)) / y.norm();
  const auto triangular = U.triangularView<Eigen::Upper>();
  // Each step multiplies the weight of a singular direction by sigma_i^-2: three steps bring an
  // estimate that is not within a factor 100 of a sigma_min <= threshold (then the exact value
  // is taken below) only from a start orthogonal to that direction to 1e-12 and beyond.
  for (int it = 0; it < 3 && std::isfinite(estimate) && estimate > threshold; ++it) {
    Eigen::VectorXcd x = y / y.norm();
    triangular.adjoint().solveInPlace(x);  // x = U^-* y
    x /= x.norm();
    y = x;
    triangular.solveInPlace(y);  // y = U^-1 x
    estimate = std::min(estimate, 1.0 / y.norm());
  }
  if (!std::isfinite(estimate) || estimate == 0) return 0.0;  // ||U^-1|| overflows
  if (estimate > threshold && estimate <= 100 * threshold)
    return Eigen::JacobiSVD<Eigen::MatrixXcd>(U).singularValues()(n - 1);
  return estimate;
}

}  // namespace

std::vector<PbhMode> PbhAtUnstableEigenvalues(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                              double tol, bool stop_at_first) {
  std::vector<PbhMode> modes;
  const int n = static_cast<int>(A.rows());
  if (n == 0) return modes;
  // Real Schur form A = V S V^T (LAPACK dgees, no ordering).
  Eigen::MatrixXd S = A, V(n, n);
  Eigen::VectorXd wr(n), wi(n);
  int sdim = 0, info = 0, lwork = -1;
  double query = 0;
  dgees_("V", "N", nullptr, &n, S.data(), &n, &sdim, wr.data(), wi.data(), V.data(), &n, &query,
         &lwork, nullptr, &info, 1, 1);
  lwork = std::max(static_cast<int>(query), 3 * n);
  std::vector<double> work(lwork);
  dgees_("V", "N", nullptr, &n, S.data(), &n, &sdim, wr.data(), wi.data(), V.data(), &n,
         work.data(), &lwork, nullptr, &info, 1, 1);
  if (info != 0) return modes;
  const double re_min = -tol * std::max(1.0, A.norm());
  // Stable eigenvalues first (LAPACK dtrsen): S = [S11 S12; 0 S22] with S22 holding those with
  // Re >= re_min. A left eigenvector of S for an eigenvalue of S22 is [0; z2] (S11 has not that
  // eigenvalue), so the PBH test at these eigenvalues runs on (S22, V2^T B), k x k. When the
  // reordering fails (eigenvalues too close to separate) S is still a Schur form: k = n.
  std::vector<int> stable(n);
  for (int i = 0; i < n; ++i) stable[i] = wr(i) < re_min ? 1 : 0;
  int n0 = 0, liwork = 1, iwork = 0;
  double cond_s = 0, sep = 0;
  dtrsen_("N", "V", stable.data(), &n, S.data(), &n, V.data(), &n, wr.data(), wi.data(), &n0,
          &cond_s, &sep, work.data(), &lwork, &iwork, &liwork, &info, 1, 1);
  if (info != 0) n0 = 0;
  const int k = n - n0;
  // Complex Schur form T = Z^* S22 Z (Z: a unitary 2 x 2 rotation per 2 x 2 block, its first
  // column the block's eigenvector for the eigenvalue with Im > 0), B~ = Z^* V2^T B.
  Eigen::MatrixXcd T = S.bottomRightCorner(k, k).cast<Complex>();
  Eigen::MatrixXcd Bt = (V.rightCols(k).transpose() * B).cast<Complex>();
  for (int i = 0; i + 1 < k; ++i) {
    if (T(i + 1, i) == Complex(0)) continue;
    const Complex lambda(wr(n0 + i), std::abs(wi(n0 + i)));
    Eigen::Vector2cd v(T(i, i + 1), lambda - T(i, i));
    v.normalize();
    Eigen::Matrix2cd Z;
    Z << v(0), -std::conj(v(1)), v(1), std::conj(v(0));
    T.middleCols(i, 2) = T.middleCols(i, 2) * Z;
    T.middleRows(i, 2) = Z.adjoint() * T.middleRows(i, 2);
    Bt.middleRows(i, 2) = Z.adjoint() * Bt.middleRows(i, 2);
    T(i + 1, i) = 0;
    ++i;
  }
  Eigen::MatrixXd AB(n, n + B.cols());
  AB << A, B;
  const double threshold = tol * std::max(1.0, AB.norm());
  // sigma_min([A - lambda I, B]) = sigma_min([T - lambda I, B~]) (unitary invariance), the same
  // for conj(lambda): only Im >= 0 is tested.
  for (int j = 0; j < k; ++j) {
    const Complex lambda = T(j, j);
    if (lambda.real() < re_min || lambda.imag() < 0) continue;
    Eigen::MatrixXcd U = T.triangularView<Eigen::Upper>();
    U.diagonal().array() -= lambda;
    Eigen::MatrixXcd W = Bt;
    AbsorbColumns(U, W);
    const double sigma = SmallestSingularValue(U, threshold);
    modes.push_back({lambda, sigma, sigma <= threshold});
    if (stop_at_first && modes.back().uncontrollable) break;
  }
  return modes;
}

bool FindUnstabilizableMode(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double tol,
                            std::complex<double>* mode) {
  for (const PbhMode& m : PbhAtUnstableEigenvalues(A, B, tol, /*stop_at_first=*/true))
    if (m.uncontrollable) {
      *mode = m.lambda;
      return true;
    }
  return false;
}

void SmallGemm(bool transpose_a, bool transpose_b, double alpha,
               const Eigen::Ref<const Eigen::MatrixXd>& A,
               const Eigen::Ref<const Eigen::MatrixXd>& B, double beta,
               Eigen::Ref<Eigen::MatrixXd> C) {
  const Eigen::Index m = C.rows(), n = C.cols(), k = transpose_a ? A.rows() : A.cols();
  const Eigen::Index la = A.outerStride(), lb = B.outerStride(), lc = C.outerStride();
  const double *a = A.data(), *b = B.data();
  double* c = C.data();
  for (Eigen::Index j = 0; j < n; ++j) {
    double* cj = c + j * lc;
    if (beta == 0.0) {
      for (Eigen::Index i = 0; i < m; ++i) cj[i] = 0.0;
    } else if (beta != 1.0) {
      for (Eigen::Index i = 0; i < m; ++i) cj[i] *= beta;
    }
    if (!transpose_a) {  // C(:, j) += alpha sum_l A(:, l) op(B)(l, j): column axpys
      for (Eigen::Index l = 0; l < k; ++l) {
        const double blj = alpha * (transpose_b ? b[l * lb + j] : b[j * lb + l]);
        if (blj == 0.0) continue;
        const double* al = a + l * la;
        for (Eigen::Index i = 0; i < m; ++i) cj[i] += al[i] * blj;
      }
    } else {  // C(i, j) += alpha A(:, i) . op(B)(:, j): dot products of columns
      for (Eigen::Index i = 0; i < m; ++i) {
        const double* ai = a + i * la;
        double t = 0;
        if (!transpose_b) {
          const double* bj = b + j * lb;
          for (Eigen::Index l = 0; l < k; ++l) t += ai[l] * bj[l];
        } else {
          for (Eigen::Index l = 0; l < k; ++l) t += ai[l] * b[l * lb + j];
        }
        cj[i] += alpha * t;
      }
    }
  }
}

bool CholeskySucceeds(const Eigen::Ref<const Eigen::MatrixXd>& M,
                      Eigen::Ref<Eigen::MatrixXd> work) {
  const Eigen::Index n = M.rows();
  Eigen::Ref<Eigen::MatrixXd> L = work.topLeftCorner(n, n);
  L.triangularView<Eigen::Lower>() = M.triangularView<Eigen::Lower>();
  return PositiveDefiniteInPlace(L);
}

void SymmetrizeInPlace(Eigen::Ref<Eigen::MatrixXd> M) {
  for (Eigen::Index j = 0; j < M.cols(); ++j)
    for (Eigen::Index i = 0; i < j; ++i) M(i, j) = M(j, i) = 0.5 * (M(i, j) + M(j, i));
}

double MaxAsymmetry(const Eigen::Ref<const Eigen::MatrixXd>& M) {
  double worst = 0;
  for (Eigen::Index j = 0; j < M.cols(); ++j)
    for (Eigen::Index i = 0; i < j; ++i) worst = std::max(worst, std::abs(M(i, j) - M(j, i)));
  return worst;
}

}  // namespace etsdre::internal
