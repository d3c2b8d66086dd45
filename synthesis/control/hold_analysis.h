// etsdre/synthesis/control/hold_analysis.h — trim, held-interval transition matrices and the
// lowest transmission rate a zero-order hold of the command allows (issue 12, item 4).
//
// Trim. For a model xdot = f(x) + b1(x) u + b2(x) d (f includes the constant b2 w0) and values
// of some fixed states (the tracked set-point, e.g. the ROV depth z*), FindTrim solves
//
//     f(x) + b1(x) u + b2(x) d = 0                                                  (T)
//
// for the free states and all inputs by Newton's method (least-squares Newton steps when the
// system is not square), and reports the open-loop ("input held") linearization
//     J = d/dx [f(x) + b1(x) u + b2(x) d] at (x_eq, u_eq)
// and its eigenvalues. df/dx comes from the model (automatic differentiation); the x-derivative
// of b1(x) u + b2(x) d, zero for the ROV, by central differences.
//
// Held-interval transitions. For the input-augmented loop (tracking_form.h, (21)-(24)) the
// linearization at the trim is xi = [dx; du], xi' = A xi + B u~ with
//     A = [[J, b1], [0, 0]],  B = [0; I],
// and the actuator holds the fin-rate command u~ = -K xi(t_k) from one transmission t_k to the
// next, k samples of length T later. Over that interval
//     xi(t_k + kT) = Phi_k xi(t_k),   Phi_k = e^{A kT} - (int_0^{kT} e^{A s} ds) B K,       (H)
// both blocks from one exponential of the Van Loan block matrix [[A, B], [0, 0]] kT.
// K = R^-1 B1a^T P11 is the frozen SDRE gain at the trim (SdreGainAt). This is the linearization
// of the held loop with the gain frozen at the set-point; the SDRE's dK/dx e terms are dropped
// (they vanish only where the design error e is zero; SdreGainAt reports the candidate u~ at the
// trim, which is zero exactly when the trim is an equilibrium of the SDRE law).
//
// The bound. A transmission schedule with spacings (k_1, ..., k_m), repeated periodically, drives
// the linear loop by the product Phi_{k_m} ... Phi_{k_1} per period; it contracts
// (asymptotically) iff that product's spectral radius is < 1, and it transmits at the rate
// m / (k_1 + ... + k_m). FindHoldBound returns the lowest rate of a contracting pattern over the
// class
//     C(L_max, k_max) = { periodic patterns with period L = sum k_i <= L_max, 1 <= k_i <= k_max }.
// Method: every (m, L) with a composition in the class is sorted by rate m / L (exact integer
// comparison) and visited in increasing rate; for each, a depth-first search enumerates the
// compositions of L into m parts up to rotation (rho of a product is invariant under cyclic
// shifts: the first part is a largest part, and a leaf is kept only if it is the lexicographically
// largest rotation), multiplying the Phi's along the path (one product per node, shared by every
// leaf below it). A branch is pruned when the determinant bound rho^n >= |det| already proves
// every completion non-contracting (min over completions of sum log|det Phi_k| by dynamic
// programming). The first rate at which some pattern contracts is the bound; that rate's group is
// finished to report its best pattern. Every pattern of the class with a lower rate was checked and
// does not contract, so within C(L_max, k_max) the bound is exact ("proven"), unless
// options.max_leaves cut the search (then status kTruncated, not a proof).
//
// What "no trigger can beat" covers: periodic schedules of the linearized loop with the gain
// frozen at the set-point, period <= L_max samples. It does not cover aperiodic schedules (that
// would need a lower bound on the growth of every rate-constrained product, a joint spectral
// subradius-type quantity, not computed here), longer periods, nor the nonlinear loop away from
// the set-point (where the SDRE gain changes with the state).
//
//   etsdre::TrimResult trim = etsdre::FindTrim(model, /*fixed_states=*/{2}, z_star, x0, u0);
//   Eigen::MatrixXd A, B;
//   etsdre::AugmentedLinearization(model, trim, &A, &B);
//   etsdre::GainResult g = etsdre::SdreGainAt(form, Qa, R, gamma, trim.x, trim.u, zd);
//   etsdre::HoldBoundResult b = etsdre::FindHoldBound(A, B, g.K, {});
//   if (b.found) std::cout << b.best.rate << " " << b.proven << "\n";
#pragma once

#include <Eigen/Core>
#include <complex>
#include <limits>
#include <string>
#include <vector>

#include "etsdre/models/model.h"
#include "etsdre/synthesis/control/tracking_form.h"
#include "etsdre/synthesis/riccati/game_riccati.h"

namespace etsdre {

/// What became of an analysis.
enum class HoldStatus {
  kOk,             ///< "ok"
  kInvalidInput,   ///< "invalid_input": sizes, non-finite values or invalid options
  kNoConvergence,  ///< "no_convergence": Newton did not reach the tolerance
  kInfeasible,     ///< "infeasible": no admissible Riccati solution at the trim
  kTruncated,      ///< "truncated": the pattern search hit max_leaves (the bound is not proven)
};
const char* ToString(HoldStatus s);

/// Newton's method for the trim (T).
struct TrimOptions {
  /// Converged when ||f(x) + b1 u + b2 d||_inf <= tolerance.
  double tolerance = 1e-13;
  /// Newton steps.
  int max_iterations = 50;
  /// Relative step of the central differences of b1(x) u + b2(x) d in x.
  double difference_step = 1e-6;
  bool IsValid(std::string* error) const;
};

struct TrimResult {
  HoldStatus status = HoldStatus::kOk;
  std::string message;
  Eigen::VectorXd x;  ///< x_eq (n)
  Eigen::VectorXd u;  ///< u_eq (m)
  Eigen::VectorXd
      residual;  ///< f(x_eq) + b1 u_eq + b2 d (n); FindSdreEquilibrium appends u~_c (n + m)
  double residual_norm = std::numeric_limits<double>::quiet_NaN();  ///< inf-norm
  int iterations = 0;
  std::vector<int> free_states;            ///< states Newton solved for (the others are fixed)
  Eigen::MatrixXd J;                       ///< open-loop (input held) linearization, n x n
  Eigen::MatrixXd b1;                      ///< b1(x_eq), n x m
  Eigen::VectorXcd open_loop_eigenvalues;  ///< of J, sorted by decreasing real part
  bool ok() const { return status == HoldStatus::kOk; }
};

/// Solves (T) with the states `fixed_states` held at `fixed_values`, starting from x_guess and
/// u_guess (the fixed entries of x_guess are overwritten); `d` is an external disturbance (q, or
/// empty for none; the model's constant w0 is already in f).
TrimResult FindTrim(const Model& model, const std::vector<int>& fixed_states,
                    const VecRef& fixed_values, const VecRef& x_guess, const VecRef& u_guess,
                    const VecRef& d = Eigen::VectorXd(), const TrimOptions& options = {});

/// A = [[J, b1], [0, 0]] and B = [0; I] of the input-augmented loop at the trim.
void AugmentedLinearization(const TrimResult& trim, Eigen::MatrixXd* A, Eigen::MatrixXd* B);

/// The frozen SDRE gain at a point.
struct GainResult {
  HoldStatus status = HoldStatus::kOk;
  std::string message;
  Eigen::MatrixXd K;          ///< K1 = R^-1 B1a^T P11 (m x na): u~ = -K1 e - K2 z_d
  Eigen::MatrixXd K2;         ///< R^-1 B1a^T P12 (m x nd)
  double gamma = 0;           ///< gamma used
  bool raised_gamma = false;  ///< gamma was infeasible at the point: (1 + margin) gamma* used
  /// u~_c = -K1 (xi - H_d z_d) - K2 z_d at the point: zero iff the point is an SDRE equilibrium.
  Eigen::VectorXd candidate;
  RiccatiStatus riccati_status = RiccatiStatus::kOk;  ///< of the solve at the nominal gamma
  bool ok() const { return status == HoldStatus::kOk; }
};

/// Solves the tracking Riccati equation (TrackingRiccatiSolver) at plant state x, actuator u and
/// reference state zd for `form` (augmented or not), with weights Qa, R and attenuation gamma.
/// When gamma is not admissible there and gamma_margin > 0, (1 + gamma_margin) gamma*(point) is
/// used instead (as the raise_gamma policy does), else status kInfeasible.
GainResult SdreGainAt(TrackingForm& form, const Eigen::MatrixXd& Qa, const Eigen::MatrixXd& R,
                      double gamma, const VecRef& x, const VecRef& u, const VecRef& zd,
                      double gamma_margin = 0.1);

/// The linearization of the SDRE law u~_c(xi) = -K1(xi) (xi - H_d z_d) - K2(xi) z_d itself at
/// (x, u): K = -d u~_c / d xi by central differences of SdreGainAt (relative step `step`), which
/// keeps the dK/dxi e terms the frozen gain drops. `gamma` is used as given at every point
/// (no raise); status kInfeasible if it is not admissible at one of them. candidate is u~_c at
/// (x, u); K2 is left empty.
GainResult SdreLawLinearization(TrackingForm& form, const Eigen::MatrixXd& Qa,
                                const Eigen::MatrixXd& R, double gamma, const VecRef& x,
                                const VecRef& u, const VecRef& zd, double step = 1e-6);

/// The equilibrium of the SDRE loop itself, for the input-augmented form: (x, u) with
/// f(x) + b1 u + b2 d = 0 and u~_c(x, u) = 0 (all states and inputs free; Newton with the law
/// linearization as the u~ rows). Where the trim's candidate u~_c is not zero the SDRE loop
/// rests elsewhere, e.g. the ROV at a depth offset from z*. free_states lists every state.
TrimResult FindSdreEquilibrium(TrackingForm& form, const Eigen::MatrixXd& Qa,
                               const Eigen::MatrixXd& R, double gamma, const VecRef& zd,
                               const VecRef& x_guess, const VecRef& u_guess,
                               const VecRef& d = Eigen::VectorXd(),
                               const TrimOptions& options = {});

/// The Van Loan exponential of [[A, B], [0, 0]] t: Phi = e^{A t} and Gamma = (int_0^t e^{A s} ds)
/// B, the response of x' = A x + B v to x(0) and to a v held over [0, t] (either output may be
/// null).
void HeldExponentials(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double t,
                      Eigen::MatrixXd* Phi, Eigen::MatrixXd* Gamma);

/// Work matrices of HeldInputResponse (no allocation once they have been used at one size).
struct HeldResponseWork {
  Eigen::MatrixXd term, next, E, G, EE, EG;
};

/// Gamma = (int_0^t e^{A s} ds) B alone (HeldExponentials' Gamma) by scaling and squaring with a
/// Taylor polynomial of the Van Loan block M = [[A h, B h], [0, 0]], h = t / 2^s, s the least
/// with a' = ||A h||_1 <= 1/2. The block's powers keep its form, M^k = [[(A h)^k, (A h)^(k-1) B h],
/// [0, 0]], so only the top n x (n + m) rows are summed (one n x n by n x (n + m) product a term):
///     E = e^{A h} = I + sum_{k>=1} (A h)^k / k!,   G = sum_{k>=1} (A h)^(k-1) B h / k!,
/// stopped at the first K whose tail bound a'^K / (K+1)! / (1 - a'/(K+2)) is below 2^-55 (at most
/// 16 terms); ||E|| >= 2 - e^(1/2) > 1/3 and ||G|| >= (1 - (e^a' - 1 - a')/a') ||B h|| > ||B h|| /
/// 2 in the 1-norm, so each block is truncated below one unit roundoff relative to itself. Then s
/// squarings of [[E, G], [0, I]]: G <- G + E G, E <- E E (the scaling and squaring of Eigen's
/// exponential, Higham 2005, with the Taylor polynomial for the Pade one). False (Gamma untouched)
/// for non-finite A t or ||A t||_1 > 2^20. A 4 x 4 A with a 4 x 2 B (the ROV) runs on fixed-size
/// matrices: the products are coefficient-based at either size (each entry summed over the inner
/// index in order), so the result has the same bits as the dynamic-size computation.
bool HeldInputResponse(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double t,
                       Eigen::MatrixXd& Gamma, HeldResponseWork& work);

/// Phi_k of (H) for hold time t = k T: e^{A t} - (int_0^t e^{A s} ds) B K (Van Loan).
Eigen::MatrixXd HeldTransition(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                               const Eigen::MatrixXd& K, double t);

/// Spectral radius of a square matrix.
double SpectralRadius(const Eigen::MatrixXd& M);

/// The pattern search.
struct HoldBoundOptions {
  /// Sampling time T of the hold, seconds (the ROV scenario: 0.2 s).
  double sampling_time = 0.2;
  /// Largest spacing k_max between two transmissions, in samples.
  int max_spacing = 30;
  /// Largest period L_max = sum k_i of a pattern, in samples.
  int max_period = 30;
  /// Largest number m of transmissions per period (0: up to max_period).
  int max_blocks = 0;
  /// A pattern contracts when rho(product) < 1 - contraction_margin.
  double contraction_margin = 0;
  /// Cap on leaves (patterns whose spectral radius is computed); beyond it the search stops with
  /// kTruncated.
  long long max_leaves = 200'000'000;
  bool IsValid(std::string* error) const;
};

/// One periodic spacing pattern.
struct HoldPattern {
  std::vector<int> spacings;                                          ///< k_1, ..., k_m (samples)
  double rate = std::numeric_limits<double>::quiet_NaN();             ///< m / sum k_i
  double spectral_radius = std::numeric_limits<double>::quiet_NaN();  ///< of the period product
};

struct HoldBoundResult {
  HoldStatus status = HoldStatus::kOk;
  std::string message;
  std::vector<double> rho_single;  ///< rho(Phi_k), index k - 1, k = 1..max_spacing
  bool found = false;              ///< some pattern of the class contracts
  HoldPattern best;                ///< lowest rate; among those, smallest spectral radius
  /// The non-contracting pattern with the smallest spectral radius among all checked at rates
  /// below best.rate (how close the excluded rates come to contracting).
  HoldPattern closest_below;
  /// Every pattern of the class with a rate below best.rate was checked (or pruned by the
  /// determinant bound) and does not contract.
  bool proven = false;
  long long leaves = 0;  ///< patterns whose spectral radius was computed
  long long pruned = 0;  ///< branches cut by the determinant bound
  bool ok() const { return status == HoldStatus::kOk; }
};

/// The search over C(max_period, max_spacing) for transition matrices Phi[k - 1] = Phi_k,
/// k = 1..max_spacing (sampling_time unused).
HoldBoundResult FindHoldBound(const std::vector<Eigen::MatrixXd>& Phi,
                              const HoldBoundOptions& options = {});

/// Same, with Phi_k = HeldTransition(A, B, K, k sampling_time).
HoldBoundResult FindHoldBound(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                              const Eigen::MatrixXd& K, const HoldBoundOptions& options = {});

}  // namespace etsdre
