// etsdre/synthesis/riccati_internal.h — pieces shared by the Riccati solvers (game_riccati.cc,
// tracking_riccati.cc): the candidate checks with a preallocated workspace, the Newton-Kleinman
// kernel and the verdict. Not part of the public API.
#pragma once

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <complex>
#include <string>

#include "game_riccati.h"
#include "lyapunov.h"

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
RiccatiStatus Judge(const CandidateMetrics& m, bool has_b2, const GameRiccatiOptions& o,
                    std::string* message);

/// Fills the metrics of P for the full equation (A, G, Q); uses checker->closed_loop.
CandidateMetrics Evaluate(CandidateChecker* checker, const Eigen::Ref<const Eigen::MatrixXd>& A,
                          const Eigen::Ref<const Eigen::MatrixXd>& G,
                          const Eigen::Ref<const Eigen::MatrixXd>& Q,
                          const Eigen::Ref<const Eigen::MatrixXd>& P);

/// Copies the metrics into the summary and sets status and message.
void ApplyVerdict(const CandidateMetrics& m, bool has_b2, const GameRiccatiOptions& o,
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

/// PBH test: an eigenvalue of A with Re >= -tol max(1, ||A||) for which [A - lambda I, B] loses
/// rank (sigma_min <= tol max(1, ||[A B]||_F)). Allocates; failure diagnosis only.
bool FindUnstabilizableMode(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double tol,
                            std::complex<double>* mode);

/// Symmetric in place: M = (M + M^T) / 2 without a temporary.
void SymmetrizeInPlace(Eigen::Ref<Eigen::MatrixXd> M);

/// max |M - M^T| and max |M| of a square matrix.
double MaxAsymmetry(const Eigen::Ref<const Eigen::MatrixXd>& M);

}  // namespace etsdre::internal
