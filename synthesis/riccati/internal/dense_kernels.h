// etsdre/synthesis/riccati/internal/dense_kernels.h — the small dense kernels of the Lyapunov,
// Sylvester and Riccati solvers: a branch-free finiteness test, unblocked LU with partial
// pivoting and its multi-column solve, Gauss-Jordan inversion for compile-time sizes (double or
// float), and the packed Kronecker matrix of the Lyapunov operator. With compile-time sizes the
// loops unroll; none of them allocates. Not part of the public API (not installed; tests and
// benchmarks may include it).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <type_traits>
#include <utility>

namespace etsdre::internal {

/// Every entry finite (no NaN, no Inf). Branch-free on the bits: x is not finite exactly when its
/// 11-bit exponent field e is all ones, i.e. when e + 1 has bit 11 set; OR-ing e + 1 over the
/// entries vectorizes (several times faster than Eigen's allFinite on the small matrices here).
/// M: a column-major matrix, map, block or Ref (data() and outerStride()).
template <class Derived>
bool AllFinite(const Eigen::DenseBase<Derived>& M) {
  static_assert(!(Derived::Flags & Eigen::RowMajorBit) || Derived::IsVectorAtCompileTime,
                "column-major storage expected");
  const double* data = M.derived().data();
  const Eigen::Index rows = Derived::IsRowMajor ? M.cols() : M.rows();
  const Eigen::Index cols = Derived::IsRowMajor ? M.rows() : M.cols();
  const Eigen::Index stride = M.derived().outerStride();
  std::uint64_t any = 0;
  for (Eigen::Index j = 0; j < cols; ++j) {
    const double* column = data + j * stride;
    for (Eigen::Index i = 0; i < rows; ++i)
      any |= ((std::bit_cast<std::uint64_t>(column[i]) >> 52) & 0x7ff) + 1;
  }
  return (any & 0x800) == 0;
}

/// M = P L U in place by LU with partial pivoting (right-looking, unblocked: for the small
/// systems here Eigen's blocked kernels cost more than the arithmetic), row interchange
/// k <-> pivots[k] (pivots: M.rows() entries). False when M has a non-finite entry or a pivot is
/// below singular_pivot_tolerance max |M_ij|. With compile-time sizes the loops unroll.
template <class Derived>
bool LuFactor(Eigen::MatrixBase<Derived>& M, int* pivots, double singular_pivot_tolerance) {
  constexpr int kRows = Derived::RowsAtCompileTime;
  const Eigen::Index n = kRows == Eigen::Dynamic ? M.rows() : kRows;
  if (n == 0) return true;
  if (!AllFinite(M)) return false;
  const double scale = M.cwiseAbs().maxCoeff();
  if (!(scale > 0)) return false;
  const double tiny = singular_pivot_tolerance * scale;
  for (Eigen::Index k = 0; k < n; ++k) {
    Eigen::Index p = k;
    double pivot = std::abs(M(k, k));
    for (Eigen::Index i = k + 1; i < n; ++i)
      if (std::abs(M(i, k)) > pivot) {
        pivot = std::abs(M(i, k));
        p = i;
      }
    if (!(pivot > tiny)) return false;
    pivots[k] = static_cast<int>(p);
    if (p != k) M.row(k).swap(M.row(p));
    const double inv = 1.0 / M(k, k);
    for (Eigen::Index i = k + 1; i < n; ++i) M(i, k) *= inv;
    for (Eigen::Index j = k + 1; j < n; ++j) {
      const double u = M(k, j);
      if (u == 0.0) continue;
      for (Eigen::Index i = k + 1; i < n; ++i) M(i, j) -= M(i, k) * u;
    }
  }
  return true;
}

/// Solves M X = B in place (X holds B on entry, any number of columns) with LuFactor's
/// factorization of M: the substitutions go pivot row by pivot row across all columns, each
/// update a contiguous axpy down a column. False on a non-finite X.
template <class MatLU, class Rhs>
bool LuSolveColumns(const Eigen::MatrixBase<MatLU>& LU, const int* pivots,
                    Eigen::MatrixBase<Rhs>& X) {
  constexpr int kRows = MatLU::RowsAtCompileTime;
  const Eigen::Index n = kRows == Eigen::Dynamic ? LU.rows() : kRows;
  for (Eigen::Index r = 0; r < n; ++r)  // every interchange first, as they were applied to L
    if (pivots[r] != r) X.row(r).swap(X.row(pivots[r]));
  // Row by row across all columns: one reciprocal per pivot and independent columns interleave
  // (a division per entry would sit on the dependency chain of the substitution).
  const Eigen::Index m = X.cols();
  for (Eigen::Index r = 0; r < n; ++r)  // L y = P b (unit diagonal)
    for (Eigen::Index c = 0; c < m; ++c) {
      const double x = X(r, c);
      if (x == 0.0) continue;  // the leading zeros of a sparse B (an inverse: a permutation)
      for (Eigen::Index i = r + 1; i < n; ++i) X(i, c) -= LU(i, r) * x;
    }
  for (Eigen::Index r = n - 1; r >= 0; --r) {  // U x = y
    const double inv = 1.0 / LU(r, r);
    for (Eigen::Index c = 0; c < m; ++c) {
      const double x = X(r, c) * inv;
      X(r, c) = x;
      for (Eigen::Index i = 0; i < r; ++i) X(i, c) -= LU(i, r) * x;
    }
  }
  return AllFinite(X);
}

/// Every entry of a float array finite: the bit test of AllFinite on the 8-bit exponent field.
inline bool AllFiniteFloats(const float* a, int n) {
  std::uint32_t any = 0;
  for (int i = 0; i < n; ++i) any |= ((std::bit_cast<std::uint32_t>(a[i]) >> 23) & 0xff) + 1;
  return (any & 0x100) == 0;
}

/// M^-1 in place by Gauss-Jordan elimination with partial pivoting, for a compile-time size K
/// and T = double or float: `a` holds M column-major in K columns of R >= K rows, rows K..R-1
/// zero (padding, so that R can be a multiple of the SIMD width: every update below is a
/// full-column axpy of R entries with no remainder). The pivots are those of LuFactor (the rows
/// below the diagonal evolve as in LU), so singularity is judged the same way: false when M has a
/// non-finite entry or a pivot is below singular_pivot_tolerance max |M_ij|, or when the inverse
/// is not finite. K^3 multiply-adds, the count of LuFactor plus LuSolveColumns on the identity,
/// but each in a constant-length vector loop (benchmarks/riccati_benchmark.cc, Kernel*).
/// pivots (optional, K entries): the row interchanged with row k at step k, as LuFactor's.
template <class T, int K, int R>
bool GaussJordanInverse(T* a, double singular_pivot_tolerance, int* pivots_out = nullptr) {
  static_assert(K >= 1 && R >= K, "K columns of R >= K rows");
  static_assert(std::is_same_v<T, double> || std::is_same_v<T, float>);
  using Map = Eigen::Map<const Eigen::Matrix<T, R, K>>;
  // Non-finite entries need no scan of their own: an Inf makes the scale infinite and every
  // pivot test fail, a NaN that is never a pivot reaches the inverse (checked at the end).
  const double scale = static_cast<double>(Map(a).cwiseAbs().maxCoeff());
  if (!(scale > 0) || !std::isfinite(scale)) return false;
  const T tiny = static_cast<T>(singular_pivot_tolerance * scale);
  int pivots[K];
  alignas(16) T c[R];
  for (int k = 0; k < K; ++k) {
    T* ak = a + k * R;
    int p = k;
    T best = std::abs(ak[k]);
    for (int i = k + 1; i < K; ++i)
      if (std::abs(ak[i]) > best) {
        best = std::abs(ak[i]);
        p = i;
      }
    if (!(best > tiny)) return false;
    pivots[k] = p;
    if (p != k)
      for (int j = 0; j < K; ++j) std::swap(a[j * R + k], a[j * R + p]);
    // One step on all columns at once. With c = column k minus e_k and r_j = M(k, j) / M(k, k),
    // column j -= r_j c is the whole update of column j != k, its row k included (it becomes
    // r_j); column k becomes -c / M(k, k) with M(k, k) -> 1 / M(k, k).
    const T inv = T(1) / ak[k];
    for (int i = 0; i < R; ++i) c[i] = ak[i];
    c[k] -= T(1);
    for (int j = 0; j < K; ++j) {
      if (j == k) continue;
      T* aj = a + j * R;
      const T r = aj[k] * inv;
      for (int i = 0; i < R; ++i) aj[i] -= r * c[i];
    }
    for (int i = 0; i < R; ++i) ak[i] = -inv * c[i];
    ak[k] = inv;
  }
  if (pivots_out)
    for (int k = 0; k < K; ++k) pivots_out[k] = pivots[k];
  // The row interchanges make the result M^-1 with permuted columns: undone in reverse order.
  for (int k = K - 1; k >= 0; --k)
    if (pivots[k] != k)
      for (int i = 0; i < R; ++i) std::swap(a[k * R + i], a[pivots[k] * R + i]);
  if constexpr (std::is_same_v<T, double>)
    return AllFinite(Map(a));
  else
    return AllFiniteFloats(a, K * R);
}

/// Solves M z = b in place by LU with partial pivoting (M is overwritten). False when singular.
bool LuSolveInPlace(Eigen::Ref<Eigen::MatrixXd> M, Eigen::Ref<Eigen::VectorXd> b,
                    double singular_pivot_tolerance);
/// LuFactor on a dynamic-size block.
bool LuFactorInPlace(Eigen::Ref<Eigen::MatrixXd> M, int* pivots, double singular_pivot_tolerance);
/// LuSolveColumns for one right-hand side of a dynamic-size system.
bool LuSolveFactored(const Eigen::Ref<const Eigen::MatrixXd>& LU, const int* pivots,
                     Eigen::Ref<Eigen::VectorXd> b);
/// The packed Kronecker matrix M (K x K, K = n (n + 1) / 2) of the Lyapunov operator
/// X -> A^T X + X A on symmetric X, the unknown X(i, j), i <= j, at j (j + 1) / 2 + i.
/// With compile-time sizes the loops unroll (the per-sample refactorization). row_slot
/// (optional): row r of M is stored in row row_slot[r] (M built with its rows permuted).
template <class MatA, class MatM>
void BuildPackedLyapunov(const Eigen::MatrixBase<MatA>& A, Eigen::MatrixBase<MatM>& M,
                         const int* row_slot = nullptr) {
  // Row (i, j), i <= j, of (A^T X)_ij + (X A)_ij = sum_k A_ki X_kj + sum_k X_ik A_kj.
  constexpr int kRows = MatA::RowsAtCompileTime;
  const int n = kRows == Eigen::Dynamic ? static_cast<int>(A.rows()) : kRows;
  const auto idx = [](int i, int j) { return i <= j ? j * (j + 1) / 2 + i : i * (i + 1) / 2 + j; };
  M.setZero();
  for (int j = 0; j < n; ++j)
    for (int i = 0; i <= j; ++i) {
      const int r = row_slot ? row_slot[idx(i, j)] : idx(i, j);
      for (int k = 0; k < n; ++k) {
        M(r, idx(k, j)) += A(k, i);
        M(r, idx(i, k)) += A(k, j);
      }
    }
}
/// Minv = M^-1 from LuFactor's factorization of M. False on a non-finite entry.
bool InvertFactored(const Eigen::Ref<const Eigen::MatrixXd>& LU, const int* pivots,
                    Eigen::Ref<Eigen::MatrixXd> Minv);
}  // namespace etsdre::internal
