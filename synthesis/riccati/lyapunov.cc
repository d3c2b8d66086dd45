#include "etsdre/synthesis/riccati/lyapunov.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "etsdre/synthesis/riccati/internal/dense_kernels.h"

extern "C" {
void dgees_(const char* jobvs, const char* sort, int (*select)(const double*, const double*),
            const int* n, double* a, const int* lda, int* sdim, double* wr, double* wi, double* vs,
            const int* ldvs, double* work, const int* lwork, int* bwork, int* info, std::size_t,
            std::size_t);
void dtrsyl_(const char* trana, const char* tranb, const int* isgn, const int* m, const int* n,
             const double* a, const int* lda, const double* b, const int* ldb, double* c,
             const int* ldc, double* scale, int* info, std::size_t, std::size_t);
}

namespace etsdre {
namespace internal {

void SchurWorkspace::Resize(int n) {
  T.resize(n, n);
  U.resize(n, n);
  wr_.resize(std::max(n, 1));
  wi_.resize(std::max(n, 1));
  // Workspace query.
  double query = 0;
  int lwork = -1, sdim = 0, info = 0, ld = std::max(n, 1);
  dgees_("V", "N", nullptr, &n, T.data(), &ld, &sdim, wr_.data(), wi_.data(), U.data(), &ld, &query,
         &lwork, &bwork_dummy_, &info, 1, 1);
  work_.resize(std::max<int>(static_cast<int>(query), std::max(1, 3 * n)));
}

bool SchurWorkspace::Compute(const Eigen::Ref<const Eigen::MatrixXd>& M) {
  const int n = static_cast<int>(M.rows());
  T = M;
  int ld = std::max(n, 1), sdim = 0, info = 0, lwork = static_cast<int>(work_.size());
  dgees_("V", "N", nullptr, &n, T.data(), &ld, &sdim, wr_.data(), wi_.data(), U.data(), &ld,
         work_.data(), &lwork, &bwork_dummy_, &info, 1, 1);
  return info == 0;
}

bool LuFactorInPlace(Eigen::Ref<Eigen::MatrixXd> M, int* pivots, double singular_pivot_tolerance) {
  return LuFactor(M, pivots, singular_pivot_tolerance);
}

bool LuSolveFactored(const Eigen::Ref<const Eigen::MatrixXd>& LU, const int* pivots,
                     Eigen::Ref<Eigen::VectorXd> b) {
  return LuSolveColumns(LU, pivots, b);
}

bool LuSolveInPlace(Eigen::Ref<Eigen::MatrixXd> M, Eigen::Ref<Eigen::VectorXd> b,
                    double singular_pivot_tolerance) {
  constexpr int kStack = 128;
  int stack[kStack];
  std::vector<int> heap;
  int* pivots = stack;
  if (M.rows() > kStack) {
    heap.resize(M.rows());
    pivots = heap.data();
  }
  return LuFactorInPlace(M, pivots, singular_pivot_tolerance) && LuSolveFactored(M, pivots, b);
}

bool InvertFactored(const Eigen::Ref<const Eigen::MatrixXd>& LU, const int* pivots,
                    Eigen::Ref<Eigen::MatrixXd> Minv) {
  Minv.setIdentity();
  return LuSolveColumns(LU, pivots, Minv);
}

namespace {
/// Solves T_a^T Y + Y T_b = -Ct for Y (Ct overwritten by Y); T_a, T_b quasi-triangular.
bool QuasiTriangularSylvester(const Eigen::MatrixXd& Ta, const Eigen::MatrixXd& Tb,
                              Eigen::MatrixXd& Ct) {
  const int m = static_cast<int>(Ta.rows()), n = static_cast<int>(Tb.rows());
  const int isgn = 1, lda = std::max(m, 1), ldb = std::max(n, 1), ldc = std::max(m, 1);
  double scale = 1.0;
  int info = 0;
  Ct = -Ct;
  dtrsyl_("T", "N", &isgn, &m, &n, Ta.data(), &lda, Tb.data(), &ldb, Ct.data(), &ldc, &scale, &info,
          1, 1);
  if (info < 0 || !(scale > 0)) return false;
  // info == 1: A and -B have close eigenvalues; the perturbed solution is rejected.
  if (info == 1) return false;
  if (scale != 1.0) Ct /= scale;
  return Ct.allFinite();
}
}  // namespace
}  // namespace internal

LyapunovSolver::LyapunovSolver(int n, const LinearMatrixEquationOptions& options)
    : options_(options) {
  Resize(n);
}

void LyapunovSolver::Resize(int n) {
  n_ = n;
  const int N = n * (n + 1) / 2;
  kronecker_ = N <= options_.kronecker_max_unknowns;
  index_.assign(static_cast<std::size_t>(n) * n, 0);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int lo = std::min(i, j), hi = std::max(i, j);
      index_[static_cast<std::size_t>(j) * n + i] = hi * (hi + 1) / 2 + lo;
    }
  factored_ = false;
  if (kronecker_) {
    M_.resize(N, N);
    Minv_.resize(N, N);
    z_.resize(N);
    w_.resize(N);
    pivots_.assign(N, 0);
    schur_.Resize(0);
  } else {
    M_.resize(0, 0);
    Minv_.resize(0, 0);
    z_.resize(0);
    w_.resize(0);
    pivots_.clear();
    tmp_.resize(n, n);
    Y_.resize(n, n);
    schur_.Resize(n);
  }
}

bool LyapunovSolver::Solve(const Eigen::Ref<const Eigen::MatrixXd>& A,
                           const Eigen::Ref<const Eigen::MatrixXd>& C,
                           Eigen::Ref<Eigen::MatrixXd> X) {
  return Factor(A) && SolveFactored(C, X);
}

bool LyapunovSolver::Factor(const Eigen::Ref<const Eigen::MatrixXd>& A, bool many_solves) {
  const int n = n_;
  factored_ = false;
  inverse_ = false;
  if (!kronecker_) {
    factored_ = schur_.Compute(A);
    return factored_;
  }
  internal::BuildPackedLyapunov(A.topLeftCorner(n, n), M_);
  factored_ = internal::LuFactorInPlace(M_, pivots_.data(), options_.singular_pivot_tolerance);
  if (factored_ && many_solves) {
    if (!internal::InvertFactored(M_, pivots_.data(), Minv_)) return factored_ = false;
    inverse_ = true;
  }
  return factored_;
}

bool LyapunovSolver::SolveFactored(const Eigen::Ref<const Eigen::MatrixXd>& C,
                                   Eigen::Ref<Eigen::MatrixXd> X) {
  if (!factored_) return false;
  const int n = n_;
  if (!kronecker_) {
    tmp_.noalias() = schur_.U.transpose() * C;
    Y_.noalias() = tmp_ * schur_.U;
    if (!internal::QuasiTriangularSylvester(schur_.T, schur_.T, Y_)) return false;
    tmp_.noalias() = schur_.U * Y_;
    X.noalias() = tmp_ * schur_.U.transpose();
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < j; ++i) X(i, j) = X(j, i) = 0.5 * (X(i, j) + X(j, i));
    return X.allFinite();
  }
  const auto idx = [&](int i, int j) { return index_[static_cast<std::size_t>(j) * n + i]; };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i <= j; ++i) z_(idx(i, j)) = -C(i, j);
  if (inverse_) {
    w_.noalias() = Minv_ * z_;
    z_.swap(w_);
    if (!z_.allFinite()) return false;
  } else if (!internal::LuSolveFactored(M_, pivots_.data(), z_)) {
    return false;
  }
  for (int j = 0; j < n; ++j)
    for (int i = 0; i <= j; ++i) X(i, j) = X(j, i) = z_(idx(i, j));
  return true;
}

SylvesterSolver::SylvesterSolver(int n, int m, const LinearMatrixEquationOptions& options)
    : options_(options) {
  Resize(n, m);
}

void SylvesterSolver::Resize(int n, int m) {
  n_ = n;
  m_ = m;
  Mn_.resize(n, n);
  zn_.resize(n);
  pivots_n_.assign(n, 0);
  const int N = n * m;
  kronecker_ = N <= options_.kronecker_max_unknowns;
  if (kronecker_) {
    M_.resize(N, N);
    z_.resize(N);
    schur_a_.Resize(0);
    schur_b_.Resize(0);
  } else {
    M_.resize(0, 0);
    z_.resize(0);
    tmp_.resize(n, m);
    Y_.resize(n, m);
    schur_a_.Resize(n);
    schur_b_.Resize(m);
  }
}

bool SylvesterSolver::Solve(const Eigen::Ref<const Eigen::MatrixXd>& A,
                            const Eigen::Ref<const Eigen::MatrixXd>& B,
                            const Eigen::Ref<const Eigen::MatrixXd>& C,
                            Eigen::Ref<Eigen::MatrixXd> X) {
  const int n = n_, m = m_;
  bool b_upper_triangular = true;
  for (int j = 0; j < m && b_upper_triangular; ++j)
    for (int i = j + 1; i < m; ++i)
      if (B(i, j) != 0.0) {
        b_upper_triangular = false;
        break;
      }
  bool a_diagonal = b_upper_triangular;
  for (int j = 0; j < n && a_diagonal; ++j)
    for (int i = 0; i < n; ++i)
      if (i != j && A(i, j) != 0.0) {
        a_diagonal = false;
        break;
      }
  if (a_diagonal) {
    // Diagonal A, triangular B (P22 with Ad = -alpha I): x_ij = -(c_ij + sum_{l<j} x_il B_lj)
    // / (A_ii + B_jj), column by column.
    for (int j = 0; j < m; ++j)
      for (int i = 0; i < n; ++i) {
        double v = C(i, j);
        for (int l = 0; l < j; ++l) v += X(i, l) * B(l, j);
        const double d = A(i, i) + B(j, j);
        if (!(std::abs(d) >
              options_.singular_pivot_tolerance * std::max(std::abs(A(i, i)), std::abs(B(j, j)))))
          return false;
        X(i, j) = -v / d;
        if (!std::isfinite(X(i, j))) return false;
      }
    return true;
  }
  if (b_upper_triangular) {
    // Column j: (A^T + B_jj I) x_j = -c_j - sum_{l < j} B_lj x_l, one n x n solve per column.
    // Columns with the same B_jj (B = -alpha I, say) share one factorization.
    bool have_factor = false;
    double factored_shift = 0;
    for (int j = 0; j < m; ++j) {
      zn_ = -C.col(j);
      for (int l = 0; l < j; ++l) zn_ -= B(l, j) * X.col(l);
      if (!have_factor || B(j, j) != factored_shift) {
        Mn_ = A.transpose();
        Mn_.diagonal().array() += B(j, j);
        if (!internal::LuFactorInPlace(Mn_, pivots_n_.data(), options_.singular_pivot_tolerance))
          return false;
        have_factor = true;
        factored_shift = B(j, j);
      }
      if (!internal::LuSolveFactored(Mn_, pivots_n_.data(), zn_)) return false;
      X.col(j) = zn_;
    }
    return true;
  }
  if (!kronecker_) {
    if (!schur_a_.Compute(A) || !schur_b_.Compute(B)) return false;
    tmp_.noalias() = schur_a_.U.transpose() * C;
    Y_.noalias() = tmp_ * schur_b_.U;
    if (!internal::QuasiTriangularSylvester(schur_a_.T, schur_b_.T, Y_)) return false;
    tmp_.noalias() = schur_a_.U * Y_;
    X.noalias() = tmp_ * schur_b_.U.transpose();
    return X.allFinite();
  }
  // Unknown X(i, j) at j n + i; row (i, j): sum_k A_ki X_kj + sum_l X_il B_lj.
  M_.setZero();
  for (int j = 0; j < m; ++j)
    for (int i = 0; i < n; ++i) {
      const int r = j * n + i;
      for (int k = 0; k < n; ++k) M_(r, j * n + k) += A(k, i);
      for (int l = 0; l < m; ++l) M_(r, l * n + i) += B(l, j);
      z_(r) = -C(i, j);
    }
  if (!internal::LuSolveInPlace(M_, z_, options_.singular_pivot_tolerance)) return false;
  for (int j = 0; j < m; ++j)
    for (int i = 0; i < n; ++i) X(i, j) = z_(j * n + i);
  return true;
}

}  // namespace etsdre
