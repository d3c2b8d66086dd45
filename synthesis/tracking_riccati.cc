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
      A_(Eigen::MatrixXd::Zero(na + nd, na + nd)),
      G_(Eigen::MatrixXd::Zero(na + nd, na + nd)),
      Q_(Eigen::MatrixXd::Zero(na + nd, na + nd)),
      llt_(m),
      newton_(na, options.linear_equation),
      sylvester_(na, nd, options.linear_equation),
      sylvester_d_(nd, nd, options.linear_equation),
      check_a_(na),
      check_d_(nd),
      check_full_(na + nd) {
  summary_.method = RiccatiMethod::kStructured;
  summary_.message.reserve(512);
}

bool TrackingRiccatiSolver::ValidateInputs(
    const Eigen::Ref<const Eigen::MatrixXd>& Aa, const Eigen::Ref<const Eigen::MatrixXd>& Aad,
    const Eigen::Ref<const Eigen::MatrixXd>& Ad, const Eigen::Ref<const Eigen::MatrixXd>& B1a,
    const Eigen::Ref<const Eigen::MatrixXd>& B2a, const Eigen::Ref<const Eigen::MatrixXd>& Qa,
    const Eigen::Ref<const Eigen::MatrixXd>& R, double gamma) {
  std::string& msg = summary_.message;
  if (!options_.IsValid(&msg)) {
    msg = "invalid options: " + msg;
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

double TrackingRiccatiSolver::ClosedLoopMaxReal11(const Eigen::Ref<const Eigen::MatrixXd>& Aa) {
  check_a_.closed_loop.noalias() = -G11_ * P11_;
  check_a_.closed_loop += Aa;
  return check_a_.MaxRealEigenvalue(check_a_.closed_loop);
}

bool TrackingRiccatiSolver::SolveP11ByNewton(const Eigen::Ref<const Eigen::MatrixXd>& Aa,
                                             const Eigen::Ref<const Eigen::MatrixXd>& Qa,
                                             const char** reason, double* max_real) {
  P11_ = warm_P11_;
  const auto outcome = newton_.Run(Aa, G11_, Qa, options_.max_newton_iterations,
                                   options_.newton_step_tolerance, P11_, &summary_.iterations);
  if (outcome != internal::NewtonKleinman::Outcome::kConverged) {
    *reason = internal::NewtonKleinman::ToString(outcome);
    return false;
  }
  *max_real = ClosedLoopMaxReal11(Aa);
  if (!(*max_real < -options_.hurwitz_tolerance * std::max(1.0, check_a_.closed_loop.norm()))) {
    *reason = "Newton converged to a non-stabilizing P11";
    return false;
  }
  if (!(check_a_.RelativeResidual(Aa, G11_, Qa, P11_, na_) <= options_.max_residual_rel)) {
    *reason = "Newton P11 residual too large";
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

  // Block (1,1): warm Newton, else (cold start or failure) the robust Schur path.
  const char* reason = nullptr;
  double max_real_11 = 0;
  if (!(warm_ && SolveP11ByNewton(Aa, Qa, &reason, &max_real_11))) {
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
      if (warm_) s.message += Format(" (after warm Newton: %s)", reason);
      return finish();
    }
    P11_ = P11;
    max_real_11 = ClosedLoopMaxReal11(Aa);
  }

  // Block (1,2): (Aa - G11 P11)^T P12 + P12 Ad + P11 Aad = 0; closed_loop = Aa - G11 P11.
  C12_.noalias() = P11_ * Aad;
  if (!sylvester_.Solve(check_a_.closed_loop, Ad, C12_, P12_)) {
    s.status = RiccatiStatus::kIllConditioned;
    s.message = "the Sylvester equation for P12 is singular";
    return finish();
  }
  // Block (2,2): Ad^T P22 + P22 Ad + Aad^T P12 + P12^T Aad - P12^T G11 P12 = 0.
  if (options_.compute_p22) {
    T22_.noalias() = Aad.transpose() * P12_;
    GP12_.noalias() = G11_ * P12_;
    C22_ = T22_ + T22_.transpose();
    C22_.noalias() -= P12_.transpose() * GP12_;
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

  // The full equation, for the residual and P >= 0.
  const int n = na_ + nd_;
  A_.topLeftCorner(na_, na_) = Aa;
  A_.topRightCorner(na_, nd_) = Aad;
  A_.bottomRightCorner(nd_, nd_) = Ad;
  G_.topLeftCorner(na_, na_) = G11_;
  Q_.topLeftCorner(na_, na_) = Qa;
  P_.topLeftCorner(na_, na_) = P11_;
  P_.topRightCorner(na_, nd_) = P12_;
  P_.bottomLeftCorner(nd_, na_) = P12_.transpose();
  P_.bottomRightCorner(nd_, nd_) = P22_;

  internal::CandidateMetrics m;
  m.finite = P_.allFinite();
  const int rows = options_.compute_p22 ? n : na_;
  m.residual_rel = m.finite ? check_full_.RelativeResidual(A_, G_, Q_, P_, rows) : NAN;
  m.max_real = std::max(max_real_11, ad_max_real);
  m.closed_loop_norm = std::max(check_a_.closed_loop.norm(), Ad.norm());
  if (options_.compute_p22) {
    m.min_eig = m.finite ? check_full_.MinEigenvalue(P_) : NAN;
    m.p_norm = P_.norm();
  } else {
    m.min_eig = m.finite ? check_a_.MinEigenvalue(P11_) : NAN;
    m.p_norm = P11_.norm();
  }
  internal::ApplyVerdict(m, has_b2, options_, &s);
  s.method = RiccatiMethod::kStructured;
  if (s.ok()) {
    warm_P11_ = P11_;
    warm_ = true;
  }
  return finish();
}

}  // namespace etsdre
