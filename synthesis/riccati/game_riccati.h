// etsdre/synthesis/riccati/game_riccati.h — the game (H-infinity) algebraic Riccati equation
//
//   A^T P + P A - P (B1 R^-1 B1^T - gamma^-2 B2 B2^T) P + Q = 0                     (paper eq. (8))
//
// and its stabilizing solution P (A - G P Hurwitz, G = B1 R^-1 B1^T - gamma^-2 B2 B2^T). With
// gamma = +inf or a B2 with no columns it is the LQR CARE. Two entry points:
//   * SolveGameRiccati: robust. Scaled and balanced Hamiltonian, ordered real Schur form (LAPACK
//     dgees), P = U21 U11^-1 with a conditioning check of U11, one Newton refinement step.
//   * SolveGameRiccatiNewton: fast. Newton-Kleinman from an initial guess P0 (the previous
//     sample's solution), falling back to the robust path when it fails (summary says so).
// Every result is checked: all entries finite, relative residual, A - G P Hurwitz and, when a B2
// term is present, P >= 0 (otherwise gamma is below gamma*, see gamma_star.h). A failed check is a
// status, never an exception or a silent bad P.
//
//   etsdre::GameRiccatiProblem p{A, B1, B2, Q, R, /*gamma=*/5.0};
//   Eigen::MatrixXd P;
//   const etsdre::GameRiccatiSummary s = etsdre::SolveGameRiccati(p, {}, &P);
//   if (!s.ok()) std::cerr << s.BriefReport() << "\n";   // P must not be used
//
// For the reference-exosystem (tracking) form use TrackingRiccatiSolver (tracking_riccati.h).
#pragma once

#include <Eigen/Core>
#include <limits>
#include <string>

#include "etsdre/synthesis/riccati/lyapunov.h"

namespace etsdre {

/// What became of a Riccati solve. Words in ToString() are those of the `etsdre care` JSON.
enum class RiccatiStatus {
  kOk,                ///< "ok": P is the stabilizing solution and passed every check.
  kInvalidInput,      ///< "invalid_input": dimensions, non-finite entries, Q or R not symmetric,
                      ///< R not positive definite, gamma <= 0, or invalid options.
  kNotStabilizable,   ///< "not_stabilizable": (A, B1) has an uncontrollable mode with Re >= 0.
  kImaginaryAxis,     ///< "imaginary_axis": the Hamiltonian has eigenvalues on (or within
                      ///< imaginary_axis_tolerance of) the imaginary axis: no stabilizing solution
                      ///< (for the game: gamma is below gamma*).
  kIndefinite,        ///< "indefinite": a stabilizing P exists but is not >= 0 while a B2 term is
                      ///< present: gamma is below gamma*, the game has no saddle point.
  kIllConditioned,    ///< "ill_conditioned": U11 nearly singular, or the computed P failed the
                      ///< stabilizing check for numerical reasons (close to gamma*, say).
  kNoConvergence,     ///< "no_convergence": Newton did not converge and fallback was disabled, or
                      ///< an eigenvalue iteration failed.
  kResidualTooLarge,  ///< "residual_too_large": residual_rel > max_residual_rel.
};
const char* ToString(RiccatiStatus s);

/// How the reported P was obtained.
enum class RiccatiMethod {
  kSchur,       ///< "schur": ordered real Schur form of the Hamiltonian.
  kNewton,      ///< "newton": Newton-Kleinman from an initial guess.
  kStructured,  ///< "structured": TrackingRiccatiSolver (block (1,1) by Newton or Schur, then a
                ///< Sylvester and a Lyapunov equation).
};
const char* ToString(RiccatiMethod m);

/// The acceptance checks every Riccati solver applies to a candidate P (the verdict).
struct RiccatiCheckOptions {
  /// Accept P only if ||res||_F / (||Q||_F + ||A^T P + P A||_F + ||P G P||_F) <= this.
  double max_residual_rel = 1e-8;
  /// Q and R must satisfy max|M - M^T| <= symmetry_tolerance * max(1, max|M|).
  double symmetry_tolerance = 1e-10;
  /// A - G P is Hurwitz if max Re(lambda) < -hurwitz_tolerance * max(1, ||A - G P||_F).
  double hurwitz_tolerance = 1e-13;
  /// With a B2 term, P >= 0 means lambda_min(P) >= -psd_tolerance * max(1, ||P||_F).
  double psd_tolerance = 1e-10;

  bool IsValid(std::string* error) const;
};

/// Options of the robust path, SolveGameRiccati: the ordered real Schur form of the scaled and
/// balanced Hamiltonian, with the acceptance checks.
struct SchurRiccatiOptions : RiccatiCheckOptions {
  /// A Hamiltonian eigenvalue with |Re| <= imaginary_axis_tolerance * ||H||_F (H scaled and
  /// balanced) counts as on the imaginary axis.
  double imaginary_axis_tolerance = 1e-10;
  /// When some eigenvalue is within imaginary_axis_tolerance of the axis, the solve still goes
  /// on if exactly n are stable and each such eigenvalue lambda_i is off the axis by more
  /// than rounding explains: |Re lambda_i| s_i > near_axis_margin * u * ||H||_F and
  /// s_i >= u^(1/4), with s_i its reciprocal condition number (LAPACK dtrsna) and u = 2^-53
  /// (docs/riccati.md, "Eigenvalues near the imaginary axis"). The smallest ratio is reported as
  /// GameRiccatiSummary::axis_margin, and an accepted P carries a warning in the message.
  /// +inf: every eigenvalue within imaginary_axis_tolerance is refused.
  double near_axis_margin = 4.0;
  /// U11 with reciprocal condition number (1-norm estimate) below this is "ill_conditioned": P
  /// would carry a relative error of about eps / rcond.
  double min_rcond_u11 = 1e-12;
  /// Equilibrate ||Q|| and ||G|| by P = s P~ before forming the Hamiltonian.
  bool scale = true;
  /// Symplectic diagonal balancing of the Hamiltonian (powers of 2, x -> D x).
  bool balance = true;
  /// Sweeps of the balancing iteration.
  int max_balancing_sweeps = 20;
  /// Newton steps applied to the Schur solution (kept only if the residual decreases).
  int schur_refinement_steps = 1;
  /// Relative tolerance of the PBH test used to diagnose "not_stabilizable" after a failure.
  double stabilizability_tolerance = 1e-9;
  /// Lyapunov and Sylvester solvers (Kronecker / Bartels-Stewart crossover); also those of the
  /// Newton iterations and of the structured solve's P12 and P22.
  LinearMatrixEquationOptions linear_equation;

  bool IsValid(std::string* error) const;
};

/// Options of the Newton-Kleinman iterations: SolveGameRiccatiNewton from a guess P0, and the
/// warm chord/Newton iteration for P11 of TrackingRiccatiSolver.
struct NewtonRiccatiOptions {
  /// Newton-Kleinman iteration cap (also of the warm iteration).
  int max_newton_iterations = 25;
  /// Newton stops when ||P_{k+1} - P_k||_F <= newton_step_tolerance * ||P_{k+1}||_F. The residual
  /// of P_{k+1} is exactly -(P_{k+1} - P_k) G (P_{k+1} - P_k), so 1e-6 means a relative
  /// residual of about 1e-12 (and P_{k+1} is then accurate to about that, relative). The final
  /// acceptance is max_residual_rel on the true residual.
  double newton_step_tolerance = 1e-6;
  /// TrackingRiccatiSolver's warm path (chord/Newton iteration for P11, see tracking_riccati.h)
  /// stops once the relative residual of block (1,1) is at most this.
  double warm_residual_target = 1e-14;
  /// ... and refactors the Lyapunov operator at the current iterate (a Newton step) when a step
  /// with the kept factorization reduced the residual by less than this factor.
  double chord_refresh_ratio = 0.05;
  /// When Newton fails (singular step, no convergence, or a failed check), solve by Schur.
  bool newton_fallback_to_schur = true;

  bool IsValid(std::string* error) const;
};

/// Options of the structured tracking solve (TrackingRiccatiSolver, tracking_riccati.h) itself.
struct TrackingRiccatiOptions {
  /// Compute lambda_min(P) with a symmetric eigenvalue solver on every solve. When false
  /// (default) P >= 0 is certified by a Cholesky factorization of
  /// P + psd_tolerance max(1, ||P||_F) I, and min_eig_P then holds that certified lower bound
  /// (summary.min_eig_P_is_bound); the eigenvalue solver runs only when the certificate fails.
  bool exact_min_eigenvalue = false;
  /// Also compute P22 (needed for V = X^T P X and for the check P >= 0 of the full P). When
  /// false, only P11 >= 0 is checked and residual_rel covers the first block row [P11 P12] of
  /// the equation.
  bool compute_p22 = true;
  /// Run on compile-time-size matrices when 2 <= na <= 8, nd, m, q <= 8 and
  /// na (na + 1) / 2 <= linear_equation.kronecker_max_unknowns (about 2.5 times as fast on the
  /// per-sample path; the same P to the residual target, and step for step the same iteration
  /// with linear_equation.single_precision_inverse = false). false: the dynamic-size
  /// implementation for every size.
  bool fixed_size_kernels = true;

  bool IsValid(std::string* error) const;
};

/// Every option of the three solvers, for callers that use all of them (SolveGameRiccatiNewton,
/// TrackingRiccatiSolver, FindGammaStar, the controller): each part is a base, so
/// `options.max_residual_rel` and `options.compute_p22` read as before, and a
/// GameRiccatiOptions passes wherever one solver's options are expected.
struct GameRiccatiOptions : SchurRiccatiOptions, NewtonRiccatiOptions, TrackingRiccatiOptions {
  /// Every part valid (the first failure's message).
  bool IsValid(std::string* error) const;
};

/// Outcome of one solve.
struct GameRiccatiSummary {
  RiccatiStatus status = RiccatiStatus::kInvalidInput;
  std::string message;
  RiccatiMethod method = RiccatiMethod::kSchur;
  /// ||A^T P + P A - P G P + Q||_F / (||Q||_F + ||A^T P + P A||_F + ||P G P||_F).
  double residual_rel = std::numeric_limits<double>::quiet_NaN();
  /// lambda_min(P), or a certified lower bound of it when min_eig_P_is_bound.
  double min_eig_P = std::numeric_limits<double>::quiet_NaN();
  /// min_eig_P is the bound -psd_tolerance max(1, ||P||_F) certified by Cholesky, not
  /// lambda_min itself (TrackingRiccatiSolver with exact_min_eigenvalue = false).
  bool min_eig_P_is_bound = false;
  /// max Re(lambda(A - G P)).
  double max_real_closed_loop = std::numeric_limits<double>::quiet_NaN();
  /// Newton iterations (including refinement steps of the Schur path).
  int iterations = 0;
  /// Wall time of the solve.
  double seconds = 0;
  /// Newton was tried and failed, the reported P comes from the Schur path.
  bool fell_back = false;
  /// Reciprocal condition estimate of U11 (Schur path), NaN otherwise.
  double rcond_u11 = std::numeric_limits<double>::quiet_NaN();
  /// Schur path with an eigenvalue within imaginary_axis_tolerance of the axis: min over those
  /// eigenvalues of |Re lambda_i| s_i / (u ||H||_F) (see near_axis_margin; 0 when one has
  /// s_i < u^(1/4)); NaN when no eigenvalue was that close.
  double axis_margin = std::numeric_limits<double>::quiet_NaN();

  bool ok() const { return status == RiccatiStatus::kOk; }
  std::string BriefReport() const;
};

/// One game Riccati equation. B2 may have 0 columns; gamma = +inf drops the B2 term.
struct GameRiccatiProblem {
  Eigen::MatrixXd A, B1, B2, Q, R;
  double gamma = std::numeric_limits<double>::infinity();
};

/// Checks dimensions, finiteness, symmetry of Q and R, R > 0, gamma > 0. The message names the
/// key as the `etsdre care` JSON does: "key 'Q': expected a symmetric matrix (max |Q - Q^T| = …)".
bool ValidateGameRiccatiProblem(const GameRiccatiProblem& p, const SchurRiccatiOptions& o,
                                std::string* error);

/// True when the B2 term is present (B2 has columns and gamma is finite): then P >= 0 is required.
bool HasDisturbanceTerm(const GameRiccatiProblem& p);

/// G = B1 R^-1 B1^T - gamma^-2 B2 B2^T (symmetric). The problem must be valid.
Eigen::MatrixXd GameRiccatiG(const GameRiccatiProblem& p);

/// Robust path (see the file comment). On failure *P holds the rejected candidate when one was
/// formed (for diagnosis only), else it is empty.
GameRiccatiSummary SolveGameRiccati(const GameRiccatiProblem& p, const SchurRiccatiOptions& o,
                                    Eigen::MatrixXd* P);

/// Fast path: Newton-Kleinman A_k = A - G P_k, A_k^T P_{k+1} + P_{k+1} A_k + Q + P_k G P_k = 0 from
/// P0, then the checks; on failure (and with newton_fallback_to_schur) the Schur path, with
/// summary.fell_back = true and the reason in the message. An empty P0 means "no guess": Schur.
GameRiccatiSummary SolveGameRiccatiNewton(const GameRiccatiProblem& p, const Eigen::MatrixXd& P0,
                                          const GameRiccatiOptions& o, Eigen::MatrixXd* P);

}  // namespace etsdre
