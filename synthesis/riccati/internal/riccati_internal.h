// etsdre/synthesis/riccati/internal/riccati_internal.h — pieces shared by the Riccati solvers
// (game_riccati.cc, tracking_riccati.cc): the candidate checks with a preallocated workspace, the
// Newton-Kleinman kernel and the verdict. Not part of the public API.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <array>
#include <cmath>
#include <complex>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "etsdre/synthesis/riccati/game_riccati.h"
#include "etsdre/synthesis/riccati/internal/dense_kernels.h"
#include "etsdre/synthesis/riccati/lyapunov.h"

namespace etsdre::internal {

/// printf into a std::string (allocates: failure paths only).
std::string Format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));

/// Preallocated checks of a candidate P of size n. Allocation-free after construction.
class CandidateChecker {
 public:
  explicit CandidateChecker(int n = 0);
  void Resize(int n);
  /// residual_rel of A^T P + P A - P G P + Q over its first `rows` rows (rows = n: all of it).
  double RelativeResidual(const Eigen::Ref<const Eigen::MatrixXd>& A,
                          const Eigen::Ref<const Eigen::MatrixXd>& G,
                          const Eigen::Ref<const Eigen::MatrixXd>& Q,
                          const Eigen::Ref<const Eigen::MatrixXd>& P, int rows);
  /// max Re(lambda(M)) for an n x n M; NaN when the QR iteration failed.
  double MaxRealEigenvalue(const Eigen::Ref<const Eigen::MatrixXd>& M);
  /// lambda_min of the symmetric n x n P; NaN when the iteration failed.
  double MinEigenvalue(const Eigen::Ref<const Eigen::MatrixXd>& P);
  /// Workspace for A - G P (n x n), free for callers between checks.
  Eigen::MatrixXd closed_loop;

 private:
  Eigen::MatrixXd AtP_, GP_, PGP_, res_;
  Eigen::RealSchur<Eigen::MatrixXd> schur_;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig_;
};

/// The numbers a verdict is made of.
struct CandidateMetrics {
  bool finite = true;
  double residual_rel = 0, max_real = 0, closed_loop_norm = 0, min_eig = 0, p_norm = 0;
};

/// kOk or the first failed check (finite, residual, Hurwitz, P >= 0 with a B2 term); the reason
/// goes to *message (which is left untouched, i.e. not allocated, on kOk).
/// A non-Hurwitz closed loop is reported as kIllConditioned: callers diagnose stabilizability.
RiccatiStatus Judge(const CandidateMetrics& m, bool has_b2, const RiccatiCheckOptions& o,
                    std::string* message);

/// Fills the metrics of P for the full equation (A, G, Q); uses checker->closed_loop.
CandidateMetrics Evaluate(CandidateChecker* checker, const Eigen::Ref<const Eigen::MatrixXd>& A,
                          const Eigen::Ref<const Eigen::MatrixXd>& G,
                          const Eigen::Ref<const Eigen::MatrixXd>& Q,
                          const Eigen::Ref<const Eigen::MatrixXd>& P);

/// Copies the metrics into the summary and sets status and message.
void ApplyVerdict(const CandidateMetrics& m, bool has_b2, const RiccatiCheckOptions& o,
                  GameRiccatiSummary* s);

/// Newton-Kleinman for A^T P + P A - P G P + Q = 0 with a preallocated workspace.
class NewtonKleinman {
 public:
  enum class Outcome { kConverged, kSingular, kNonFinite, kMaxIterations, kNoContraction };
  static const char* ToString(Outcome o);

  explicit NewtonKleinman(int n = 0, const LinearMatrixEquationOptions& o = {});
  void Resize(int n);
  /// Iterates from *P (in/out, symmetric) at most max_iterations times; stops when
  /// ||P_{k+1} - P_k||_F <= step_tolerance ||P_{k+1}||_F. Allocation-free.
  Outcome Run(const Eigen::Ref<const Eigen::MatrixXd>& A,
              const Eigen::Ref<const Eigen::MatrixXd>& G,
              const Eigen::Ref<const Eigen::MatrixXd>& Q, int max_iterations, double step_tolerance,
              Eigen::Ref<Eigen::MatrixXd> P, int* iterations);

 private:
  Eigen::MatrixXd Ak_, GP_, C_, X_;
  LyapunovSolver lyap_;
};

/// The Lyapunov operator X -> A^T X + X A for a compile-time size N in the packed Kronecker form
/// of LyapunovSolver (K = N (N + 1) / 2 unknowns), always with its explicit inverse (Gauss-Jordan,
/// GaussJordanInverse), so that SolveFactored is one fixed-size matrix-vector product (measured:
/// cheaper than two triangular solves even when a factorization serves only a few solves, as on
/// the ROV's own SDRE sequence). The inverse is single precision when it passes the check of
/// LinearMatrixEquationOptions::single_precision_inverse, else double; either is stored in rows
/// padded to whole SSE2 packets (zero rows below K). Allocation-free (the storage is inside the
/// object). The same interface as LyapunovSolver's Factor/SolveFactored.
template <int N>
class PackedLyapunov {
 public:
  static constexpr int K = N * (N + 1) / 2;
  static constexpr int R = K + (K & 1);    // double rows: a multiple of 2
  static constexpr int Rf = (K + 3) & ~3;  // float rows: a multiple of 4
  using Mat = Eigen::Matrix<double, N, N>;

  explicit PackedLyapunov(int = N, const LinearMatrixEquationOptions& o = {}) : options_(o) {
    Minv_.setZero();
    Minvf_.setZero();
    // The probe of the single-precision check: entries of both signs and several magnitudes,
    // packed (probe_) and as the symmetric matrix V it packs.
    for (int i = 0; i < K; ++i) probe_[i] = (i % 2 ? -1.0 : 1.0) * (1.0 + 0.37 * (i % 5));
    for (int j = 0, r = 0; j < N; ++j)
      for (int i = 0; i <= j; ++i, ++r) probe_matrix_(i, j) = probe_matrix_(j, i) = probe_[r];
    for (int r = 0; r < K; ++r) order_[r] = slot_[r] = r;
  }
  void Resize(int) { factored_ = false; }
  /// Singular (false) when a pivot of the double-precision elimination is below
  /// singular_pivot_tolerance max |M_ij| (the test of LuFactor) or the inverse is not finite. The
  /// single-precision inverse is kept only when its elimination succeeds and the probe check
  /// passes, which a nearly singular operator fails (the error of a single-precision inverse
  /// grows with the condition number), so that such an operator is judged by the double one.
  /// The single-precision operator is built from A rounded to single precision (the inverse
  /// only sets the contraction of a chord step), and the probe's M v is formed in double as
  /// pack(A^T V + V A), so that the double-precision operator is built only when needed.
  /// Its rows are laid out in the order in which the previous elimination took them as pivot
  /// rows: along an SDRE sequence the pivot order seldom changes, so the elimination (still
  /// with partial pivoting, the same pivots) then interchanges rows rarely, and row
  /// interchanges (strided, one entry per column) cost more than the rest of a step.
  bool Factor(const Mat& A, bool /*many_solves*/ = true) {
    single_ = false;
    if (options_.single_precision_inverse) {
      const Eigen::Matrix<float, N, N> af = A.template cast<float>();
      auto topf = Minvf_.template topRows<K>();
      BuildPackedLyapunov(af, topf, slot_.data());  // (P M)(s, :) = M(order_[s], :)
      int pivots[K];
      if (GaussJordanInverse<float, K, Rf>(Minvf_.data(), options_.singular_pivot_tolerance,
                                           pivots)) {
        // (P M)^-1 = M^-1 P^T: column s of it is column order_[s] of M^-1.
        work_f_ = Minvf_;
        for (int s = 0; s < K; ++s) Minvf_.col(order_[s]) = work_f_.col(s);
        for (int k = 0; k < K; ++k) std::swap(order_[k], order_[pivots[k]]);
        for (int s = 0; s < K; ++s) slot_[order_[s]] = s;
        // ||M^-1 (M v) - v||: M v = pack(A^T V + V A) in double, M^-1 in float.
        const Mat t = A.transpose().lazyProduct(probe_matrix_);
        Eigen::Matrix<double, K, 1> mv;
        for (int j = 0, r = 0; j < N; ++j)
          for (int i = 0; i <= j; ++i) mv[r++] = t(i, j) + t(j, i);
        const double s = mv.cwiseAbs().maxCoeff();
        if (s > 0 && std::isfinite(s)) {
          const Eigen::Matrix<float, K, 1> y = (mv / s).template cast<float>();
          const Eigen::Matrix<float, Rf, 1> x = Minvf_.lazyProduct(y);
          const double err =
              (s * x.template head<K>().template cast<double>() - probe_).cwiseAbs().maxCoeff();
          single_ = err <= options_.single_precision_tolerance * probe_.cwiseAbs().maxCoeff();
        }
      }
      if (single_) return factored_ = true;
    }
    auto top = Minv_.template topRows<K>();
    BuildPackedLyapunov(A, top);
    factored_ = GaussJordanInverse<double, K, R>(Minv_.data(), options_.singular_pivot_tolerance);
    return factored_;
  }
  /// A^T X + X A + C = 0 (C symmetric, its upper triangle read). False on a non-finite X.
  /// add = true: X += the solution instead (the chord update P += D without D).
  bool SolveFactored(const Mat& C, Mat& X, bool add = false) {
    if (!factored_) return false;
    Eigen::Matrix<double, K, 1> z;
    for (int j = 0, r = 0; j < N; ++j)
      for (int i = 0; i <= j; ++i) z[r++] = -C(i, j);
    const auto store = [&](const auto& w, double scale) {
      for (int j = 0, r = 0; j < N; ++j)
        for (int i = 0; i <= j; ++i, ++r) {
          const double x = scale * static_cast<double>(w[r]);
          if (add) {
            X(i, j) += x;
            if (i != j) X(j, i) += x;
          } else {
            X(i, j) = X(j, i) = x;
          }
        }
    };
    if (single_) {
      // Right sides outside [2^-100, 2^100] in max norm are scaled by a power of two first, so
      // that neither z nor M^-1 z leaves the single-precision range (exact, no rounding).
      const double s = z.cwiseAbs().maxCoeff();
      if (!std::isfinite(s)) return false;
      int e = 0;
      if (s != 0.0 && (s > 0x1p100 || s < 0x1p-100)) {
        std::frexp(s, &e);
        z = (z.array() * std::ldexp(1.0, -e)).matrix();
      }
      const Eigen::Matrix<float, K, 1> zf = z.template cast<float>();
      const Eigen::Matrix<float, Rf, 1> wf = Minvf_.lazyProduct(zf);
      if (!AllFiniteFloats(wf.data(), K)) return false;
      store(wf, e == 0 ? 1.0 : std::ldexp(1.0, e));
      return e == 0 || AllFinite(X);
    }
    w_.noalias() = Minv_.lazyProduct(z);
    if (!AllFinite(w_)) return false;
    store(w_, 1.0);
    return true;
  }
  /// Whether the last successful Factor kept the single-precision inverse.
  bool single_precision() const { return factored_ && single_; }

 private:
  LinearMatrixEquationOptions options_;
  bool factored_ = false, single_ = false;
  Eigen::Matrix<double, R, K> Minv_;   // rows K..R-1: zero
  Eigen::Matrix<float, Rf, K> Minvf_;  // rows K..Rf-1: zero
  Eigen::Matrix<double, R, 1> w_;
  Eigen::Matrix<double, K, 1> probe_;
  Mat probe_matrix_;
  Eigen::Matrix<float, Rf, K> work_f_;
  std::array<int, K> order_, slot_;  // row order of the next single-precision build, inverse
};

/// Warm iteration for a sequence of nearby equations F(P) = A^T P + P A - P G P + Q = 0 (the SDRE
/// sample after sample). Each step solves
///   (A - G P0)^T D + D (A - G P0) + F(P_k) = 0,   P_{k+1} = P_k + D,
/// with the Lyapunov operator of the closed loop at an earlier iterate P0 factored once and kept
/// across calls (a chord step; with P0 = P_k it is the Newton-Kleinman step). The operator is
/// refactored at the current iterate when the kept one reduced the residual by less than
/// refresh_ratio, so near a slowly moving solution most steps cost one product with the kept
/// inverse of the packed operator (Kronecker form; Bartels-Stewart above the crossover). It
/// stops on the exact relative residual of F (no extra step to measure convergence).
/// N: the size at compile time (2..8: fixed-size Eigen matrices and PackedLyapunov, the products
/// unrolled) or Eigen::Dynamic (any n, given to the constructor; LyapunovSolver, so
/// Bartels-Stewart above its Kronecker crossover). Allocation-free after construction.
/// Q is used as (Q + Q^T) / 2.
template <int N>
class WarmRiccatiIterationT {
 public:
  using Outcome = NewtonKleinman::Outcome;
  static const char* ToString(Outcome o) { return NewtonKleinman::ToString(o); }
  static constexpr bool kFixed = N != Eigen::Dynamic;
  using Mat = Eigen::Matrix<double, N, N>;
  /// Inputs: a fixed-size matrix, or any column-major block for the dynamic size.
  using In = std::conditional_t<kFixed, Mat, Eigen::Ref<const Eigen::MatrixXd>>;
  using InOut = std::conditional_t<kFixed, Mat&, Eigen::Ref<Eigen::MatrixXd>>;

  explicit WarmRiccatiIterationT(int n = kFixed ? N : 0, const LinearMatrixEquationOptions& o = {});
  void Resize(int n);
  /// The next Run factors the operator afresh (call after a cold solve or a change of problem).
  void Invalidate() {
    factor_valid_ = false;
    certificate_state_ = 0;
  }
  /// Iterates from *P (in/out, symmetric): at most max_iterations Lyapunov solves; kConverged
  /// once residual_rel() <= residual_target. A Newton step (fresh factorization) that fails to
  /// halve the residual after the third step ends with kNoContraction, unless the residual is
  /// already within 100 residual_target (the rounding floor of an ill-conditioned equation).
  Outcome Run(const In& A, const In& G, const In& Q, int max_iterations, double residual_target,
              double refresh_ratio, InOut P, int* iterations);
  /// Evaluates F at P: fills closed_loop(), GP(), lyapunov_term(), PGP(), residual() and the
  /// norms. Run leaves them evaluated at its final iterate.
  void Evaluate(const In& A, const In& G, const In& Q, const In& P);
  int refactorizations() const { return refactorizations_; }
  /// X0 > 0 with Acl0^T X0 + X0 Acl0 + I = 0 for the closed loop Acl0 at which the kept operator
  /// was factored (solved and checked once per factorization; RefineCertificate may replace it
  /// since), or nullptr when there is no factorization or X0 is not positive definite. Any X0 > 0
  /// with Acl^T X0 + X0 Acl + 2 s X0 < 0 proves max Re(lambda(Acl)) < -s (Lyapunov), so this one
  /// certifies nearby closed loops at the cost of one product and one L D L^T factorization.
  const Mat* LyapunovCertificate();
  /// For a closed loop Acl that the kept certificate X0 no longer certifies (the closed loop has
  /// moved since the factorization): replaces X0 by X1 = X0 + D, one chord step toward the solution
  /// of Acl^T X + X Acl + I = 0 (Acl0^T D + D Acl0 = -(Acl^T X0 + X0 Acl + I) with the kept
  /// operator), and returns it if X1 > 0, else nullptr (the certificate is then dropped until
  /// the next factorization). X1 need not solve the equation: it certifies Acl if
  /// Acl^T X1 + X1 Acl + 2 s X1 < 0, which the caller checks.
  const Mat* RefineCertificate(const Mat& Acl);
  const Mat& closed_loop() const { return Acl_; }  ///< A - G P
  const Mat& GP() const { return GP_; }            ///< G P
  const Mat& lyapunov_term() const { return S_; }  ///< A^T P + P A
  const Mat& PGP() const { return PGP_; }          ///< P G P
  const Mat& residual() const { return Res_; }     ///< F(P)
  /// Frobenius norms of F(P), Q, A^T P + P A and P G P; residual_rel() = ratio as in the summary.
  double residual_norm = 0, q_norm = 0, lyapunov_norm = 0, pgp_norm = 0;
  double residual_rel() const;

 private:
  using Operator = std::conditional_t<kFixed, PackedLyapunov<N>, LyapunovSolver>;
  using Vec = Eigen::Matrix<double, N, 1>;
  using Support = Eigen::Matrix<int, N, 1>;
  /// Records whether G is diagonal (every off-diagonal entry exactly zero: inputs and
  /// disturbances entering distinct states, as in the ROV) and, if so, its diagonal and the
  /// indices of its nonzero entries.
  void AnalyzeG(const In& G);
  /// Evaluate with q_ = (Q + Q^T) / 2, q_norm and AnalyzeG(G) already done; the norms of S_
  /// and PGP_ only when all_norms.
  void EvaluateSymmetricQ(const In& A, const In& G, const In& P, bool all_norms);
  Mat Acl_, GP_, S_, PGP_, Res_, D_, identity_, certificate_, q_;
  Vec g_diagonal_;
  Support g_support_;        // the indices k with G(k, k) != 0, first g_support_size_ entries
  int g_support_size_ = -1;  // -1: G is not diagonal
  double residual_sq_ = 0;   // ||F(P)||^2
  Operator lyap_;
  bool factor_valid_ = false;
  int certificate_state_ = 0;  // 0: not computed for this factorization, 1: X0 > 0, -1: not
  int refactorizations_ = 0;
};

using WarmRiccatiIteration = WarmRiccatiIterationT<Eigen::Dynamic>;

/// The largest size with compile-time kernels (WarmRiccatiIterationT, TrackingRiccatiSolver).
constexpr int kMaxFixedSize = 8;

/// One eigenvalue lambda of A tested by PBH: sigma_min([A - lambda I, B]) and the verdict
/// sigma_min <= tol max(1, ||[A B]||_F).
struct PbhMode {
  std::complex<double> lambda;
  double sigma_min = 0;
  bool uncontrollable = false;
};

/// PBH test at the eigenvalues of A with Re >= -tol max(1, ||A||_F) and Im >= 0 (a conjugate
/// pair has one sigma_min), from one real Schur form of A (LAPACK dgees) made complex upper
/// triangular T = W^* A W: per eigenvalue, [T - lambda I, W^* B] is reduced to an n x n
/// triangular matrix with the same singular values by O(m n^2) rotations and sigma_min is found
/// by inverse iteration (O(n^2) a step; exact SVD only within a factor 100 of the threshold).
/// O(n^3) in all, instead of an SVD of the n x (n + m) matrix per eigenvalue. Stops at the
/// first uncontrollable mode when stop_at_first. Allocates; failure diagnosis only.
std::vector<PbhMode> PbhAtUnstableEigenvalues(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                              double tol, bool stop_at_first);

/// The first mode of PbhAtUnstableEigenvalues found uncontrollable: (A, B) is not stabilizable.
bool FindUnstabilizableMode(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double tol,
                            std::complex<double>* mode);

/// C = alpha op(A) op(B) + beta C with op(X) = X or X^T, for the small matrices of an SDRE
/// sample: plain loops over column-major storage, no temporaries, no kernel dispatch (Eigen's
/// dynamic-size product expressions cost more than the arithmetic below n ~ 10). beta = 0
/// overwrites C (whatever it held).
void SmallGemm(bool transpose_a, bool transpose_b, double alpha,
               const Eigen::Ref<const Eigen::MatrixXd>& A,
               const Eigen::Ref<const Eigen::MatrixXd>& B, double beta,
               Eigen::Ref<Eigen::MatrixXd> C);

/// True when the symmetric M (its lower triangle is read) is numerically positive definite, by
/// PositiveDefiniteInPlace on a copy in work (at least n x n); the same verdict as the unblocked
/// Cholesky factorization (its pivots are the square roots of the L D L^T pivots).
bool CholeskySucceeds(const Eigen::Ref<const Eigen::MatrixXd>& M, Eigen::Ref<Eigen::MatrixXd> work);

/// Symmetric in place: M = (M + M^T) / 2 without a temporary.
void SymmetrizeInPlace(Eigen::Ref<Eigen::MatrixXd> M);

/// max |M - M^T| and max |M| of a square matrix.
double MaxAsymmetry(const Eigen::Ref<const Eigen::MatrixXd>& M);

/// True when the symmetric M (its lower triangle is read and overwritten) is numerically positive
/// definite: the pivots d_j of M = L D L^T (unit L, no pivoting; d_j = L_jj^2 of the Cholesky
/// factorization) are all positive. One reciprocal per pivot and no square roots, so the
/// dependency chain is half that of a Cholesky factorization. With compile-time sizes the loops
/// unroll.
template <class Derived>
bool PositiveDefiniteInPlace(Eigen::MatrixBase<Derived>& M) {
  constexpr int kRows = Derived::RowsAtCompileTime;
  const Eigen::Index n = kRows == Eigen::Dynamic ? M.rows() : kRows;
  for (Eigen::Index j = 0; j < n; ++j) {
    const double d = M(j, j);
    if (!(d > 0.0) || !std::isfinite(d)) return false;
    const double inv = 1.0 / d;
    // The Schur complement of the pivot: M(l:, l) -= M(l:, j) M(l, j) / d.
    for (Eigen::Index l = j + 1; l < n; ++l) {
      const double f = M(l, j) * inv;
      for (Eigen::Index i = l; i < n; ++i) M(i, l) -= M(i, j) * f;
    }
  }
  return true;
}

/// C = alpha op(A) op(B) + beta C for the matrices of the per-sample path: Eigen's unrolled lazy
/// product when every operand has compile-time bounds, SmallGemm otherwise.
template <bool kTransA, bool kTransB, class MA, class MB, class MC>
void Gemm(double alpha, const MA& A, const MB& B, double beta, MC& C) {
  constexpr bool kBounded =
      MA::MaxRowsAtCompileTime != Eigen::Dynamic && MA::MaxColsAtCompileTime != Eigen::Dynamic &&
      MB::MaxRowsAtCompileTime != Eigen::Dynamic && MB::MaxColsAtCompileTime != Eigen::Dynamic &&
      MC::MaxRowsAtCompileTime != Eigen::Dynamic && MC::MaxColsAtCompileTime != Eigen::Dynamic;
  if constexpr (!kBounded) {
    SmallGemm(kTransA, kTransB, alpha, A, B, beta, C);
  } else {
    const auto accumulate = [&](const auto& product) {
      if (beta == 0.0) {
        C.noalias() = alpha * product;
      } else {
        if (beta != 1.0) C *= beta;
        C.noalias() += alpha * product;
      }
    };
    if constexpr (kTransA && kTransB)
      accumulate(A.transpose().lazyProduct(B.transpose()));
    else if constexpr (kTransA)
      accumulate(A.transpose().lazyProduct(B));
    else if constexpr (kTransB)
      accumulate(A.lazyProduct(B.transpose()));
    else
      accumulate(A.lazyProduct(B));
  }
}

}  // namespace etsdre::internal
