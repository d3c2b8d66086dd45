#include "etsdre/synthesis/riccati/tracking_riccati.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <vector>

#include "etsdre/synthesis/riccati/internal/dense_kernels.h"
#include "etsdre/synthesis/riccati/internal/riccati_internal.h"
#include "etsdre/synthesis/riccati/internal/tracking_core.h"
#include "etsdre/synthesis/riccati/lyapunov.h"

namespace etsdre {
namespace internal {
namespace {

/// The matrix types of a core for plant size NA (compile-time, 2..kMaxFixedSize, with nd, m
/// and q bounded by kMaxFixedSize; or Eigen::Dynamic).
template <int NA>
struct TrackingSizes {
  static constexpr bool kFixed = NA != Eigen::Dynamic;
  static constexpr int kMaxSmall = kFixed ? kMaxFixedSize : Eigen::Dynamic;  // nd, m, q
  static constexpr int kMaxN = kFixed ? NA + kMaxFixedSize : Eigen::Dynamic;
  using MatA = Eigen::Matrix<double, NA, NA>;                                 // na x na
  using MatAD = Eigen::Matrix<double, NA, Eigen::Dynamic, 0, NA, kMaxSmall>;  // na x (nd, m, q)
  using MatD =
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxSmall, kMaxSmall>;   // nd, m
  using MatN = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxN, kMaxN>;  // n
};

/// G11 = B1a R^-1 B1a^T - gamma^-2 B2a B2a^T of block (1,1), kept with the inputs it was built
/// from: a solve whose B1a, B2a, R and gamma equal those (bitwise; along a run they change only
/// with the actuator state, if at all) reuses it and skips their checks.
/// Begin() decides; when it is not a reuse, the copies of B1a, B2a and R (b1(), b2(), r()) are
/// for the caller's checks, r() is then factored in place (R = L D L^T by
/// PositiveDefiniteInPlace), and Build() forms G11 from them.
template <int NA>
class G11Cache {
 public:
  using MatA = typename TrackingSizes<NA>::MatA;
  using MatAD = typename TrackingSizes<NA>::MatAD;
  using MatD = typename TrackingSizes<NA>::MatD;

  G11Cache(int na, int m, int q)
      : g11_(na, na),
        b2b2t_(na, na),
        wt_(na, m),
        b2_(na, q),
        rldl_(m, m),
        last_b1_(na, m),
        last_r_(m, m) {}

  /// Starts a solve with these inputs: reused() from now on says whether G11() belongs to them.
  void Begin(const TrackingInputs& in) {
    reused_ =
        valid_ && in.gamma == last_gamma_ && in.B1a == last_b1_ && in.B2a == b2_ && in.R == last_r_;
    if (reused_) return;
    valid_ = false;
    wt_ = in.B1a;
    b2_ = in.B2a;
    rldl_ = in.R;
  }
  bool reused() const { return reused_; }
  const MatAD& b1() const { return wt_; }  ///< B1a (before Build)
  const MatAD& b2() const { return b2_; }  ///< B2a
  MatD& r() { return rldl_; }              ///< R, or its L D L^T factors once checked

  /// G11 = W^T W - gamma^-2 B2a B2a^T with W = D^-1/2 L^-1 B1a^T (R = L D L^T, r() factored),
  /// so that W^T W = B1a R^-1 B1a^T: W^T = B1a L^-T D^-1/2 by column operations on the copy of
  /// B1a (unit-L substitution, then column r scaled by 1 / sqrt(d_r)), G11 a sum of rank-one
  /// terms. Remembers the inputs for the next Begin.
  void Build(const TrackingInputs& in, bool has_b2) {
    const Eigen::Index m = wt_.cols(), q = b2_.cols();
    for (Eigen::Index r = 0; r < m; ++r) {
      const double d = rldl_(r, r);
      for (Eigen::Index i = r + 1; i < m; ++i) wt_.col(i) -= (rldl_(i, r) / d) * wt_.col(r);
      wt_.col(r) /= std::sqrt(d);
    }
    g11_.setZero();
    for (Eigen::Index r = 0; r < m; ++r) g11_.noalias() += wt_.col(r) * wt_.col(r).transpose();
    if (has_b2) {
      b2b2t_.setZero();
      for (Eigen::Index c = 0; c < q; ++c) b2b2t_.noalias() += b2_.col(c) * b2_.col(c).transpose();
      g11_ += (-1.0 / (in.gamma * in.gamma)) * b2b2t_;
    }
    last_b1_ = in.B1a;
    last_r_ = in.R;
    last_gamma_ = in.gamma;
    valid_ = true;
  }
  const MatA& G11() const { return g11_; }

 private:
  MatA g11_, b2b2t_;
  MatAD wt_;   // B1a, then W^T = B1a L^-T D^-1/2 (na x m)
  MatAD b2_;   // B2a (na x q), also the key of the reuse test
  MatD rldl_;  // R, then L D L^T: d_j on the diagonal, L(i, j) d_j below
  MatAD last_b1_;
  MatD last_r_;
  double last_gamma_ = 0;
  bool valid_ = false;   // g11_ belongs to last_b1_, b2_, last_r_, last_gamma_
  bool reused_ = false;  // this solve reuses it
};

/// The structured solve for a compile-time plant size NA or any size (NA = Eigen::Dynamic). One
/// code for both: with NA fixed the matrices below have compile-time sizes or bounds, so Eigen
/// unrolls every product (Gemm), the Cholesky and LU loops have constant trip counts, and
/// nothing is dispatched at run time. Solve runs the stages
///   ValidateInputs -> ReferenceBlockIsHurwitz -> G11 (G11Cache) -> SolveP11 (warm, else Schur)
///   -> SolveCoupling (P12, P22) -> AssembleP -> ResidualRel -> DecidePsd -> verdict
/// each of which either passes or leaves its status and message in the summary.
template <int NA>
class TrackingCore final : public TrackingCoreBase {
 public:
  static constexpr bool kFixed = TrackingSizes<NA>::kFixed;
  using MatA = typename TrackingSizes<NA>::MatA;
  using MatAD = typename TrackingSizes<NA>::MatAD;
  using MatD = typename TrackingSizes<NA>::MatD;
  using MatN = typename TrackingSizes<NA>::MatN;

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
  /// The summary's fields of a solve in progress (status invalid_input until decided).
  void ResetSummary();
  /// Sizes, finiteness, symmetry of Qa and R, R > 0, gamma > 0 (B1a, B2a, R only when the G11
  /// cache cannot be reused); copies Aa, Aad, Ad, Qa.
  bool ValidateInputs(const TrackingInputs& in);
  /// Ad Hurwitz (else not_stabilizable); sets ad_scalar_, ad_max_real_ and ad_norm_.
  bool ReferenceBlockIsHurwitz();
  /// max Re(lambda(Ad)): its diagonal when upper triangular, else the eigenvalues.
  double MaxRealAd();
  /// Block (1,1), the game ARE Aa^T P11 + P11 Aa - P11 G11 P11 + Qa = 0 (stabilizing): warm
  /// iteration, else (cold start or failure) the robust Schur path. Sets max_real_ and
  /// closed_loop_norm_; warm_iteration_ is evaluated at p11_ afterwards.
  bool SolveP11(const TrackingInputs& in);
  /// The warm iteration from warm_p11_, kept only if Aa - G11 P11 is Hurwitz (certified when
  /// possible, else by its Schur form). *reason: why not.
  bool WarmP11(const char** reason);
  /// max Re(lambda(Aa - G11 P11)) < -shift certified by Lyapunov (see tracking_riccati.h),
  /// using warm_iteration_'s evaluation at p11_.
  bool CertifyHurwitz11(double shift);
  /// Blocks (1,2) and (2,2): the Sylvester equation (Aa - G11 P11)^T P12 + P12 Ad + P11 Aad = 0
  /// and the Lyapunov equation Ad^T P22 + P22 Ad + Aad^T P12 + P12^T Aad - P12^T G11 P12 = 0
  /// (paper (5)-(6) in block form). Sets uncoupled_.
  bool SolveCoupling();
  /// Acl^T P12 + P12 Ad + C12 = 0: one LU factorization and all columns at once when
  /// Ad = d I, else SylvesterSolver (column by column for a triangular Ad, Kronecker or
  /// Bartels-Stewart otherwise).
  bool SolveP12(const MatA& Acl);
  /// P = [[P11, P12], [P12^T, P22]].
  void AssembleP();
  /// residual_rel of the full equation (first block row without P22), block by block.
  double ResidualRel(bool finite);
  /// lambda_min(P) (P11's without P22), or the bound -delta certified by Cholesky of P + delta I;
  /// sets m->min_eig and m->p_norm, returns whether it is the bound.
  bool DecidePsd(CandidateMetrics* m);
  void Publish();

  int na_, nd_, m_, q_;
  bool options_valid_ = false;
  std::string options_error_;
  // The inputs, copied (compile-time sizes or bounds: the checks and products unroll).
  MatA aa_, qa_;
  MatAD aad_;
  MatD ad_;
  G11Cache<NA> g11_;
  // The solution blocks, the assembled P and the warm start.
  MatA p11_, warm_p11_;
  MatAD p12_;
  MatD p22_;
  MatN p_;
  // Block (1,1) checks: the Lyapunov certificate test matrix and P11 + delta I.
  MatA certificate_test_, p11_shifted_;
  // Block (1,2): C12 = P11 Aad, the LU of Acl^T + d I (Ad = d I), G11 P12, and for the residual
  // (A^T P + P A)_12, (P G P)_12 and the residual block.
  MatAD p11_aad_;
  MatA sylvester_lu_;
  std::vector<int> sylvester_pivots_;
  MatAD g11_p12_, sym12_, pgp12_, res12_;
  // Block (2,2): Aad^T P12, P12^T G11 P12, the Lyapunov right side, (A^T P + P A)_22 and the
  // residual block.
  MatD aad_p12_, pgp22_, rhs22_, sym22_, res22_;
  MatN p_shifted_;          // P + delta I
  bool ad_scalar_ = false;  // Ad = d I
  bool uncoupled_ = false;  // P11 Aad = 0: P12 = 0, P22 = 0
  double ad_max_real_ = 0, ad_norm_ = 0, max_real_ = 0, closed_loop_norm_ = 0;
  // Cache-line aligned: its fixed-size kernels run at the same speed whatever members precede it
  // (without it, a change of the members above moved the ROV per-solve time by about 10 %).
  alignas(64) WarmRiccatiIterationT<NA> warm_iteration_;
  SylvesterSolver sylvester_;    // P12 when Ad is not a multiple of I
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
      aad_(na, nd),
      ad_(nd, nd),
      g11_(na, m, q),
      p11_(MatA::Zero(na, na)),
      warm_p11_(MatA::Zero(na, na)),
      p12_(MatAD::Zero(na, nd)),
      p22_(MatD::Zero(nd, nd)),
      p_(MatN::Zero(na + nd, na + nd)),
      certificate_test_(na, na),
      p11_shifted_(na, na),
      p11_aad_(na, nd),
      sylvester_lu_(na, na),
      sylvester_pivots_(static_cast<std::size_t>(na), 0),
      g11_p12_(na, nd),
      sym12_(na, nd),
      pgp12_(na, nd),
      res12_(na, nd),
      aad_p12_(nd, nd),
      pgp22_(nd, nd),
      rhs22_(nd, nd),
      sym22_(nd, nd),
      res22_(nd, nd),
      p_shifted_(na + nd, na + nd),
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
void TrackingCore<NA>::ResetSummary() {
  GameRiccatiSummary& s = summary;
  s.status = RiccatiStatus::kInvalidInput;
  s.method = RiccatiMethod::kStructured;
  s.fell_back = false;
  s.min_eig_P_is_bound = false;
  s.iterations = 0;
  s.residual_rel = s.min_eig_P = s.max_real_closed_loop = s.rcond_u11 =
      std::numeric_limits<double>::quiet_NaN();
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
  aa_ = in.Aa;
  aad_ = in.Aad;
  ad_ = in.Ad;
  qa_ = in.Qa;
  g11_.Begin(in);
  // B1a, B2a and R equal to inputs that passed these checks pass them again.
  const bool reused = g11_.reused();
  const bool finite[] = {AllFinite(aa_),
                         AllFinite(aad_),
                         AllFinite(ad_),
                         reused || AllFinite(g11_.b1()),
                         reused || AllFinite(g11_.b2()),
                         AllFinite(qa_),
                         reused || AllFinite(g11_.r())};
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
  if (!reused) {
    if (!symmetric(g11_.r(), "R")) return false;
    if (!PositiveDefiniteInPlace(g11_.r())) {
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
bool TrackingCore<NA>::ReferenceBlockIsHurwitz() {
  ad_scalar_ = nd_ > 0;
  for (int j = 0; j < nd_ && ad_scalar_; ++j)
    for (int i = 0; i < nd_; ++i)
      if (i == j ? ad_(i, i) != ad_(0, 0) : ad_(i, j) != 0.0) {
        ad_scalar_ = false;
        break;
      }
  ad_max_real_ = ad_scalar_ ? ad_(0, 0) : MaxRealAd();
  ad_norm_ = ad_.norm();
  if (ad_max_real_ < -options.hurwitz_tolerance * std::max(1.0, ad_norm_)) return true;
  summary.status = RiccatiStatus::kNotStabilizable;
  summary.message = Format(
      "the reference block Ad is not Hurwitz (max Re(lambda) = %.6e): its modes are "
      "uncontrollable",
      ad_max_real_);
  return false;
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
    MatA& T = certificate_test_;
    Gemm<true, false>(-1.0, Acl, X, 0.0, T);
    for (int j = 0; j < na_; ++j)  // -(Acl^T X + X Acl) - 2 s X, symmetric
      for (int i = 0; i <= j; ++i) T(i, j) = T(j, i) = T(i, j) + T(j, i) - 2.0 * shift * X(i, j);
    return PositiveDefiniteInPlace(T);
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
bool TrackingCore<NA>::WarmP11(const char** reason) {
  const WarmRiccatiIterationT<NA>& w = warm_iteration_;
  p11_ = warm_p11_;
  const auto outcome = warm_iteration_.Run(aa_, g11_.G11(), qa_, options.max_newton_iterations,
                                           options.warm_residual_target,
                                           options.chord_refresh_ratio, p11_, &summary.iterations);
  if (outcome != WarmRiccatiIteration::Outcome::kConverged) {
    *reason = WarmRiccatiIteration::ToString(outcome);
    return false;
  }
  // A chord iteration can converge to a non-stabilizing solution of the equation.
  closed_loop_norm_ = std::max(w.closed_loop().norm(), ad_norm_);
  const double margin = options.hurwitz_tolerance * std::max(1.0, closed_loop_norm_);
  if (nd_ > 0 && -ad_max_real_ >= margin && CertifyHurwitz11(-ad_max_real_)) {
    max_real_ = ad_max_real_;  // spec(A - G P) = spec(Acl) u spec(Ad), Acl's part certified
    return true;
  }
  max_real_ = std::max(check_a_.MaxRealEigenvalue(w.closed_loop()), ad_max_real_);
  if (max_real_ < -margin) return true;
  *reason = "the warm iteration converged to a non-stabilizing P11";
  return false;
}

template <int NA>
bool TrackingCore<NA>::SolveP11(const TrackingInputs& in) {
  GameRiccatiSummary& s = summary;
  const char* reason = nullptr;
  max_real_ = std::numeric_limits<double>::quiet_NaN();
  closed_loop_norm_ = 0;
  if (warm && WarmP11(&reason)) return true;
  if (warm && !options.newton_fallback_to_schur) {
    s.status = RiccatiStatus::kNoConvergence;
    s.message = Format("block (1,1): %s; fallback to Schur disabled", reason);
    return false;
  }
  Eigen::MatrixXd P11_schur;
  const GameRiccatiSummary s11 = SolveGameRiccati(
      GameRiccatiProblem{in.Aa, in.B1a, in.B2a, in.Qa, in.R, q_ > 0 ? in.gamma : INFINITY}, options,
      &P11_schur);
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
    return false;
  }
  p11_ = P11_schur;
  const WarmRiccatiIterationT<NA>& w = warm_iteration_;
  warm_iteration_.Invalidate();  // its factorization belongs to another equation
  warm_iteration_.Evaluate(aa_, g11_.G11(), qa_, p11_);
  closed_loop_norm_ = std::max(w.closed_loop().norm(), ad_norm_);
  max_real_ = std::max(check_a_.MaxRealEigenvalue(w.closed_loop()), ad_max_real_);
  return true;
}

template <int NA>
bool TrackingCore<NA>::SolveP12(const MatA& Acl) {
  if (nd_ == 0) return true;
  if (!ad_scalar_) return sylvester_.Solve(Acl, ad_, p11_aad_, p12_);
  // (Acl^T + d I) P12 = -C12: one factorization, every column at once.
  sylvester_lu_ = Acl.transpose();
  sylvester_lu_.diagonal().array() += ad_(0, 0);
  if (!LuFactor(sylvester_lu_, sylvester_pivots_.data(),
                options.linear_equation.singular_pivot_tolerance))
    return false;
  p12_ = -p11_aad_;
  return LuSolveColumns(sylvester_lu_, sylvester_pivots_.data(), p12_);
}

template <int NA>
bool TrackingCore<NA>::SolveCoupling() {
  // When C12 = P11 Aad vanishes (Aad = 0: the reference does not drive the plant error, as for a
  // depth reference of a vehicle whose dynamics do not depend on depth), P12 = 0 and P22 = 0
  // exactly: the Sylvester and Lyapunov operators are nonsingular (Acl and Ad are Hurwitz here),
  // their right sides are zero, and so are the residual's blocks (1,2) and (2,2).
  GameRiccatiSummary& s = summary;
  Gemm<false, false>(1.0, p11_, aad_, 0.0, p11_aad_);
  uncoupled_ = p11_aad_.isZero(0.0);
  if (uncoupled_) {
    p12_.setZero();
    p22_.setZero();
    return true;
  }
  if (!SolveP12(warm_iteration_.closed_loop())) {
    s.status = RiccatiStatus::kIllConditioned;
    s.message = "the Sylvester equation for P12 is singular";
    return false;
  }
  Gemm<false, false>(1.0, g11_.G11(), p12_, 0.0, g11_p12_);
  Gemm<true, false>(1.0, aad_, p12_, 0.0, aad_p12_);
  Gemm<true, false>(1.0, p12_, g11_p12_, 0.0, pgp22_);  // (P G P)_22 = P12^T G11 P12
  if (!options.compute_p22) {
    p22_.setZero();
    return true;
  }
  rhs22_ = aad_p12_ + aad_p12_.transpose() - pgp22_;
  if (ad_scalar_) {  // 2 d P22 + C22 = 0 (d < 0: Ad is Hurwitz)
    p22_ = (-0.5 / ad_(0, 0)) * rhs22_;
  } else if (!sylvester_d_.Solve(ad_, ad_, rhs22_, p22_)) {
    s.status = RiccatiStatus::kIllConditioned;
    s.message = "the Lyapunov equation for P22 is singular";
    return false;
  }
  SymmetrizeInPlace(p22_);
  return true;
}

template <int NA>
void TrackingCore<NA>::AssembleP() {
  p_.topLeftCorner(na_, na_) = p11_;
  p_.topRightCorner(na_, nd_) = p12_;
  p_.bottomLeftCorner(nd_, na_) = p12_.transpose();
  p_.bottomRightCorner(nd_, nd_) = p22_;
}

template <int NA>
double TrackingCore<NA>::ResidualRel(bool finite) {
  // The residual of the full equation, block by block (A21 = 0, G and Q only in block (1,1)):
  //   (A^T P + P A)_12 = Aa^T P12 + P11 Aad + P12 Ad,  (P G P)_12 = P11 G11 P12,
  //   (A^T P + P A)_22 = Aad^T P12 + P12^T Aad + Ad^T P22 + P22 Ad,  (P G P)_22 = P12^T G11 P12.
  // Frobenius norms of the symmetric whole: |X11|^2 + 2 |X12|^2 + |X22|^2 (first block row:
  // |X11|^2 + |X12|^2). Block (1,1) is the warm iteration's evaluation at P11.
  const WarmRiccatiIterationT<NA>& w = warm_iteration_;
  double res2 = w.residual_norm * w.residual_norm, sym2 = w.lyapunov_norm * w.lyapunov_norm,
         pgp2 = w.pgp_norm * w.pgp_norm;
  if (!uncoupled_) {  // else blocks (1,2) and (2,2) of all three terms are zero
    sym12_ = p11_aad_;
    Gemm<true, false>(1.0, aa_, p12_, 1.0, sym12_);
    if (ad_scalar_)
      sym12_ += ad_(0, 0) * p12_;
    else
      Gemm<false, false>(1.0, p12_, ad_, 1.0, sym12_);
    Gemm<true, false>(1.0, w.GP(), p12_, 0.0, pgp12_);  // (P G P)_12 = P11 G11 P12
    const double pgp12 = pgp12_.squaredNorm();
    res12_ = sym12_ - pgp12_;
    const double weight12 = options.compute_p22 ? 2.0 : 1.0;
    res2 += weight12 * res12_.squaredNorm();
    sym2 += weight12 * sym12_.squaredNorm();
    pgp2 += weight12 * pgp12;
    if (options.compute_p22) {
      sym22_ = aad_p12_ + aad_p12_.transpose();
      if (ad_scalar_) {
        sym22_ += (2.0 * ad_(0, 0)) * p22_;
      } else {
        Gemm<true, false>(1.0, ad_, p22_, 1.0, sym22_);
        Gemm<false, false>(1.0, p22_, ad_, 1.0, sym22_);
      }
      pgp2 += pgp22_.squaredNorm();
      res22_ = sym22_ - pgp22_;
      res2 += res22_.squaredNorm();
      sym2 += sym22_.squaredNorm();
    }
  }
  const double den = w.q_norm + std::sqrt(sym2) + std::sqrt(pgp2);
  return finite ? (den > 0 ? std::sqrt(res2) / den : std::sqrt(res2)) : NAN;
}

template <int NA>
bool TrackingCore<NA>::DecidePsd(CandidateMetrics* m) {
  // P >= 0: Cholesky of P + delta I certifies lambda_min(P) > -delta; eigenvalues otherwise.
  const bool full = options.compute_p22;
  m->p_norm = full ? p_.norm() : p11_.norm();
  const double delta = options.psd_tolerance * std::max(1.0, m->p_norm);
  bool certified = false;
  if (m->finite && !options.exact_min_eigenvalue && na_ + (full ? nd_ : 0) > 0) {
    // Uncoupled, P + delta I = blockdiag(P11 + delta I, delta I): the (1,1) block decides.
    if (full && !(uncoupled_ && delta > 0 && na_ > 0)) {
      p_shifted_ = p_;
      p_shifted_.diagonal().array() += delta;
      certified = PositiveDefiniteInPlace(p_shifted_);
    } else {
      p11_shifted_ = p11_;
      p11_shifted_.diagonal().array() += delta;
      certified = PositiveDefiniteInPlace(p11_shifted_);
    }
  }
  if (certified) {
    m->min_eig = -delta;
  } else {
    m->min_eig = !m->finite ? NAN
                 : full     ? check_full_.MinEigenvalue(p_)
                            : check_a_.MinEigenvalue(p11_);
  }
  return certified;
}

template <int NA>
void TrackingCore<NA>::Publish() {
  P11 = p11_;
  P12 = p12_;
  P22 = p22_;
  P = p_;
  G11 = g11_.G11();
}

template <int NA>
void TrackingCore<NA>::Solve(const TrackingInputs& in) {
  const auto t0 = std::chrono::steady_clock::now();
  ResetSummary();
  bool publish = false;
  if (ValidateInputs(in) && ReferenceBlockIsHurwitz()) {
    const bool has_b2 = q_ > 0 && std::isfinite(in.gamma);
    if (!g11_.reused()) g11_.Build(in, has_b2);
    publish = SolveP11(in);
    if (publish && SolveCoupling()) {
      AssembleP();
      CandidateMetrics m;
      m.finite = AllFinite(p_);
      m.residual_rel = ResidualRel(m.finite);
      m.max_real = max_real_;
      m.closed_loop_norm = closed_loop_norm_;
      const bool psd_certified = DecidePsd(&m);
      ApplyVerdict(m, has_b2, options, &summary);
      summary.min_eig_P_is_bound = psd_certified;
      summary.method = RiccatiMethod::kStructured;
      if (summary.ok()) {
        warm_p11_ = p11_;
        warm = true;
      }
    }
  }
  if (publish) Publish();
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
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

}  // namespace

std::unique_ptr<TrackingCoreBase> MakeTrackingCore(int na, int nd, int m, int q,
                                                   const GameRiccatiOptions& o) {
  // The fixed-size core solves the Lyapunov equations in Kronecker form only: a crossover set
  // below na (na + 1) / 2 unknowns (Bartels-Stewart wanted) selects the dynamic core.
  if (o.fixed_size_kernels && nd <= kMaxFixedSize && m <= kMaxFixedSize && q <= kMaxFixedSize &&
      na * (na + 1) / 2 <= o.linear_equation.kronecker_max_unknowns)
    if (auto core = MakeFixed<2>(na, nd, m, q, o)) return core;
  return std::make_unique<TrackingCore<Eigen::Dynamic>>(na, nd, m, q, o);
}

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

TrackingRiccatiSolver::TrackingRiccatiSolver(TrackingRiccatiSolver&&) noexcept = default;
TrackingRiccatiSolver& TrackingRiccatiSolver::operator=(TrackingRiccatiSolver&&) noexcept = default;
TrackingRiccatiSolver::~TrackingRiccatiSolver() = default;

const GameRiccatiSummary& TrackingRiccatiSolver::Solve(
    const Eigen::Ref<const Eigen::MatrixXd>& Aa, const Eigen::Ref<const Eigen::MatrixXd>& Aad,
    const Eigen::Ref<const Eigen::MatrixXd>& Ad, const Eigen::Ref<const Eigen::MatrixXd>& B1a,
    const Eigen::Ref<const Eigen::MatrixXd>& B2a, const Eigen::Ref<const Eigen::MatrixXd>& Qa,
    const Eigen::Ref<const Eigen::MatrixXd>& R, double gamma) {
  core_->Solve(internal::TrackingInputs{Aa, Aad, Ad, B1a, B2a, Qa, R, gamma});
  return core_->summary;
}

const Eigen::MatrixXd& TrackingRiccatiSolver::P11() const { return core_->P11; }
const Eigen::MatrixXd& TrackingRiccatiSolver::P12() const { return core_->P12; }
const Eigen::MatrixXd& TrackingRiccatiSolver::P22() const { return core_->P22; }
const Eigen::MatrixXd& TrackingRiccatiSolver::P() const { return core_->P; }
const Eigen::MatrixXd& TrackingRiccatiSolver::G11() const { return core_->G11; }
const GameRiccatiSummary& TrackingRiccatiSolver::summary() const { return core_->summary; }
void TrackingRiccatiSolver::ResetWarmStart() { core_->ResetWarmStart(); }
int TrackingRiccatiSolver::refactorizations() const { return core_->refactorizations(); }
bool TrackingRiccatiSolver::warm() const { return core_->warm; }
const GameRiccatiOptions& TrackingRiccatiSolver::options() const { return core_->options; }
bool TrackingRiccatiSolver::fixed_size() const { return core_->fixed_size(); }

}  // namespace etsdre
