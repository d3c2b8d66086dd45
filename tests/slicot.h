// tests/slicot.h — SLICOT SB02MD (Laub's Schur-vector method, Fortran) as an independent
// reference for the continuous-time Riccati equation A^T X + X A - X G X + Q = 0 with G given
// directly (so the game's indefinite G = B1 R^-1 B1^T - gamma^-2 B2 B2^T works too). Test and
// benchmark dependency only.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cstddef>
#include <vector>

extern "C" void sb02md_(const char* dico, const char* hinv, const char* uplo, const char* scal,
                        const char* sort, const int* n, double* a, const int* lda, double* g,
                        const int* ldg, double* q, const int* ldq, double* rcond, double* wr,
                        double* wi, double* s, const int* lds, double* u, const int* ldu,
                        int* iwork, double* dwork, const int* ldwork, int* bwork, int* info,
                        std::size_t, std::size_t, std::size_t, std::size_t, std::size_t);

namespace etsdre::testing {

/// Preallocated SB02MD call (DICO = 'C', SCAL = 'G', SORT = 'S': stable eigenvalues first).
class SlicotCare {
 public:
  explicit SlicotCare(int n)
      : n_(n),
        a_(n, n),
        g_(n, n),
        q_(n, n),
        wr_(2 * n),
        wi_(2 * n),
        s_(2 * n, 2 * n),
        u_(2 * n, 2 * n),
        iwork_(2 * n),
        dwork_(std::max(2, 16 * n)),
        bwork_(2 * n) {}

  /// Returns SB02MD's INFO (0 = success); X = the stabilizing solution.
  int Solve(const Eigen::MatrixXd& A, const Eigen::MatrixXd& G, const Eigen::MatrixXd& Q,
            Eigen::MatrixXd* X, double* rcond = nullptr) {
    a_ = A;
    g_ = G;
    q_ = Q;
    const int n2 = 2 * n_, ldwork = static_cast<int>(dwork_.size());
    int info = 0;
    double rc = 0;
    sb02md_("C", "D", "U", "G", "S", &n_, a_.data(), &n_, g_.data(), &n_, q_.data(), &n_, &rc,
            wr_.data(), wi_.data(), s_.data(), &n2, u_.data(), &n2, iwork_.data(), dwork_.data(),
            &ldwork, bwork_.data(), &info, 1, 1, 1, 1, 1);
    if (rcond) *rcond = rc;
    *X = q_;
    return info;
  }

 private:
  int n_;
  Eigen::MatrixXd a_, g_, q_;
  Eigen::VectorXd wr_, wi_;
  Eigen::MatrixXd s_, u_;
  std::vector<int> iwork_;
  std::vector<double> dwork_;
  std::vector<int> bwork_;
};

}  // namespace etsdre::testing
