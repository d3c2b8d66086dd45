// etsdre/synthesis/tracking_riccati.h — the game Riccati equation of the reference-exosystem
// (tracking) form, paper (5)-(6), solved block by block, warm-started and allocation-free.
//
// The augmented state X = [x; xd] (plant na, reference nd) has
//   A = [[Aa, Aad], [0, Ad]],  B1 = [B1a; 0],  B2 = [B2a; 0],  Qtilde = blkdiag(Qa, 0),
// with Ad (the reference block, e.g. -alpha I, alpha = 1e-4) Hurwitz but close to the axis. With
// G11 = B1a R^-1 B1a^T - gamma^-2 B2a B2a^T the stabilizing P = [[P11, P12], [P12^T, P22]] is
//   P11: the game ARE  Aa^T P11 + P11 Aa - P11 G11 P11 + Qa = 0 (stabilizing),
//   P12: the Sylvester equation (Aa - G11 P11)^T P12 + P12 Ad + P11 Aad = 0,
//   P22: the Lyapunov equation Ad^T P22 + P22 Ad + Aad^T P12 + P12^T Aad - P12^T G11 P12 = 0,
// and A - G P = [[Aa - G11 P11, Aad - G11 P12], [0, Ad]]. Consumers: the control
// K = R^-1 B1^T P = R^-1 B1a^T [P11 P12] and the event trigger need P11 and P12 only; the
// Lyapunov function V = X^T P X needs P22 too.
//
// Admissibility, checked on every Solve (any failure is a status, never a silent bad P):
//   * Ad Hurwitz (else "not_stabilizable": the reference modes are uncontrollable);
//   * Aa - G11 P11 Hurwitz (then A - G P is Hurwitz);
//   * residual_rel of the full (na + nd) equation <= max_residual_rel (first block row only when
//     compute_p22 = false), computed block by block (the zero blocks of A, G, Q skipped);
//   * with a B2 term (q > 0, gamma finite): the full P >= 0 (P11 >= 0 only when compute_p22 =
//   false).
// The warm path certifies instead of computing spectra where it can: Acl + s I, Acl = Aa - G11 P11
// and s = -max Re(lambda(Ad)), is Hurwitz when (Acl + s I)^T X0 + X0 (Acl + s I) < 0 (one
// Cholesky factorization) for the X0 > 0 that solves Acl0^T X0 + X0 Acl0 + I = 0 at the closed
// loop where the warm iteration's operator was factored (Lyapunov's theorem; any X0 > 0 will do);
// then max_real_closed_loop = max Re(lambda(Ad)) exactly. P >= 0 is certified by the Cholesky
// factorization of P + psd_tolerance max(1, ||P||) I (min_eig_P is then that bound,
// summary.min_eig_P_is_bound). When a certificate fails, the real Schur form or the symmetric
// eigenvalue solver decides, as on the cold path.
//
//   etsdre::TrackingRiccatiSolver solver(5, 4, 1, 2);          // allocates here only
//   for (each sample) {
//     const auto& s = solver.Solve(Aa, Aad, Ad, B1a, B2a, Qa, R, gamma);
//     if (!s.ok()) { ... s.message ... }   // P11(), P12(), P22() must not be used
//   }
// The first Solve (and any after ResetWarmStart) uses the Schur path for P11; later ones iterate
// from the last admissible P11 (internal::WarmRiccatiIteration: chord steps with the Lyapunov
// operator factored at an earlier sample, refactored when it stops contracting fast) and fall back
// to Schur on failure (that fallback allocates; the warm path does not).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "game_riccati.h"
#include "lyapunov.h"
#include "riccati_internal.h"

namespace etsdre {

class TrackingRiccatiSolver {
 public:
  /// na plant states, nd reference states, m control inputs, q disturbance inputs (q may be 0).
  TrackingRiccatiSolver(int na, int nd, int m, int q, const GameRiccatiOptions& options = {});

  /// Solves for P11, P12 (and P22 when options.compute_p22, the default). See the file comment.
  const GameRiccatiSummary& Solve(const Eigen::Ref<const Eigen::MatrixXd>& Aa,
                                  const Eigen::Ref<const Eigen::MatrixXd>& Aad,
                                  const Eigen::Ref<const Eigen::MatrixXd>& Ad,
                                  const Eigen::Ref<const Eigen::MatrixXd>& B1a,
                                  const Eigen::Ref<const Eigen::MatrixXd>& B2a,
                                  const Eigen::Ref<const Eigen::MatrixXd>& Qa,
                                  const Eigen::Ref<const Eigen::MatrixXd>& R, double gamma);

  const Eigen::MatrixXd& P11() const { return P11_; }
  const Eigen::MatrixXd& P12() const { return P12_; }
  /// Valid after Solve when options.compute_p22 (default true), else zero.
  const Eigen::MatrixXd& P22() const { return P22_; }
  /// The assembled (na + nd) x (na + nd) P (P22 block zero when compute_p22 = false).
  const Eigen::MatrixXd& P() const { return P_; }
  /// G11 = B1a R^-1 B1a^T - gamma^-2 B2a B2a^T of the last Solve.
  const Eigen::MatrixXd& G11() const { return G11_; }
  const GameRiccatiSummary& summary() const { return summary_; }
  /// The next Solve starts cold (Schur for P11).
  void ResetWarmStart() {
    warm_ = false;
    warm_iteration_.Invalidate();
  }
  /// Lyapunov-operator factorizations made by the last Solve's warm iteration.
  int refactorizations() const { return warm_iteration_.refactorizations(); }
  bool warm() const { return warm_; }
  const GameRiccatiOptions& options() const { return options_; }

 private:
  bool ValidateInputs(const Eigen::Ref<const Eigen::MatrixXd>& Aa,
                      const Eigen::Ref<const Eigen::MatrixXd>& Aad,
                      const Eigen::Ref<const Eigen::MatrixXd>& Ad,
                      const Eigen::Ref<const Eigen::MatrixXd>& B1a,
                      const Eigen::Ref<const Eigen::MatrixXd>& B2a,
                      const Eigen::Ref<const Eigen::MatrixXd>& Qa,
                      const Eigen::Ref<const Eigen::MatrixXd>& R, double gamma);
  /// Warm iteration for P11 from the last admissible one; false (with *reason) when it fails.
  bool SolveP11Warm(const Eigen::Ref<const Eigen::MatrixXd>& Aa,
                    const Eigen::Ref<const Eigen::MatrixXd>& Qa, const char** reason);
  /// max Re(lambda(Aa - G11 P11)) < -shift certified by Lyapunov (see the file comment), using
  /// warm_iteration_'s evaluation at P11_.
  bool CertifyHurwitz11(double shift);
  /// max Re(lambda) of warm_iteration_.closed_loop() by the real Schur form.
  double ClosedLoopMaxReal11();
  double MaxRealAd(const Eigen::Ref<const Eigen::MatrixXd>& Ad);

  int na_, nd_, m_, q_;
  GameRiccatiOptions options_;
  bool options_valid_ = false;
  std::string options_error_;
  GameRiccatiSummary summary_;
  bool warm_ = false;
  Eigen::MatrixXd P11_, P12_, P22_, P_, warm_P11_;
  Eigen::MatrixXd G11_, W_, C12_, C22_, GP12_, T22_;
  Eigen::MatrixXd M11_, Pshift_;           // certificate workspaces (na x na, n x n)
  Eigen::MatrixXd S12_, R12_, S22_, R22_;  // blocks (1,2), (2,2) of A^T P + P A and the residual
  Eigen::MatrixXd chol_work_;              // Cholesky tests (n x n)
  Eigen::LLT<Eigen::MatrixXd> llt_;
  internal::WarmRiccatiIteration warm_iteration_;
  SylvesterSolver sylvester_;
  SylvesterSolver sylvester_d_;  // P22 (nd x nd)
  internal::CandidateChecker check_a_, check_d_, check_full_;
};

}  // namespace etsdre
