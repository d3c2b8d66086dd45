// etsdre/synthesis/riccati/lyapunov.h — small dense Lyapunov and Sylvester solvers that allocate
// only when constructed, so that the per-sample Riccati solve (Newton-Kleinman) never touches the
// heap.
//
//   etsdre::LyapunovSolver lyap(n);   // allocates the workspace once
//   lyap.Solve(A, C, X);              // A^T X + X A + C = 0, X symmetric; allocation-free
//   etsdre::SylvesterSolver syl(n, m);
//   syl.Solve(A, B, C, X);            // A^T X + X B + C = 0, X n x m; allocation-free
//
// Up to `kronecker_max_unknowns` unknowns the equation is solved as one dense linear system
// (the symmetric Kronecker form with n(n+1)/2 unknowns for Lyapunov, n m unknowns for Sylvester)
// by LU with partial pivoting in a preallocated matrix; above, by Bartels-Stewart (real Schur
// forms by LAPACK dgees, the quasi-triangular equation by dtrsyl). Pitfall: the sign convention
// is "+ C = 0", the form in which Newton-Kleinman and the tracking-Riccati blocks are written.
// The small dense kernels behind them (LU, Gauss-Jordan, the packed Kronecker operator, the
// finiteness test) are in internal/dense_kernels.h (not installed).
#pragma once

#include <Eigen/Core>
#include <vector>

namespace etsdre {

/// Options shared by LyapunovSolver and SylvesterSolver.
struct LinearMatrixEquationOptions {
  /// Crossover: equations with at most this many unknowns are solved in Kronecker form (dense LU,
  /// O(N^3) in the number N of unknowns); larger ones by Bartels-Stewart (O(n^3), LAPACK, with
  /// a large constant for tiny n). 55 = a 10 x 10 Lyapunov equation, where the two cost about
  /// the same with the reference LAPACK (benchmarks/riccati_benchmark.cc, docs/riccati.md).
  int kronecker_max_unknowns = 55;
  /// A Kronecker-form pivot below this fraction of the largest coefficient means the equation is
  /// singular (A has eigenvalues with lambda_i + mu_j ~ 0).
  double singular_pivot_tolerance = 1e-14;
  /// The Kronecker inverse that the warm Riccati iteration keeps on compile-time sizes
  /// (internal::PackedLyapunov, na <= 8) is formed and applied in single precision when it passes
  /// a check: for a probe v, ||M^-1 (M v) - v||_inf <= single_precision_tolerance ||v||_inf
  /// (else, or when the single-precision elimination fails, it is formed in double). The iteration
  /// computes its residuals and updates in double, so the inverse only sets how fast the chord
  /// steps contract, not what they converge to (mixed-precision iterative refinement; the
  /// single-precision Gauss-Jordan costs about half the double one, docs/riccati.md).
  bool single_precision_inverse = true;
  double single_precision_tolerance = 1e-3;
};

namespace internal {
/// Real Schur factorization workspace (LAPACK dgees without ordering).
class SchurWorkspace {
 public:
  void Resize(int n);
  /// M = U T U^T. Returns false when the QR algorithm failed.
  bool Compute(const Eigen::Ref<const Eigen::MatrixXd>& M);
  Eigen::MatrixXd T, U;

 private:
  Eigen::VectorXd wr_, wi_, work_;
  int bwork_dummy_ = 0;
};

}  // namespace internal

/// Solves A^T X + X A + C = 0 for the symmetric X (C symmetric: the Kronecker path reads its
/// upper triangle, Bartels-Stewart all of it).
class LyapunovSolver {
 public:
  explicit LyapunovSolver(int n = 0, const LinearMatrixEquationOptions& options = {});
  /// Allocates for size n (the only member that allocates).
  void Resize(int n);
  int size() const { return n_; }
  /// False when the equation is singular or the Schur factorization failed (X is then undefined).
  /// The same as Factor(A) && SolveFactored(C, X).
  bool Solve(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::MatrixXd>& C,
             Eigen::Ref<Eigen::MatrixXd> X);
  /// Factors the operator X -> A^T X + X A (Kronecker: LU of the packed system; Bartels-Stewart:
  /// the real Schur form of A) for any number of SolveFactored calls. False when singular.
  /// many_solves (Kronecker path only): also form the inverse of the packed system, so that each
  /// SolveFactored is one matrix-vector product instead of two triangular solves (worth it from
  /// a handful of solves on).
  bool Factor(const Eigen::Ref<const Eigen::MatrixXd>& A, bool many_solves = false);
  /// Solves A^T X + X A + C = 0 with the A of the last successful Factor. False on a non-finite
  /// solution (or when nothing was factored).
  bool SolveFactored(const Eigen::Ref<const Eigen::MatrixXd>& C, Eigen::Ref<Eigen::MatrixXd> X);
  bool factored() const { return factored_; }
  bool uses_kronecker() const { return kronecker_; }

 private:
  LinearMatrixEquationOptions options_;
  int n_ = 0;
  bool kronecker_ = true;
  bool factored_ = false;
  bool inverse_ = false;
  std::vector<int> index_;  // packed index of (i, j), i <= j
  std::vector<int> pivots_;
  Eigen::MatrixXd M_, Minv_, tmp_, Y_;
  Eigen::VectorXd z_, w_;
  internal::SchurWorkspace schur_;
};

/// Solves A^T X + X B + C = 0 for X (A n x n, B m x m, C and X n x m). An upper triangular B
/// (a diagonal reference block, say) is solved column by column with m n x n systems.
class SylvesterSolver {
 public:
  explicit SylvesterSolver(int n = 0, int m = 0, const LinearMatrixEquationOptions& options = {});
  void Resize(int n, int m);
  bool Solve(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::MatrixXd>& B,
             const Eigen::Ref<const Eigen::MatrixXd>& C, Eigen::Ref<Eigen::MatrixXd> X);

 private:
  LinearMatrixEquationOptions options_;
  int n_ = 0, m_ = 0;
  bool kronecker_ = true;
  Eigen::MatrixXd M_, tmp_, Y_, Mn_;
  Eigen::VectorXd z_, zn_;
  std::vector<int> pivots_n_;
  internal::SchurWorkspace schur_a_, schur_b_;
};

}  // namespace etsdre
