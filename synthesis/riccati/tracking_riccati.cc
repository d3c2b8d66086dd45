#include "etsdre/synthesis/riccati/tracking_riccati.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <vector>

#include "etsdre/synthesis/riccati/lyapunov.h"
#include "etsdre/synthesis/riccati/internal/riccati_internal.h"

namespace etsdre {
namespace internal {
namespace {

/// The structured solve for a compile-time plant size NA (2..kMaxFixedSize, with nd bounded by
/// kMaxFixedSize) or for any size (NA = Eigen::Dynamic). One code for both: with NA fixed the
/// matrices below have compile-time sizes or bounds, so Eigen unrolls every product (Gemm),
/// the Cholesky and LU loops have constant trip counts, and nothing is dispatched at run time.
template <int NA>
class TrackingCore final : public TrackingCoreBase {
 public:
  static constexpr bool kFixed = NA != Eigen::Dynamic;
  static constexpr int kMaxSmall = kFixed ? kMaxFixedSize : Eigen::Dynamic;  // nd, m, q
  static constexpr int kMaxN = kFixed ? NA + kMaxFixedSize : Eigen::Dynamic;
  using MatA = Eigen::Matrix<double, NA, NA>;  // na x na
  using MatAD = Eigen::Matrix<double, NA, Eigen::Dynamic, 0, NA, kMaxSmall>;
  using MatD =
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxSmall, kMaxSmall>;   // nd
  using MatN = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxN, kMaxN>;  // n

  TrackingCore(int na, int nd, int m, int q, const GameRiccatiOptions& o);
  std::unique_ptr<TrackingCoreBase> Clone() const override {
    return std::make_unique<TrackingCore>(*this);
  }
  void Solve(const TrackingInputs& in) override;
  void ResetWarmStart() override {
    warm = false;
    warm_iteration_.Invalidate();
  }
  int refactorizations() const override { return warm_iteration_.refactorizations(); }
  bool fixed_size() const override { return kFixed; }

 private:
  bool ValidateInputs(const TrackingInputs& in);
  /// max Re(lambda(Aa - G11 P11)) < -shift certified by Lyapunov (see tracking_riccati.h),
  /// using warm_iteration_'s evaluation at p11_.
  bool CertifyHurwitz11(double shift);
  /// Acl^T P12 + P12 Ad + C12 = 0: one LU factorization and all columns at once when
  /// Ad = d I, else SylvesterSolver (column by column for a triangular Ad, Kronecker or
  /// Bartels-Stewart otherwise).
  bool SolveP12(const MatA& Acl);
  double MaxRealAd();
  void Publish();

  int na_, nd_, m_, q_;
  bool options_valid_ = false;
  std::string options_error_;
  MatA aa_, qa_, g11_, p11_, warm_p11_, m11_, lu_;
  MatAD aad_, c12_, p12_, gp12_, s12_, r12_;
  MatD ad_, c22_, p22_, t22_, s22_, r22_;
  MatN p_, pshift_;
  std::vector<int> pivots_;
  MatD rldl_;  // R = L D L^T by PositiveDefiniteInPlace: d_j on the diagonal, L(i, j) d_j below
  MatAD wt_;   // B1a, then W^T = B1a L^-T D^-1/2 (na x m)
  MatAD b2_;   // B2a (na x q)
  // The B1a, R and gamma from which g11_ was last built, with b2_ (inputs that passed
  // validation; wt_ and rldl_ are overwritten by their factors): a solve with the same ones
  // (bitwise) skips their checks and the construction of G11.
  MatAD last_b1_;
  MatD last_r_;
  double last_gamma_ = 0;
  bool g11_valid_ = false;   // g11_ belongs to last_*
  bool g11_reused_ = false;  // this solve reuses it
  bool ad_scalar_ = false;   // Ad = d I
  WarmRiccatiIterationT<NA> warm_iteration_;
  SylvesterSolver sylvester_;    // P12 when Ad is not triangular
  SylvesterSolver sylvester_d_;  // P22 (nd x nd)
  CandidateChecker check_a_, check_d_, check_full_;
};

template <int NA>
TrackingCore<NA>::TrackingCore(int na, int nd, int m, int q, const GameRiccatiOptions& o)
    : na_(na),
      nd_(nd),
      m_(m),
      q_(q),
      aa_(na, na),
      qa_(na, na),
      g11_(na, na),
      p11_(MatA::Zero(na, na)),
      warm_p11_(MatA::Zero(na, na)),
      m11_(na, na),
      lu_(na, na),
      aad_(na, nd),
      c12_(na, nd),
      p12_(MatAD::Zero(na, nd)),
      gp12_(na, nd),
      s12_(na, nd),
      r12_(na, nd),
      ad_(nd, nd),
      c22_(nd, nd),
      p22_(MatD::Zero(nd, nd)),
      t22_(nd, nd),
      s22_(nd, nd),
      r22_(nd, nd),
      p_(MatN::Zero(na + nd, na + nd)),
      pshift_(na + nd, na + nd),
      pivots_(static_cast<std::size_t>(na), 0),
      rldl_(m, m),
      wt_(na, m),
      b2_(na, q),
      last_b1_(na, m),
      last_r_(m, m),
      warm_iteration_(na, o.linear_equation),
      sylvester_(na, nd, o.linear_equation),
      sylvester_d_(nd, nd, o.linear_equation),
      check_a_(na),
      check_d_(nd),
      check_full_(na + nd) {
  options = o;
  summary.method = RiccatiMethod::kStructured;
  summary.message.reserve(512);
  options_valid_ = options.IsValid(&options_error_);
  if (!options_valid_) options_error_ = "invalid options: " + options_error_;
  P11 = p11_;
  P12 = p12_;
  P22 = p22_;
  P = p_;
  G11 = Eigen::MatrixXd::Zero(na, na);
}

template <int NA>
bool TrackingCore<NA>::ValidateInputs(const TrackingInputs& in) {
  std::string& msg = summary.message;
  if (!options_valid_) {  // checked once, in the constructor (options cannot change)
    msg = options_error_;
    return false;
  }
  struct Item {
    const char* key;
    const Eigen::Ref<const Eigen::MatrixXd>* M;
    int rows, cols;
  };
  const Item items[] = {{"Aa", &in.Aa, na_, na_},  {"Aad", &in.Aad, na_, nd_},
                        {"Ad", &in.Ad, nd_, nd_},  {"B1a", &in.B1a, na_, m_},
                        {"B2a", &in.B2a, na_, q_}, {"Qa", &in.Qa, na_, na_},
                        {"R", &in.R, m_, m_}};
  for (const Item& it : items)
    if (it.M->rows() != it.rows || it.M->cols() != it.cols) {
      msg = Format("%s: expected %d x %d, got %ld x %ld", it.key, it.rows, it.cols,
                   long(it.M->rows()), long(it.M->cols()));
      return false;
    }
  // The checks run on the solver's own copies (compile-time sizes or bounds: unrolled).
  aa_ = in.Aa;
  aad_ = in.Aad;
  ad_ = in.Ad;
  qa_ = in.Qa;
  g11_reused_ = g11_valid_ && in.gamma == last_gamma_ && in.B1a == last_b1_ && in.B2a == b2_ &&
                in.R == last_r_;
  if (!g11_reused_) {
    g11_valid_ = false;
    wt_ = in.B1a;
    b2_ = in.B2a;
    rldl_ = in.R;
  }
  // B1a, B2a and R equal to inputs that passed these checks pass them again.
  const bool finite[] = {AllFinite(aa_),
                         AllFinite(aad_),
                         AllFinite(ad_),
                         g11_reused_ || AllFinite(wt_),
                         g11_reused_ || AllFinite(b2_),
                         AllFinite(qa_),
                         g11_reused_ || AllFinite(rldl_)};
  for (int i = 0; i < 7; ++i)
    if (!finite[i]) {
      msg = Format("%s: expected finite numbers", items[i].key);
      return false;
    }
  const auto symmetric = [&](const auto& M, const char* key) {
    const double asym = MaxAsymmetry(M);
    const double scale = M.size() ? M.cwiseAbs().maxCoeff() : 0.0;
    if (asym <= options.symmetry_tolerance * std::max(1.0, scale)) return true;
    msg = Format("%s: expected a symmetric matrix (max |%s - %s^T| = %.3e)", key, key, key, asym);
    return false;
  };
  if (!symmetric(qa_, "Qa")) return false;
  if (!g11_reused_) {
    if (!symmetric(rldl_, "R")) return false;
    if (!PositiveDefiniteInPlace(rldl_)) {
      msg = "R: expected a positive definite matrix (Cholesky failed)";
      return false;
    }
  }
  if (!(in.gamma > 0)) {
    msg = Format("gamma: expected a number > 0 (or +inf), got %g", in.gamma);
    return false;
  }
  return true;
}

template <int NA>
double TrackingCore<NA>::MaxRealAd() {
  bool upper_triangular = true;
  for (int j = 0; j < nd_ && upper_triangular; ++j)
    for (int i = j + 1; i < nd_; ++i)
      if (ad_(i, j) != 0.0) {
        upper_triangular = false;
        break;
      }
  if (upper_triangular)
    return nd_ ? ad_.diagonal().maxCoeff() : -std::numeric_limits<double>::infinity();
  return check_d_.MaxRealEigenvalue(ad_);
}

template <int NA>
bool TrackingCore<NA>::CertifyHurwitz11(double shift) {
  // X0 > 0 and (Acl + s I)^T X0 + X0 (Acl + s I) < 0 make Acl + s I Hurwitz (Lyapunov). X0 is
  // the warm iteration's: the solution of Acl0^T X0 + X0 Acl0 + I = 0 at a nearby closed loop.
  // When X0 fails (the kept operator has aged over several samples), a refinement of X0 toward
  // the closed loop at hand (a chord solve, not a Schur form) usually certifies it; at most
  // three are tried.
  if (na_ == 0) return true;
  const MatA& Acl = warm_iteration_.closed_loop();
  const auto certifies = [&](const MatA& X) {
    Gemm<true, false>(-1.0, Acl, X, 0.0, m11_);
    for (int j = 0; j < na_; ++j)  // -(Acl^T X + X Acl) - 2 s X, symmetric
      for (int i = 0; i <= j; ++i)
        m11_(i, j) = m11_(j, i) = m11_(i, j) + m11_(j, i) - 2.0 * shift * X(i, j);
    return PositiveDefiniteInPlace(m11_);
  };
  const MatA* X0 = warm_iteration_.LyapunovCertificate();
  if (!X0) return false;
  if (certifies(*X0)) return true;
  for (int refinement = 0; refinement < 3; ++refinement) {
    const MatA* X = warm_iteration_.RefineCertificate(Acl);
    if (!X) return false;
    if (certifies(*X)) return true;
  }
  return false;
}

template <int NA>
bool TrackingCore<NA>::SolveP12(const MatA& Acl) {
  if (nd_ == 0) return true;
  if (!ad_scalar_) return sylvester_.Solve(Acl, ad_, c12_, p12_);
  // (Acl^T + d I) P12 = -C12: one factorization, every column at once.
  lu_ = Acl.transpose();
  lu_.diagonal().array() += ad_(0, 0);
  if (!LuFactor(lu_, pivots_.data(), options.linear_equation.singular_pivot_tolerance))
    return false;
  p12_ = -c12_;
  return LuSolveColumns(lu_, pivots_.data(), p12_);
}

template <int NA>
void TrackingCore<NA>::Publish() {
  P11 = p11_;
  P12 = p12_;
  P22 = p22_;
  P = p_;
  G11 = g11_;
}

template <int NA>
void TrackingCore<NA>::Solve(const TrackingInputs& in) {
  const auto& [Aa, Aad, Ad, B1a, B2a, Qa, R, gamma] = in;
  const auto t0 = std::chrono::steady_clock::now();
  GameRiccatiSummary& s = summary;
  const auto finish = [&](bool publish) {
    if (publish) Publish();
    s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  s.status = RiccatiStatus::kInvalidInput;
  s.method = RiccatiMethod::kStructured;
  s.fell_back = false;
  s.min_eig_P_is_bound = false;
  s.iterations = 0;
  s.residual_rel = s.min_eig_P = s.max_real_closed_loop = s.rcond_u11 =
      std::numeric_limits<double>::quiet_NaN();
  if (!ValidateInputs(in)) return finish(false);  // copies Aa, Aad, Ad, B1a, B2a, Qa, R

  ad_scalar_ = nd_ > 0;
  for (int j = 0; j < nd_ && ad_scalar_; ++j)
    for (int i = 0; i < nd_; ++i)
      if (i == j ? ad_(i, i) != ad_(0, 0) : ad_(i, j) != 0.0) {
        ad_scalar_ = false;
        break;
      }
  const double ad_max_real = ad_scalar_ ? ad_(0, 0) : MaxRealAd();
  const double ad_norm = ad_.norm();
  if (!(ad_max_real < -options.hurwitz_tolerance * std::max(1.0, ad_norm))) {
    s.status = RiccatiStatus::kNotStabilizable;
    s.message = Format(
        "the reference block Ad is not Hurwitz (max Re(lambda) = %.6e): its modes are "
        "uncontrollable",
        ad_max_real);
    return finish(false);
  }
  const bool has_b2 = q_ > 0 && std::isfinite(gamma);
  // G11 = W^T W - gamma^-2 B2a B2a^T with W = D^-1/2 L^-1 B1a^T (R = L D L^T), so that
  // W^T W = B1a R^-1 B1a^T: W^T = B1a L^-T D^-1/2 by column operations on the copy of B1a
  // (unit-L substitution, then column r scaled by 1 / sqrt(d_r)), G11 a sum of rank-one terms.
  if (!g11_reused_) {
    for (int r = 0; r < m_; ++r) {
      const double d = rldl_(r, r);
      for (int i = r + 1; i < m_; ++i) wt_.col(i) -= (rldl_(i, r) / d) * wt_.col(r);
      wt_.col(r) /= std::sqrt(d);
    }
    g11_.setZero();
    for (int r = 0; r < m_; ++r) g11_.noalias() += wt_.col(r) * wt_.col(r).transpose();
    if (has_b2) {
      m11_.setZero();
      for (int c = 0; c < q_; ++c) m11_.noalias() += b2_.col(c) * b2_.col(c).transpose();
      g11_ += (-1.0 / (gamma * gamma)) * m11_;
    }
    last_b1_ = B1a;
    last_r_ = R;
    last_gamma_ = gamma;
    g11_valid_ = true;
  }

  // Block (1,1): warm iteration, else (cold start or failure) the robust Schur path. A chord
  // iteration can converge to a non-stabilizing solution of the equation: the warm P11 is kept
  // only if Aa - G11 P11 is Hurwitz (certified when possible, else by its Schur form).
  const WarmRiccatiIterationT<NA>& w = warm_iteration_;
  const char* reason = nullptr;
  bool warm_ok = false;
  if (warm) {
    p11_ = warm_p11_;
    const auto outcome = warm_iteration_.Run(aa_, g11_, qa_, options.max_newton_iterations,
                                             options.warm_residual_target,
                                             options.chord_refresh_ratio, p11_, &s.iterations);
    warm_ok = outcome == WarmRiccatiIteration::Outcome::kConverged;
    if (!warm_ok) reason = WarmRiccatiIteration::ToString(outcome);
  }
  double max_real = std::numeric_limits<double>::quiet_NaN(), closed_loop_norm = 0;
  const auto margin = [&] { return options.hurwitz_tolerance * std::max(1.0, closed_loop_norm); };
  if (warm_ok) {
    closed_loop_norm = std::max(w.closed_loop().norm(), ad_norm);
    if (nd_ > 0 && -ad_max_real >= margin() && CertifyHurwitz11(-ad_max_real)) {
      max_real = ad_max_real;  // spec(A - G P) = spec(Acl) u spec(Ad), Acl's part certified
    } else {
      max_real = std::max(check_a_.MaxRealEigenvalue(w.closed_loop()), ad_max_real);
      if (!(max_real < -margin())) {
        warm_ok = false;
        reason = "the warm iteration converged to a non-stabilizing P11";
      }
    }
  }
  if (!warm_ok) {
    if (warm && !options.newton_fallback_to_schur) {
      s.status = RiccatiStatus::kNoConvergence;
      s.message = Format("block (1,1): %s; fallback to Schur disabled", reason);
      return finish(false);
    }
    Eigen::MatrixXd P11_schur;
    const GameRiccatiSummary s11 = SolveGameRiccati(
        GameRiccatiProblem{Aa, B1a, B2a, Qa, R, q_ > 0 ? gamma : INFINITY}, options, &P11_schur);
    s.fell_back = warm;
    s.iterations += s11.iterations;
    s.rcond_u11 = s11.rcond_u11;
    if (!s11.ok()) {
      s.status = s11.status;
      s.residual_rel = s11.residual_rel;
      s.min_eig_P = s11.min_eig_P;
      s.max_real_closed_loop = s11.max_real_closed_loop;
      s.message = std::string("block (1,1): ") + s11.message;
      if (warm) s.message += Format(" (after the warm iteration: %s)", reason);
      return finish(false);
    }
    p11_ = P11_schur;
    warm_iteration_.Invalidate();  // its factorization belongs to another equation
    warm_iteration_.Evaluate(aa_, g11_, qa_, p11_);
    closed_loop_norm = std::max(w.closed_loop().norm(), ad_norm);
    max_real = std::max(check_a_.MaxRealEigenvalue(w.closed_loop()), ad_max_real);
  }
  const MatA& Acl = w.closed_loop();  // Aa - G11 P11

  // Block (1,2): Acl^T P12 + P12 Ad + P11 Aad = 0. When C12 = P11 Aad vanishes (Aad = 0: the
  // reference does not drive the plant error, as for a depth reference of a vehicle whose
  // dynamics do not depend on depth), P12 = 0 and P22 = 0 exactly: the Sylvester and Lyapunov
  // operators are nonsingular (Acl and Ad are Hurwitz here), their right sides are zero, and so
  // are the residual's blocks (1,2) and (2,2).
  Gemm<false, false>(1.0, p11_, aad_, 0.0, c12_);
  const bool uncoupled = c12_.isZero(0.0);
  if (uncoupled) {
    p12_.setZero();
    p22_.setZero();
  } else {
    if (!SolveP12(Acl)) {
      s.status = RiccatiStatus::kIllConditioned;
      s.message = "the Sylvester equation for P12 is singular";
      return finish(true);
    }
    Gemm<false, false>(1.0, g11_, p12_, 0.0, gp12_);
    // Block (2,2): Ad^T P22 + P22 Ad + Aad^T P12 + P12^T Aad - P12^T G11 P12 = 0.
    Gemm<true, false>(1.0, aad_, p12_, 0.0, t22_);
    Gemm<true, false>(1.0, p12_, gp12_, 0.0, r22_);  // (P G P)_22 = P12^T G11 P12
    if (options.compute_p22) {
      c22_ = t22_ + t22_.transpose() - r22_;
      if (ad_scalar_) {  // 2 d P22 + C22 = 0 (d < 0: Ad is Hurwitz)
        p22_ = (-0.5 / ad_(0, 0)) * c22_;
      } else if (!sylvester_d_.Solve(ad_, ad_, c22_, p22_)) {
        s.status = RiccatiStatus::kIllConditioned;
        s.message = "the Lyapunov equation for P22 is singular";
        return finish(true);
      }
      SymmetrizeInPlace(p22_);
    } else {
      p22_.setZero();
    }
  }
  p_.topLeftCorner(na_, na_) = p11_;
  p_.topRightCorner(na_, nd_) = p12_;
  p_.bottomLeftCorner(nd_, na_) = p12_.transpose();
  p_.bottomRightCorner(nd_, nd_) = p22_;

  // The residual of the full equation, block by block (A21 = 0, G and Q only in block (1,1)):
  //   (A^T P + P A)_12 = Aa^T P12 + P11 Aad + P12 Ad,  (P G P)_12 = P11 G11 P12,
  //   (A^T P + P A)_22 = Aad^T P12 + P12^T Aad + Ad^T P22 + P22 Ad,  (P G P)_22 = P12^T G11 P12.
  // Frobenius norms of the symmetric whole: |X11|^2 + 2 |X12|^2 + |X22|^2 (first block row:
  // |X11|^2 + |X12|^2).
  CandidateMetrics m;
  m.finite = AllFinite(p_);
  double res2 = w.residual_norm * w.residual_norm, sym2 = w.lyapunov_norm * w.lyapunov_norm,
         pgp2 = w.pgp_norm * w.pgp_norm;
  if (!uncoupled) {  // else blocks (1,2) and (2,2) of all three terms are zero
    s12_ = c12_;
    Gemm<true, false>(1.0, aa_, p12_, 1.0, s12_);
    if (ad_scalar_)
      s12_ += ad_(0, 0) * p12_;
    else
      Gemm<false, false>(1.0, p12_, ad_, 1.0, s12_);
    Gemm<true, false>(1.0, w.GP(), p12_, 0.0, r12_);  // (P G P)_12 = P11 G11 P12
    const double pgp12 = r12_.squaredNorm();
    r12_ = s12_ - r12_;
    const double weight12 = options.compute_p22 ? 2.0 : 1.0;
    res2 += weight12 * r12_.squaredNorm();
    sym2 += weight12 * s12_.squaredNorm();
    pgp2 += weight12 * pgp12;
    if (options.compute_p22) {
      s22_ = t22_ + t22_.transpose();
      if (ad_scalar_) {
        s22_ += (2.0 * ad_(0, 0)) * p22_;
      } else {
        Gemm<true, false>(1.0, ad_, p22_, 1.0, s22_);
        Gemm<false, false>(1.0, p22_, ad_, 1.0, s22_);
      }
      pgp2 += r22_.squaredNorm();
      r22_ = s22_ - r22_;
      res2 += r22_.squaredNorm();
      sym2 += s22_.squaredNorm();
    }
  }
  const double den = w.q_norm + std::sqrt(sym2) + std::sqrt(pgp2);
  m.residual_rel = m.finite ? (den > 0 ? std::sqrt(res2) / den : std::sqrt(res2)) : NAN;
  m.max_real = max_real;
  m.closed_loop_norm = closed_loop_norm;

  // P >= 0: Cholesky of P + delta I certifies lambda_min(P) > -delta; eigenvalues otherwise.
  const bool full = options.compute_p22;
  m.p_norm = full ? p_.norm() : p11_.norm();
  const double delta = options.psd_tolerance * std::max(1.0, m.p_norm);
  bool psd_certified = false;
  if (m.finite && !options.exact_min_eigenvalue && na_ + (full ? nd_ : 0) > 0) {
    // Uncoupled, P + delta I = blockdiag(P11 + delta I, delta I): the (1,1) block decides.
    if (full && !(uncoupled && delta > 0 && na_ > 0)) {
      pshift_ = p_;
      pshift_.diagonal().array() += delta;
      psd_certified = PositiveDefiniteInPlace(pshift_);
    } else {
      m11_ = p11_;
      m11_.diagonal().array() += delta;
      psd_certified = PositiveDefiniteInPlace(m11_);
    }
  }
  if (psd_certified) {
    m.min_eig = -delta;
  } else {
    m.min_eig = !m.finite ? NAN
                : full    ? check_full_.MinEigenvalue(p_)
                          : check_a_.MinEigenvalue(p11_);
  }
  ApplyVerdict(m, has_b2, options, &s);
  s.min_eig_P_is_bound = psd_certified;
  s.method = RiccatiMethod::kStructured;
  if (s.ok()) {
    warm_p11_ = p11_;
    warm = true;
  }
  finish(true);
}

/// TrackingCore<N> for N = na if N <= na <= kMaxFixedSize, else nullptr.
template <int N>
std::unique_ptr<TrackingCoreBase> MakeFixed(int na, int nd, int m, int q,
                                            const GameRiccatiOptions& o) {
  if constexpr (N > kMaxFixedSize) {
    return nullptr;
  } else {
    if (na == N) return std::make_unique<TrackingCore<N>>(na, nd, m, q, o);
    return MakeFixed<N + 1>(na, nd, m, q, o);
  }
}

std::unique_ptr<TrackingCoreBase> MakeTrackingCore(int na, int nd, int m, int q,
                                                   const GameRiccatiOptions& o) {
  // The fixed-size core solves the Lyapunov equations in Kronecker form only: a crossover set
  // below na (na + 1) / 2 unknowns (Bartels-Stewart wanted) selects the dynamic core.
  if (o.fixed_size_kernels && nd <= kMaxFixedSize && m <= kMaxFixedSize && q <= kMaxFixedSize &&
      na * (na + 1) / 2 <= o.linear_equation.kronecker_max_unknowns)
    if (auto core = MakeFixed<2>(na, nd, m, q, o)) return core;
  return std::make_unique<TrackingCore<Eigen::Dynamic>>(na, nd, m, q, o);
}

}  // namespace
}  // namespace internal

TrackingRiccatiSolver::TrackingRiccatiSolver(int na, int nd, int m, int q,
                                             const GameRiccatiOptions& options)
    : core_(internal::MakeTrackingCore(na, nd, m, q, options)) {}

TrackingRiccatiSolver::TrackingRiccatiSolver(const TrackingRiccatiSolver& other)
    : core_(other.core_->Clone()) {}

TrackingRiccatiSolver& TrackingRiccatiSolver::operator=(const TrackingRiccatiSolver& other) {
  if (this != &other) core_ = other.core_->Clone();
  return *this;
}

TrackingRiccatiSolver::~TrackingRiccatiSolver() = default;

}  // namespace etsdre
