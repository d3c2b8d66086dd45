#include "tracking_riccati.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

namespace etsdre {

using internal::Format;

TrackingRiccatiSolver::TrackingRiccatiSolver(int na, int nd, int m, int q,
                                             const GameRiccatiOptions& options)
    : na_(na),
      nd_(nd),
      m_(m),
      q_(q),
      options_(options),
      P11_(Eigen::MatrixXd::Zero(na, na)),
      P12_(Eigen::MatrixXd::Zero(na, nd)),
      P22_(Eigen::MatrixXd::Zero(nd, nd)),
      P_(Eigen::MatrixXd::Zero(na + nd, na + nd)),
      warm_P11_(Eigen::MatrixXd::Zero(na, na)),
      G11_(na, na),
      W_(m, na),
      C12_(na, nd),
      C22_(nd, nd),
      GP12_(na, nd),
      T22_(nd, nd),
      M11_(na, na),
      Pshift_(na + nd, na + nd),
      S12_(na, nd),
      R12_(na, nd),
      S22_(nd, nd),
      R22_(nd, nd),
      chol_work_(na + nd, na + nd),
      llt_(m),
      warm_iteration_(na, options.linear_equation),
      sylvester_(na, nd, options.linear_equation),
      sylvester_d_(nd, nd, options.linear_equation),
      check_a_(na),
      check_d_(nd),
      check_full_(na + nd) {
  summary_.method = RiccatiMethod::kStructured;
  summary_.message.reserve(512);
  options_valid_ = options_.IsValid(&options_error_);
  if (!options_valid_) options_error_ = "invalid options: " + options_error_;
}

bool TrackingRiccatiSolver::ValidateInputs(
    const Eigen::Ref<const Eigen::MatrixXd>& Aa, const Eigen::Ref<const Eigen::MatrixXd>& Aad,
    const Eigen::Ref<const Eigen::MatrixXd>& Ad, const Eigen::Ref<const Eigen::MatrixXd>& B1a,
    const Eigen::Ref<const Eigen::MatrixXd>& B2a, const Eigen::Ref<const Eigen::MatrixXd>& Qa,
    const Eigen::Ref<const Eigen::MatrixXd>& R, double gamma) {
  std::string& msg = summary_.message;
  if (!options_valid_) {  // checked once, in the constructor (options_ cannot change)
    msg = options_error_;
    return false;
  }
  struct Item {
    const char* key;
    const Eigen::Ref<const Eigen::MatrixXd>* M;
    int rows, cols;
  };
  const Item items[] = {{"Aa", &Aa, na_, na_},  {"Aad", &Aad, na_, nd_}, {"Ad", &Ad, nd_, nd_},
                        {"B1a", &B1a, na_, m_}, {"B2a", &B2a, na_, q_},  {"Qa", &Qa, na_, na_},
                        {"R", &R, m_, m_}};
  for (const Item& it : items) {
    if (it.M->rows() != it.rows || it.M->cols() != it.cols) {
      msg = Format("%s: expected %d x %d, got %ld x %ld", it.key, it.rows, it.cols,
                   long(it.M->rows()), long(it.M->cols()));
      return false;
    }
    if (!it.M->allFinite()) {
      msg = Format("%s: expected finite numbers", it.key);
      return false;
    }
  }
  for (const Item* it : {&items[5], &items[6]}) {
    const double asym = internal::MaxAsymmetry(*it->M);
    const double scale = it->M->size() ? it->M->cwiseAbs().maxCoeff() : 0.0;
    if (asym > options_.symmetry_tolerance * std::max(1.0, scale)) {
      msg = Format("%s: expected a symmetric matrix (max |%s - %s^T| = %.3e)", it->key, it->key,
                   it->key, asym);
      return false;
    }
  }
  llt_.compute(R);
  if (llt_.info() != Eigen::Success) {
    msg = "R: expected a positive definite matrix (Cholesky failed)";
    return false;
  }
  if (!(gamma > 0)) {
    msg = Format("gamma: expected a number > 0 (or +inf), got %g", gamma);
    return false;
  }
  return true;
}

double TrackingRiccatiSolver::MaxRealAd(const Eigen::Ref<const Eigen::MatrixXd>& Ad) {
  bool upper_triangular = true;
  for (int j = 0; j < nd_ && upper_triangular; ++j)
    for (int i = j + 1; i < nd_; ++i)
      if (Ad(i, j) != 0.0) {
        upper_triangular = false;
        break;
      }
  if (upper_triangular)
    return nd_ ? Ad.diagonal().maxCoeff() : -std::numeric_limits<double>::infinity();
  return check_d_.MaxRealEigenvalue(Ad);
}

double TrackingRiccatiSolver::ClosedLoopMaxReal11() {
  return check_a_.MaxRealEigenvalue(warm_iteration_.closed_loop());
}

bool TrackingRiccatiSolver::CertifyHurwitz11(double shift) {
  // X0 > 0 and (Acl + s I)^T X0 + X0 (Acl + s I) < 0 make Acl + s I Hurwitz (Lyapunov). X0 is
  // the warm iteration's: the solution of Acl0^T X0 + X0 Acl0 + I = 0 at a nearby closed loop.
  if (na_ == 0) return true;
  const Eigen::MatrixXd* X0 = warm_iteration_.LyapunovCertificate();
  if (!X0) return false;
  const Eigen::MatrixXd& Acl = warm_iteration_.closed_loop();
  internal::SmallGemm(true, false, -1.0, Acl, *X0, 0.0, M11_);
  for (int j = 0; j < na_; ++j)  // -(Acl^T X0 + X0 Acl) - 2 s X0, symmetric
    for (int i = 0; i <= j; ++i)
      M11_(i, j) = M11_(j, i) = M11_(i, j) + M11_(j, i) - 2.0 * shift * (*X0)(i, j);
  return internal::CholeskySucceeds(M11_, chol_work_);
}

bool TrackingRiccatiSolver::SolveP11Warm(const Eigen::Ref<const Eigen::MatrixXd>& Aa,
                                         const Eigen::Ref<const Eigen::MatrixXd>& Qa,
                                         const char** reason) {
  P11_ = warm_P11_;
  const auto outcome = warm_iteration_.Run(
      Aa, G11_, Qa, options_.max_newton_iterations, options_.warm_residual_target,
      options_.chord_refresh_ratio, P11_, &summary_.iterations);
  if (outcome != internal::WarmRiccatiIteration::Outcome::kConverged) {
    *reason = internal::WarmRiccatiIteration::ToString(outcome);
    return false;
  }
  return true;
}

const GameRiccatiSummary& TrackingRiccatiSolver::Solve(
    const Eigen::Ref<const Eigen::MatrixXd>& Aa, const Eigen::Ref<const Eigen::MatrixXd>& Aad,
    const Eigen::Ref<const Eigen::MatrixXd>& Ad, const Eigen::Ref<const Eigen::MatrixXd>& B1a,
    const Eigen::Ref<const Eigen::MatrixXd>& B2a, const Eigen::Ref<const Eigen::MatrixXd>& Qa,
    const Eigen::Ref<const Eigen::MatrixXd>& R, double gamma) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto finish = [&]() -> const GameRiccatiSummary& {
    summary_.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return summary_;
  };
  GameRiccatiSummary& s = summary_;
  s.status = RiccatiStatus::kInvalidInput;
  s.method = RiccatiMethod::kStructured;
  s.fell_back = false;
  s.min_eig_P_is_bound = false;
  s.iterations = 0;
  s.residual_rel = s.min_eig_P = s.max_real_closed_loop = s.rcond_u11 =
      std::numeric_limits<double>::quiet_NaN();
  if (!ValidateInputs(Aa, Aad, Ad, B1a, B2a, Qa, R, gamma)) return finish();

  const double ad_max_real = MaxRealAd(Ad);
  if (!(ad_max_real < -options_.hurwitz_tolerance * std::max(1.0, Ad.norm()))) {
    s.status = RiccatiStatus::kNotStabilizable;
    s.message = Format(
        "the reference block Ad is not Hurwitz (max Re(lambda) = %.6e): its modes are "
        "uncontrollable",
        ad_max_real);
    return finish();
  }
  const bool has_b2 = q_ > 0 && std::isfinite(gamma);
  // G11 = (L^-1 B1a^T)^T (L^-1 B1a^T) - gamma^-2 B2a B2a^T with R = L L^T.
  W_ = B1a.transpose();
  llt_.matrixL().solveInPlace(W_);
  G11_.noalias() = W_.transpose() * W_;
  if (has_b2) G11_.noalias() -= (1.0 / (gamma * gamma)) * (B2a * B2a.transpose());

  // Block (1,1): warm iteration, else (cold start or failure) the robust Schur path. A chord
  // iteration can converge to a non-stabilizing solution of the equation: the warm P11 is kept
  // only if Aa - G11 P11 is Hurwitz (certified when possible, else by its Schur form).
  const internal::WarmRiccatiIteration& w = warm_iteration_;
  const char* reason = nullptr;
  bool warm_ok = warm_ && SolveP11Warm(Aa, Qa, &reason);
  double max_real = std::numeric_limits<double>::quiet_NaN(), closed_loop_norm = 0;
  const auto margin = [&] { return options_.hurwitz_tolerance * std::max(1.0, closed_loop_norm); };
  if (warm_ok) {
    closed_loop_norm = std::max(w.closed_loop().norm(), Ad.norm());
    if (nd_ > 0 && -ad_max_real >= margin() && CertifyHurwitz11(-ad_max_real)) {
      max_real = ad_max_real;  // spec(A - G P) = spec(Acl) u spec(Ad), Acl's part certified
    } else {
      max_real = std::max(ClosedLoopMaxReal11(), ad_max_real);
      if (!(max_real < -margin())) {
        warm_ok = false;
        reason = "the warm iteration converged to a non-stabilizing P11";
      }
    }
  }
  if (!warm_ok) {
    if (warm_ && !options_.newton_fallback_to_schur) {
      s.status = RiccatiStatus::kNoConvergence;
      s.message = Format("block (1,1): %s; fallback to Schur disabled", reason);
      return finish();
    }
    Eigen::MatrixXd P11;
    const GameRiccatiSummary s11 = SolveGameRiccati(
        GameRiccatiProblem{Aa, B1a, B2a, Qa, R, q_ > 0 ? gamma : INFINITY}, options_, &P11);
    s.fell_back = warm_;
    s.iterations += s11.iterations;
    s.rcond_u11 = s11.rcond_u11;
    if (!s11.ok()) {
      s.status = s11.status;
      s.residual_rel = s11.residual_rel;
      s.min_eig_P = s11.min_eig_P;
      s.max_real_closed_loop = s11.max_real_closed_loop;
      s.message = std::string("block (1,1): ") + s11.message;
      if (warm_) s.message += Format(" (after the warm iteration: %s)", reason);
      return finish();
    }
    P11_ = P11;
    warm_iteration_.Invalidate();  // its factorization belongs to another equation
    warm_iteration_.Evaluate(Aa, G11_, Qa, P11_);
    closed_loop_norm = std::max(w.closed_loop().norm(), Ad.norm());
    max_real = std::max(ClosedLoopMaxReal11(), ad_max_real);
  }
  const Eigen::MatrixXd& Acl = w.closed_loop();  // Aa - G11 P11

  // Block (1,2): Acl^T P12 + P12 Ad + P11 Aad = 0.
  internal::SmallGemm(false, false, 1.0, P11_, Aad, 0.0, C12_);
  if (!sylvester_.Solve(Acl, Ad, C12_, P12_)) {
    s.status = RiccatiStatus::kIllConditioned;
    s.message = "the Sylvester equation for P12 is singular";
    return finish();
  }
  internal::SmallGemm(false, false, 1.0, G11_, P12_, 0.0, GP12_);
  // Block (2,2): Ad^T P22 + P22 Ad + Aad^T P12 + P12^T Aad - P12^T G11 P12 = 0.
  internal::SmallGemm(true, false, 1.0, Aad, P12_, 0.0, T22_);
  if (options_.compute_p22) {
    C22_ = T22_ + T22_.transpose();
    internal::SmallGemm(true, false, -1.0, P12_, GP12_, 1.0, C22_);
    // As a Sylvester equation: column by column when Ad is triangular (the usual -alpha I).
    if (!sylvester_d_.Solve(Ad, Ad, C22_, P22_)) {
      s.status = RiccatiStatus::kIllConditioned;
      s.message = "the Lyapunov equation for P22 is singular";
      return finish();
    }
    internal::SymmetrizeInPlace(P22_);
  } else {
    P22_.setZero();
  }
  P_.topLeftCorner(na_, na_) = P11_;
  P_.topRightCorner(na_, nd_) = P12_;
  P_.bottomLeftCorner(nd_, na_) = P12_.transpose();
  P_.bottomRightCorner(nd_, nd_) = P22_;

  // The residual of the full equation, block by block (A21 = 0, G and Q only in block (1,1)):
  //   (A^T P + P A)_12 = Aa^T P12 + P11 Aad + P12 Ad,  (P G P)_12 = P11 G11 P12,
  //   (A^T P + P A)_22 = Aad^T P12 + P12^T Aad + Ad^T P22 + P22 Ad,  (P G P)_22 = P12^T G11 P12.
  // Frobenius norms of the symmetric whole: |X11|^2 + 2 |X12|^2 + |X22|^2 (first block row:
  // |X11|^2 + |X12|^2).
  internal::CandidateMetrics m;
  m.finite = P_.allFinite();
  S12_ = C12_;
  internal::SmallGemm(true, false, 1.0, Aa, P12_, 1.0, S12_);
  internal::SmallGemm(false, false, 1.0, P12_, Ad, 1.0, S12_);
  internal::SmallGemm(true, false, 1.0, w.GP(), P12_, 0.0, R12_);  // (P G P)_12 = P11 G11 P12
  const double pgp12 = R12_.squaredNorm();
  R12_ = S12_ - R12_;
  double res2 = w.residual_norm * w.residual_norm, sym2 = w.lyapunov_norm * w.lyapunov_norm,
         pgp2 = w.pgp_norm * w.pgp_norm;
  const double weight12 = options_.compute_p22 ? 2.0 : 1.0;
  res2 += weight12 * R12_.squaredNorm();
  sym2 += weight12 * S12_.squaredNorm();
  pgp2 += weight12 * pgp12;
  if (options_.compute_p22) {
    S22_ = T22_ + T22_.transpose();
    internal::SmallGemm(true, false, 1.0, Ad, P22_, 1.0, S22_);
    internal::SmallGemm(false, false, 1.0, P22_, Ad, 1.0, S22_);
    internal::SmallGemm(true, false, 1.0, P12_, GP12_, 0.0, R22_);  // (P G P)_22
    pgp2 += R22_.squaredNorm();
    R22_ = S22_ - R22_;
    res2 += R22_.squaredNorm();
    sym2 += S22_.squaredNorm();
  }
  const double den = w.q_norm + std::sqrt(sym2) + std::sqrt(pgp2);
  m.residual_rel = m.finite ? (den > 0 ? std::sqrt(res2) / den : std::sqrt(res2)) : NAN;
  m.max_real = max_real;
  m.closed_loop_norm = closed_loop_norm;

  // P >= 0: Cholesky of P + delta I certifies lambda_min(P) > -delta; eigenvalues otherwise.
  const Eigen::MatrixXd& Pc = options_.compute_p22 ? P_ : P11_;
  m.p_norm = Pc.norm();
  const double delta = options_.psd_tolerance * std::max(1.0, m.p_norm);
  bool psd_certified = false;
  if (m.finite && !options_.exact_min_eigenvalue && Pc.rows() > 0) {
    Eigen::Ref<Eigen::MatrixXd> shifted = Pshift_.topLeftCorner(Pc.rows(), Pc.cols());
    shifted = Pc;
    shifted.diagonal().array() += delta;
    psd_certified = internal::CholeskySucceeds(shifted, chol_work_);
  }
  if (psd_certified) {
    m.min_eig = -delta;
  } else {
    m.min_eig = !m.finite              ? NAN
                : options_.compute_p22 ? check_full_.MinEigenvalue(P_)
                                       : check_a_.MinEigenvalue(P11_);
  }
  internal::ApplyVerdict(m, has_b2, options_, &s);
  s.min_eig_P_is_bound = psd_certified;
  s.method = RiccatiMethod::kStructured;
  if (s.ok()) {
    warm_P11_ = P11_;
    warm_ = true;
  }
  return finish();
}

}  // namespace etsdre
