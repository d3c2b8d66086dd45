// etsdre/synthesis/riccati/tracking_riccati.h — the game Riccati equation of the
// reference-exosystem (tracking) form, paper (5)-(6), solved block by block, warm-started and
// allocation-free.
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
// loop where the warm iteration's operator was factored (Lyapunov's theorem; any X0 > 0 will do),
// or, when that X0 no longer certifies, for X0 refined by chord solves toward the current closed
// loop's Lyapunov solution (at most three);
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
// from the last admissible P11 (internal::WarmRiccatiIterationT: chord steps with the Lyapunov
// operator factored at an earlier sample, refactored when it stops contracting fast) and fall back
// to Schur on failure (that fallback allocates; the warm path does not).
// Sizes: for 2 <= na <= 8 and nd, m, q <= 8 (options.fixed_size_kernels, the default) the whole
// solve runs on compile-time-size matrices (na fixed, nd bounded), so every product, factorization
// and triangular solve is unrolled; other sizes use the same code on dynamic matrices. The two give
// the same P to rounding (tests/tracking_riccati_test.cc).
// Stages of one Solve (internal/tracking_core.h, tracking_riccati.cc): input checks, Ad Hurwitz,
// G11 (reused while B1a, B2a, R and gamma are unchanged), P11, the coupling P12 and P22, the
// residual, the P >= 0 decision, the verdict. Options: GameRiccatiOptions, i.e. the Schur,
// Newton (warm iteration) and tracking parts (game_riccati.h).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>

#include "etsdre/synthesis/riccati/game_riccati.h"

namespace etsdre {

namespace internal {
class TrackingCoreBase;  // internal/tracking_core.h
}  // namespace internal

/// The structured solver of the file comment; a private implementation per size class.
class TrackingRiccatiSolver {
 public:
  /// na plant states, nd reference states, m control inputs, q disturbance inputs (q may be 0).
  TrackingRiccatiSolver(int na, int nd, int m, int q, const GameRiccatiOptions& options = {});
  TrackingRiccatiSolver(const TrackingRiccatiSolver& other);
  TrackingRiccatiSolver& operator=(const TrackingRiccatiSolver& other);
  TrackingRiccatiSolver(TrackingRiccatiSolver&&) noexcept;
  TrackingRiccatiSolver& operator=(TrackingRiccatiSolver&&) noexcept;
  ~TrackingRiccatiSolver();

  /// Solves for P11, P12 (and P22 when options.compute_p22, the default). See the file comment.
  const GameRiccatiSummary& Solve(const Eigen::Ref<const Eigen::MatrixXd>& Aa,
                                  const Eigen::Ref<const Eigen::MatrixXd>& Aad,
                                  const Eigen::Ref<const Eigen::MatrixXd>& Ad,
                                  const Eigen::Ref<const Eigen::MatrixXd>& B1a,
                                  const Eigen::Ref<const Eigen::MatrixXd>& B2a,
                                  const Eigen::Ref<const Eigen::MatrixXd>& Qa,
                                  const Eigen::Ref<const Eigen::MatrixXd>& R, double gamma);

  const Eigen::MatrixXd& P11() const;
  const Eigen::MatrixXd& P12() const;
  /// Valid after Solve when options.compute_p22 (default true), else zero.
  const Eigen::MatrixXd& P22() const;
  /// The assembled (na + nd) x (na + nd) P (P22 block zero when compute_p22 = false).
  const Eigen::MatrixXd& P() const;
  /// G11 = B1a R^-1 B1a^T - gamma^-2 B2a B2a^T of the last Solve.
  const Eigen::MatrixXd& G11() const;
  const GameRiccatiSummary& summary() const;
  /// The next Solve starts cold (Schur for P11).
  void ResetWarmStart();
  /// Lyapunov-operator factorizations made by the last Solve's warm iteration.
  int refactorizations() const;
  bool warm() const;
  const GameRiccatiOptions& options() const;
  /// True when this solver runs on compile-time sizes (options.fixed_size_kernels).
  bool fixed_size() const;

 private:
  std::unique_ptr<internal::TrackingCoreBase> core_;
};

}  // namespace etsdre
