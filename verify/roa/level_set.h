// etsdre/verify/roa/level_set.h — the largest sublevel set of V certified by the continuous-time
// decrease condition:
//
//     c* = min V(x)  subject to  Vdot(x) = grad V(x) . g(x) >= 0,  ||x|| >= r_min,  x in D,
//
// so that {V < c*} ∩ D contains no point other than (near) the origin with Vdot >= 0: every
// connected sublevel set {V <= c}, c < c*, inside D is forward invariant and, for a positive
// definite V, contained in the region of attraction (LaSalle). r_min excludes the origin, where
// Vdot = 0 trivially; D is the model's domain (a box).
//
// Two independent solvers:
//   * Ipopt (interior point) from many starts spread over spheres of several radii, with exact
//     first derivatives: grad V, and grad Vdot = Hess V g + (dg/dx)^T grad V with dg/dx the
//     model's automatic-differentiation Jacobian (finite differences only for fields or
//     candidates that have no exact derivative, e.g. the SDRE loop); the Hessian of the
//     Lagrangian is Ipopt's limited-memory quasi-Newton approximation. Reported: c*, the
//     minimizer, how many starts converged and how many agreed with the best.
//   * NLopt, global: the radial form c* = min over directions d of V(r*(d) d), r*(d) the first
//     radius >= r_min at which Vdot >= 0 along the ray (a scan plus bisection), minimized over
//     the direction sphere (hyperspherical angles) by DIRECT-L, then polished by BOBYQA. This
//     assumes star-shaped sublevel sets (true for quadratic V).
//
//   LevelSetOptions o;  o.domain_lower = {-3, -3};  o.domain_upper = {3, 3};
//   LevelSetResult r = FindLevelSet(field, V, o);
//   // r.c_star, r.minimizer, r.starts_agreed, r.nlopt.c_star
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "etsdre/verify/roa/lyapunov_candidate.h"

namespace etsdre {

struct LevelSetOptions {
  /// Points closer than r_min to the origin are excluded (Vdot(0) = 0).
  double r_min = 1e-3;
  /// Domain box D (empty: |x_i| <= default_domain_radius).
  std::vector<double> domain_lower, domain_upper;
  double default_domain_radius = 10.0;
  /// Ipopt starts; start k lies on a sphere of radius r_k (log-spaced between r_min and the
  /// domain size) in a SplitMix64-seeded random direction.
  int starts = 24;
  std::uint64_t seed = 1;
  int ipopt_max_iterations = 300;
  double ipopt_tolerance = 1e-9;
  /// A local solution counts as feasible when Vdot / |x|^2 >= -feasibility_tolerance.
  double feasibility_tolerance = 1e-7;
  /// Starts whose c is within this relative distance of the best agree with it.
  double agreement_tolerance = 1e-4;
  /// Run the NLopt cross-check.
  bool nlopt_check = true;
  int nlopt_max_evaluations = 4000;
  /// Ray scan: points per ray (log-spaced from r_min to the domain boundary) before bisection.
  int ray_points = 200;
  bool IsValid(int n, std::string* error) const;
};

struct NloptCheck {
  bool ran = false;
  double c_star = std::numeric_limits<double>::quiet_NaN();
  Eigen::VectorXd minimizer;
  int evaluations = 0;
  std::string algorithm;
  double seconds = 0;
};

/// Outcome of FindLevelSet (ToString gives the roa.json "status" text).
enum class LevelSetStatus {
  kFailed,      ///< "failed": no start converged
  kOk,          ///< "ok": c* found
  kNoCrossing,  ///< "no_crossing": Vdot < 0 on all of D \ B(r_min) that was searched
};
const char* ToString(LevelSetStatus s);

struct LevelSetResult {
  /// ok: c* found; no_crossing: Vdot < 0 on all of D \ B(r_min) that was searched (c* is then
  /// the largest V on D: reported as +inf); failed: no start converged.
  LevelSetStatus status = LevelSetStatus::kFailed;
  std::string message;
  double c_star = std::numeric_limits<double>::quiet_NaN();
  Eigen::VectorXd minimizer;
  int starts = 0;
  int starts_converged = 0;          ///< Ipopt returned a feasible local solution
  int starts_agreed = 0;             ///< of those, within agreement_tolerance of c*
  std::vector<double> start_values;  ///< c of each converged start
  NloptCheck nlopt;
  /// |c_ipopt - c_nlopt| / c_ipopt (NaN without NLopt).
  double relative_disagreement = std::numeric_limits<double>::quiet_NaN();
  bool exact_derivatives = false;
  double seconds = 0;
};

/// c* of `V` for the field `g` (same dimension). Never throws for numerical outcomes.
/// @throws std::invalid_argument for invalid options or mismatched dimensions.
LevelSetResult FindLevelSet(const VectorField& g, const LyapunovCandidate& V,
                            const LevelSetOptions& options);

/// The first radius r in [r_lo, r_hi] along the unit direction d at which Vdot(r d) >= 0
/// (scan of `points` log-spaced radii, then bisection to `rel_tol`); +inf if none.
double FirstDecreaseFailure(const VectorField& g, const LyapunovCandidate& V, const VecRef& d,
                            double r_lo, double r_hi, int points, double rel_tol = 1e-10);

/// The radius r along the unit direction d (from the origin) with V(r d) = c, by bracketing and
/// bisection up to r_max; +inf if V stays below c. For slice plots and bounding boxes.
double LevelRadius(const LyapunovCandidate& V, const VecRef& d, double c, double r_max);

/// The first radius r along d at which V(r d) reaches c, for V that need not be star-shaped (the
/// slice plots' curves: the origin's part of {V < c} along the ray). LevelRadius's bracket
/// [a, b] is searched at `points` equally spaced radii in (0, a] for an earlier r with
/// V(r d) >= c; with none, the result is LevelRadius's, bit for bit; with one, bisection in the
/// first such step. A dip of V above c narrower than a / points can still be missed.
double FirstLevelRadius(const LyapunovCandidate& V, const VecRef& d, double c, double r_max,
                        int points = 512);

}  // namespace etsdre
