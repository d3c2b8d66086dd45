#include "etsdre/synthesis/riccati/game_riccati.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <complex>
#include <cstddef>
#include <vector>

#include "etsdre/synthesis/riccati/internal/riccati_internal.h"

extern "C" {
void dgees_(const char* jobvs, const char* sort, int (*select)(const double*, const double*),
            const int* n, double* a, const int* lda, int* sdim, double* wr, double* wi, double* vs,
            const int* ldvs, double* work, const int* lwork, int* bwork, int* info, std::size_t,
            std::size_t);
void dtrevc_(const char* side, const char* howmny, int* select, const int* n, const double* t,
             const int* ldt, double* vl, const int* ldvl, double* vr, const int* ldvr,
             const int* mm, int* m, double* work, int* info, std::size_t, std::size_t);
void dtrsna_(const char* job, const char* howmny, const int* select, const int* n, const double* t,
             const int* ldt, const double* vl, const int* ldvl, const double* vr, const int* ldvr,
             double* s, double* sep, const int* mm, int* m, double* work, const int* ldwork,
             int* iwork, int* info, std::size_t, std::size_t);
}

namespace etsdre {

using internal::Format;

const char* ToString(RiccatiStatus s) {
  switch (s) {
    case RiccatiStatus::kOk:
      return "ok";
    case RiccatiStatus::kInvalidInput:
      return "invalid_input";
    case RiccatiStatus::kNotStabilizable:
      return "not_stabilizable";
    case RiccatiStatus::kImaginaryAxis:
      return "imaginary_axis";
    case RiccatiStatus::kIndefinite:
      return "indefinite";
    case RiccatiStatus::kIllConditioned:
      return "ill_conditioned";
    case RiccatiStatus::kNoConvergence:
      return "no_convergence";
    case RiccatiStatus::kResidualTooLarge:
      return "residual_too_large";
  }
  return "?";
}

const char* ToString(RiccatiMethod m) {
  switch (m) {
    case RiccatiMethod::kSchur:
      return "schur";
    case RiccatiMethod::kNewton:
      return "newton";
    case RiccatiMethod::kStructured:
      return "structured";
  }
  return "?";
}

namespace {
/// false, with `what` in *error.
bool Invalid(std::string* error, const char* what) {
  if (error) *error = what;
  return false;
}
}  // namespace

bool RiccatiCheckOptions::IsValid(std::string* error) const {
  if (!(max_residual_rel > 0)) return Invalid(error, "max_residual_rel must be > 0");
  if (!(symmetry_tolerance >= 0)) return Invalid(error, "symmetry_tolerance must be >= 0");
  if (!(hurwitz_tolerance >= 0)) return Invalid(error, "hurwitz_tolerance must be >= 0");
  if (!(psd_tolerance >= 0)) return Invalid(error, "psd_tolerance must be >= 0");
  return true;
}

bool SchurRiccatiOptions::IsValid(std::string* error) const {
  if (!RiccatiCheckOptions::IsValid(error)) return false;
  if (!(imaginary_axis_tolerance >= 0))
    return Invalid(error, "imaginary_axis_tolerance must be >= 0");
  if (!(min_rcond_u11 >= 0 && min_rcond_u11 < 1))
    return Invalid(error, "min_rcond_u11 must be in [0, 1)");
  if (!(near_axis_margin >= 1)) return Invalid(error, "near_axis_margin must be >= 1");
  if (max_balancing_sweeps < 0) return Invalid(error, "max_balancing_sweeps must be >= 0");
  if (schur_refinement_steps < 0) return Invalid(error, "schur_refinement_steps must be >= 0");
  if (!(stabilizability_tolerance > 0))
    return Invalid(error, "stabilizability_tolerance must be > 0");
  if (linear_equation.kronecker_max_unknowns < 0)
    return Invalid(error, "linear_equation.kronecker_max_unknowns must be >= 0");
  if (!(linear_equation.singular_pivot_tolerance >= 0))
    return Invalid(error, "linear_equation.singular_pivot_tolerance must be >= 0");
  if (!(linear_equation.single_precision_tolerance > 0 &&
        linear_equation.single_precision_tolerance < 1))
    return Invalid(error, "linear_equation.single_precision_tolerance must be in (0, 1)");
  return true;
}

bool NewtonRiccatiOptions::IsValid(std::string* error) const {
  if (max_newton_iterations < 1) return Invalid(error, "max_newton_iterations must be >= 1");
  if (!(newton_step_tolerance > 0)) return Invalid(error, "newton_step_tolerance must be > 0");
  if (!(warm_residual_target > 0)) return Invalid(error, "warm_residual_target must be > 0");
  if (!(chord_refresh_ratio > 0 && chord_refresh_ratio < 1))
    return Invalid(error, "chord_refresh_ratio must be in (0, 1)");
  return true;
}

bool TrackingRiccatiOptions::IsValid(std::string*) const { return true; }

bool GameRiccatiOptions::IsValid(std::string* error) const {
  return SchurRiccatiOptions::IsValid(error) && NewtonRiccatiOptions::IsValid(error) &&
         TrackingRiccatiOptions::IsValid(error);
}

std::string GameRiccatiSummary::BriefReport() const {
  return Format(
      "Riccati: %s (%s%s), residual_rel %.2e, min eig P %s%.3e, max Re eig(A-GP) %.3e, "
      "%d iterations, %.2e s%s%s",
      ToString(status), ToString(method), fell_back ? ", after Newton fell back" : "", residual_rel,
      min_eig_P_is_bound ? ">= " : "", min_eig_P, max_real_closed_loop, iterations, seconds,
      message.empty() ? "" : ": ", message.c_str());
}

bool HasDisturbanceTerm(const GameRiccatiProblem& p) {
  return p.B2.cols() > 0 && std::isfinite(p.gamma);
}

namespace {

bool CheckShape(const Eigen::MatrixXd& M, const char* key, Eigen::Index rows, Eigen::Index cols,
                std::string* error) {
  if (M.rows() != rows || M.cols() != cols) {
    *error = Format("key '%s': expected a %ld x %ld matrix, got %ld x %ld", key, long(rows),
                    long(cols), long(M.rows()), long(M.cols()));
    return false;
  }
  for (Eigen::Index j = 0; j < M.cols(); ++j)
    for (Eigen::Index i = 0; i < M.rows(); ++i)
      if (!std::isfinite(M(i, j))) {
        *error = Format("key '%s': expected finite numbers, entry (%ld, %ld) is %g", key, long(i),
                        long(j), M(i, j));
        return false;
      }
  return true;
}

bool CheckSymmetric(const Eigen::MatrixXd& M, const char* key, double tol, std::string* error) {
  const double asym = internal::MaxAsymmetry(M);
  const double scale = M.size() ? M.cwiseAbs().maxCoeff() : 0.0;
  if (asym > tol * std::max(1.0, scale)) {
    *error = Format("key '%s': expected a symmetric matrix (max |%s - %s^T| = %.3e)", key, key, key,
                    asym);
    return false;
  }
  return true;
}

struct Stopwatch {
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
};

int SelectStable(const double* wr, const double* /*wi*/) { return *wr < 0.0 ? 1 : 0; }

/// Diagonal D (powers of 2) so that rows and columns of the Hamiltonian of the transformed
/// equation x -> D x (A <- D^-1 A D, G <- D^-1 G D^-1, Q <- D Q D) have balanced 1-norms.
Eigen::VectorXd BalanceInPlace(Eigen::MatrixXd& A, Eigen::MatrixXd& G, Eigen::MatrixXd& Q,
                               int max_sweeps) {
  const Eigen::Index n = A.rows();
  Eigen::VectorXd d = Eigen::VectorXd::Ones(n);
  for (int sweep = 0; sweep < max_sweeps; ++sweep) {
    bool changed = false;
    for (Eigen::Index i = 0; i < n; ++i) {
      const double c = A.col(i).lpNorm<1>() - std::abs(A(i, i)) + Q.col(i).lpNorm<1>();
      const double r = A.row(i).lpNorm<1>() - std::abs(A(i, i)) + G.row(i).lpNorm<1>();
      if (!(c > 0) || !(r > 0)) continue;
      const double f = std::exp2(std::round(0.5 * std::log2(r / c)));
      if (f == 1.0 || c * f + r / f >= 0.95 * (c + r)) continue;
      A.col(i) *= f;
      A.row(i) /= f;
      G.row(i) /= f;
      G.col(i) /= f;
      Q.row(i) *= f;
      Q.col(i) *= f;
      d(i) *= f;
      changed = true;
    }
    if (!changed) break;
  }
  return d;
}

/// Diagnoses a failure: not_stabilizable when (A, B1) has an uncontrollable mode with Re >= 0.
bool DiagnoseStabilizability(const GameRiccatiProblem& p, const SchurRiccatiOptions& o,
                             GameRiccatiSummary* s) {
  std::complex<double> mode;
  if (!internal::FindUnstabilizableMode(p.A, p.B1, o.stabilizability_tolerance, &mode))
    return false;
  s->status = RiccatiStatus::kNotStabilizable;
  s->message = Format("(A, B1) is not stabilizable: the mode lambda = %.6g%+.6gi is uncontrollable",
                      mode.real(), mode.imag());
  return true;
}

}  // namespace

bool ValidateGameRiccatiProblem(const GameRiccatiProblem& p, const SchurRiccatiOptions& o,
                                std::string* error) {
  std::string local;
  if (!error) error = &local;
  if (!o.IsValid(error)) {
    *error = "invalid options: " + *error;
    return false;
  }
  const Eigen::Index n = p.A.rows();
  if (n == 0 || p.A.cols() != n) {
    *error = Format("key 'A': expected a non-empty square matrix, got %ld x %ld", long(p.A.rows()),
                    long(p.A.cols()));
    return false;
  }
  if (!CheckShape(p.A, "A", n, n, error)) return false;
  if (p.B1.rows() != n || p.B1.cols() == 0) {
    *error = Format("key 'B1': expected a %ld x m matrix with m >= 1, got %ld x %ld", long(n),
                    long(p.B1.rows()), long(p.B1.cols()));
    return false;
  }
  const Eigen::Index m = p.B1.cols();
  if (!CheckShape(p.B1, "B1", n, m, error)) return false;
  if (p.B2.size() > 0 && !CheckShape(p.B2, "B2", n, p.B2.cols(), error)) return false;
  if (!CheckShape(p.Q, "Q", n, n, error) || !CheckShape(p.R, "R", m, m, error)) return false;
  if (!CheckSymmetric(p.Q, "Q", o.symmetry_tolerance, error) ||
      !CheckSymmetric(p.R, "R", o.symmetry_tolerance, error))
    return false;
  const Eigen::LLT<Eigen::MatrixXd> llt(p.R);
  if (llt.info() != Eigen::Success) {
    const double lmin = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(p.R).eigenvalues()(0);
    *error = Format("key 'R': expected a positive definite matrix (lambda_min(R) = %.3e)", lmin);
    return false;
  }
  if (!(p.gamma > 0)) {
    *error = Format("key 'gamma': expected a number > 0 (or absent for +inf), got %g", p.gamma);
    return false;
  }
  return true;
}

Eigen::MatrixXd GameRiccatiG(const GameRiccatiProblem& p) {
  const Eigen::LLT<Eigen::MatrixXd> llt(p.R);
  const Eigen::MatrixXd W = llt.matrixL().solve(p.B1.transpose());  // L^-1 B1^T
  Eigen::MatrixXd G = W.transpose() * W;
  if (HasDisturbanceTerm(p)) G.noalias() -= (p.B2 * p.B2.transpose()) / (p.gamma * p.gamma);
  internal::SymmetrizeInPlace(G);
  return G;
}

namespace {

/// The rounding test of SchurRiccatiOptions::near_axis_margin on the real Schur form T of the
/// Hamiltonian (n2 x n2, eigenvalues wr + i wi, hnorm = ||H||_F): min over the eigenvalues with
/// |Re| <= near of |Re lambda_i| s_i / (u hnorm), 0 when one of them has s_i < u^(1/4) (or LAPACK
/// fails). s_i = |y_i^H x_i| for unit left and right eigenvectors (dtrevc, dtrsna).
double NearAxisMargin(const Eigen::MatrixXd& T, const Eigen::VectorXd& wr, double hnorm,
                      double near) {
  const int n2 = static_cast<int>(T.rows());
  Eigen::MatrixXd vl(n2, n2), vr(n2, n2);
  std::vector<double> work(3 * n2), s(n2), sep(n2);
  int m = 0, info = 0, ldwork = 1, unused = 0;  // SELECT, IWORK: not referenced here
  dtrevc_("B", "A", &unused, &n2, T.data(), &n2, vl.data(), &n2, vr.data(), &n2, &n2, &m,
          work.data(), &info, 1, 1);
  if (info != 0) return 0;
  dtrsna_("E", "A", &unused, &n2, T.data(), &n2, vl.data(), &n2, vr.data(), &n2, s.data(),
          sep.data(), &n2, &m, work.data(), &ldwork, &unused, &info, 1, 1);
  if (info != 0) return 0;
  const double u = std::numeric_limits<double>::epsilon() / 2;
  double margin = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n2; ++i) {
    if (std::abs(wr(i)) > near) continue;
    if (!(s[i] >= std::pow(u, 0.25))) return 0;
    margin = std::min(margin, std::abs(wr(i)) * s[i] / (u * hnorm));
  }
  return margin;
}

/// The Schur path once the problem is known valid and G formed.
void SolveBySchur(const GameRiccatiProblem& p, const Eigen::MatrixXd& G,
                  const SchurRiccatiOptions& o, Eigen::MatrixXd* P, GameRiccatiSummary* s) {
  const int n = static_cast<int>(p.A.rows());
  s->method = RiccatiMethod::kSchur;
  // Scaling P = sigma P~: Q~ = Q / sigma, G~ = sigma G, so that ||Q~|| = ||G~||.
  double sigma = 1.0;
  const double qn = p.Q.norm(), gn = G.norm();
  if (o.scale && qn > 0 && gn > 0) sigma = std::sqrt(qn / gn);
  Eigen::MatrixXd As = p.A, Gs = G * sigma, Qs = p.Q / sigma;
  Eigen::VectorXd d = Eigen::VectorXd::Ones(n);
  if (o.balance) d = BalanceInPlace(As, Gs, Qs, o.max_balancing_sweeps);

  const int n2 = 2 * n;
  Eigen::MatrixXd H(n2, n2);
  H << As, -Gs, -Qs, -As.transpose();
  const double hnorm = H.norm();
  Eigen::MatrixXd U(n2, n2);
  Eigen::VectorXd wr(n2), wi(n2);
  std::vector<int> bwork(n2);
  int sdim = 0, info = 0, lwork = -1;
  double query = 0;
  dgees_("V", "S", &SelectStable, &n2, H.data(), &n2, &sdim, wr.data(), wi.data(), U.data(), &n2,
         &query, &lwork, bwork.data(), &info, 1, 1);
  lwork = std::max(static_cast<int>(query), 3 * n2);
  std::vector<double> work(lwork);
  dgees_("V", "S", &SelectStable, &n2, H.data(), &n2, &sdim, wr.data(), wi.data(), U.data(), &n2,
         work.data(), &lwork, bwork.data(), &info, 1, 1);
  P->resize(0, 0);
  if (info != 0 && info != n2 + 2) {
    s->status = RiccatiStatus::kNoConvergence;
    s->message = Format("dgees failed on the Hamiltonian (info = %d)", info);
    return;
  }
  double closest = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n2; ++i) closest = std::min(closest, std::abs(wr(i)));
  const bool near_axis = closest <= o.imaginary_axis_tolerance * hnorm;
  // H now holds the real Schur form T.
  if (near_axis && std::isfinite(o.near_axis_margin))
    s->axis_margin = NearAxisMargin(H, wr, hnorm, o.imaginary_axis_tolerance * hnorm);
  const bool resolved = sdim == n && s->axis_margin > o.near_axis_margin;
  if ((near_axis && !resolved) || sdim != n) {
    if (DiagnoseStabilizability(p, o, s)) return;
    s->status = RiccatiStatus::kImaginaryAxis;
    s->message = Format(
        "the Hamiltonian has eigenvalues on or near the imaginary axis (min |Re| = %.3e, "
        "%.3e relative, %d of %d stable): no stabilizing solution%s",
        closest, closest / hnorm, sdim, n2, HasDisturbanceTerm(p) ? " (gamma below gamma*?)" : "");
    return;
  }
  // P~ = U21 U11^-1, i.e. U11^T P~ = U21^T (P~ symmetric).
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu(U.topLeftCorner(n, n).transpose());
  s->rcond_u11 = lu.rcond();
  if (!(s->rcond_u11 >= o.min_rcond_u11)) {
    if (DiagnoseStabilizability(p, o, s)) return;
    s->status = RiccatiStatus::kIllConditioned;
    s->message = Format("U11 is ill-conditioned (rcond = %.3e < min_rcond_u11 = %.3e)",
                        s->rcond_u11, o.min_rcond_u11);
    return;
  }
  Eigen::MatrixXd Ps = lu.solve(U.bottomLeftCorner(n, n).transpose());
  internal::SymmetrizeInPlace(Ps);
  // Undo the balancing and the scaling: P = sigma D^-1 P^ D^-1.
  const Eigen::VectorXd dinv = d.cwiseInverse();
  *P = sigma * (dinv.asDiagonal() * Ps * dinv.asDiagonal());

  internal::CandidateChecker checker(n);
  internal::CandidateMetrics m = internal::Evaluate(&checker, p.A, G, p.Q, *P);
  if (o.schur_refinement_steps > 0 && m.finite) {
    Eigen::MatrixXd Pr = *P;
    internal::NewtonKleinman newton(n, o.linear_equation);
    int its = 0;
    newton.Run(p.A, G, p.Q, o.schur_refinement_steps, 0.0, Pr, &its);
    const internal::CandidateMetrics mr = internal::Evaluate(&checker, p.A, G, p.Q, Pr);
    if (mr.finite && mr.residual_rel < m.residual_rel && mr.max_real < 0) {
      *P = Pr;
      m = mr;
      s->iterations = its;
    }
  }
  if (near_axis) {
    // The split was certified by the rounding test above, and lambda(A - G P) are the stable
    // eigenvalues it certified (as close to the axis): A - G P Hurwitz means max Re < 0 here,
    // not max Re < -hurwitz_tolerance ||A - G P||_F.
    SchurRiccatiOptions certified = o;
    certified.hurwitz_tolerance = 0;
    internal::ApplyVerdict(m, HasDisturbanceTerm(p), certified, s);
  } else {
    internal::ApplyVerdict(m, HasDisturbanceTerm(p), o, s);
  }
  if (near_axis && s->ok())
    s->message = Format(
        "ok; warning: Hamiltonian eigenvalues within imaginary_axis_tolerance of the axis (min "
        "|Re| = %.3e, %.3e relative) are off it by %.3g times the rounding bound u ||H||_F / s_i "
        "(axis_margin, > near_axis_margin = %g): P is the stabilizing solution, but a "
        "perturbation of the Hamiltonian of relative size about %.1e could put them on the axis",
        closest, closest / hnorm, s->axis_margin, o.near_axis_margin,
        s->axis_margin * std::numeric_limits<double>::epsilon() / 2);
  // A candidate rejected for numerical reasons (not stabilizing, residual too large) is often an
  // uncontrollable mode on or near the imaginary axis: the PBH test names it.
  if (s->status == RiccatiStatus::kIllConditioned || s->status == RiccatiStatus::kResidualTooLarge)
    DiagnoseStabilizability(p, o, s);
}

}  // namespace

GameRiccatiSummary SolveGameRiccati(const GameRiccatiProblem& p, const SchurRiccatiOptions& o,
                                    Eigen::MatrixXd* P) {
  const Stopwatch clock;
  GameRiccatiSummary s;
  P->resize(0, 0);
  if (!ValidateGameRiccatiProblem(p, o, &s.message)) {
    s.status = RiccatiStatus::kInvalidInput;
  } else {
    SolveBySchur(p, GameRiccatiG(p), o, P, &s);
  }
  s.seconds = clock.seconds();
  return s;
}

GameRiccatiSummary SolveGameRiccatiNewton(const GameRiccatiProblem& p, const Eigen::MatrixXd& P0,
                                          const GameRiccatiOptions& o, Eigen::MatrixXd* P) {
  const Stopwatch clock;
  GameRiccatiSummary s;
  s.method = RiccatiMethod::kNewton;
  P->resize(0, 0);
  // The Newton options first (ValidateGameRiccatiProblem checks the Schur ones).
  const bool newton_valid = o.NewtonRiccatiOptions::IsValid(&s.message);
  if (!newton_valid) s.message = "invalid options: " + s.message;
  if (!newton_valid || !ValidateGameRiccatiProblem(p, o, &s.message)) {
    s.status = RiccatiStatus::kInvalidInput;
    s.seconds = clock.seconds();
    return s;
  }
  const int n = static_cast<int>(p.A.rows());
  const Eigen::MatrixXd G = GameRiccatiG(p);
  std::string reason;
  if (P0.size() == 0) {
    reason = "no initial guess";
  } else if (P0.rows() != n || P0.cols() != n) {
    s.status = RiccatiStatus::kInvalidInput;
    s.message = Format("key 'P0': expected a %d x %d matrix, got %ld x %ld", n, n, long(P0.rows()),
                       long(P0.cols()));
    s.seconds = clock.seconds();
    return s;
  } else if (!P0.allFinite()) {
    reason = "P0 has non-finite entries";
  } else {
    *P = P0;
    internal::SymmetrizeInPlace(*P);
    internal::NewtonKleinman newton(n, o.linear_equation);
    const auto outcome = newton.Run(p.A, G, p.Q, o.max_newton_iterations, o.newton_step_tolerance,
                                    *P, &s.iterations);
    if (outcome == internal::NewtonKleinman::Outcome::kConverged) {
      internal::CandidateChecker checker(n);
      internal::ApplyVerdict(internal::Evaluate(&checker, p.A, G, p.Q, *P), HasDisturbanceTerm(p),
                             o, &s);
      if (s.ok()) {
        s.seconds = clock.seconds();
        return s;
      }
      reason = Format("%s: %s", ToString(s.status), s.message.c_str());
    } else {
      reason = internal::NewtonKleinman::ToString(outcome);
      s.status = RiccatiStatus::kNoConvergence;
      s.message = reason;
    }
  }
  if (!o.newton_fallback_to_schur && P0.size() != 0) {
    s.message = "Newton failed (" + reason + "); fallback to Schur disabled";
    s.seconds = clock.seconds();
    return s;
  }
  const int newton_iterations = s.iterations;
  s = GameRiccatiSummary{};
  SolveBySchur(p, G, o, P, &s);
  s.fell_back = P0.size() != 0;
  s.iterations += newton_iterations;
  s.message = "Newton from P0 failed (" + reason + "), Schur fallback: " + s.message;
  s.seconds = clock.seconds();
  return s;
}

}  // namespace etsdre
