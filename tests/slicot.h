// tests/slicot.h — SLICOT SB02MD (Laub's Schur-vector method, Fortran) as an independent
// reference for the continuous-time Riccati equation A^T X + X A - X G X + Q = 0 with G given
// directly (so the game's indefinite G = B1 R^-1 B1^T - gamma^-2 B2 B2^T works too), and SLICOT
// BB01AD, the generator of the CAREX benchmark collection (tests/carex_test.cc). Test and
// benchmark dependency only.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cstddef>
#include <string>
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

extern "C" void bb01ad_(const char* def, int* nr, double* dpar, int* ipar, const int* bpar,
                        char* chpar, int* vec, int* n, int* m, int* p, double* a, const int* lda,
                        double* b, const int* ldb, double* c, const int* ldc, double* g,
                        const int* ldg, double* q, const int* ldq, double* x, const int* ldx,
                        double* dwork, const int* ldwork, int* info, std::size_t, std::size_t);

namespace etsdre::testing {

/// One CAREX example (Abels and Benner 1999) as SLICOT BB01AD generates it: 0 = Q + A^T X + X A
/// - X B R^-1 B^T X, with the exact X when the collection gives one (else X is empty).
struct CarexData {
  int info = 0;  ///< BB01AD's INFO (1: the example reads a data file of the collection)
  std::string note;
  Eigen::MatrixXd A, B, R, Q, X;
};

/// Example group.number with the default parameters, or with DPAR(1) = parameter.
inline CarexData Carex(int group, int number, bool defaults = true, double parameter = 0) {
  constexpr int ld = 100;
  int nr[2] = {group, number}, ipar[4] = {1, 0, 0, 0}, vec[9] = {}, n = 0, m = 0, p = 0, info = 0;
  double dpar[7] = {parameter, 0, 0, 0, 0, 0, 0};
  // B and R returned (not G), both full; Q returned formed and full.
  const int bpar[6] = {0, 1, 0, 1, 1, 0};
  char chpar[256] = {};
  std::vector<double> a(ld * ld), b(ld * ld), c(ld * ld), g(ld * ld), q(ld * ld), x(ld * ld),
      dwork(4 * ld * ld);
  const int lwork = static_cast<int>(dwork.size());
  bb01ad_(defaults ? "D" : "N", nr, dpar, ipar, bpar, chpar, vec, &n, &m, &p, a.data(), &ld,
          b.data(), &ld, c.data(), &ld, g.data(), &ld, q.data(), &ld, x.data(), &ld, dwork.data(),
          &lwork, &info, 1, 255);
  CarexData d;
  d.info = info;
  if (info != 0) return d;
  chpar[255] = '\0';
  d.note = chpar;
  d.note.erase(d.note.find_last_not_of(' ') + 1);
  const auto block = [](const std::vector<double>& v, int rows, int cols) {
    return Eigen::MatrixXd(Eigen::Map<const Eigen::MatrixXd, 0, Eigen::OuterStride<>>(
        v.data(), rows, cols, Eigen::OuterStride<>(ld)));
  };
  d.A = block(a, n, n);
  d.B = block(b, n, m);
  d.R = block(g, m, m);
  d.Q = block(q, n, n);
  if (vec[8]) d.X = block(x, n, n);
  return d;
}

}  // namespace etsdre::testing
