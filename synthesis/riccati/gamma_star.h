// etsdre/synthesis/riccati/gamma_star.h — gamma*, the smallest attenuation level gamma for which
// the game Riccati equation (paper eq. (8)) has an admissible solution: stabilizing and P >= 0.
//
// Admissibility is monotone in gamma (if gamma works, every larger one does), so gamma* is found
// by bisection in log(gamma) until hi / lo <= 1 + relative_tolerance; the returned gamma_star is
// the admissible end `hi` (true gamma* in (hi / (1 + tol), hi]). A hint (e.g. the previous
// sample's gamma*) brackets gamma* with a few solves around it instead of the whole range.
//
//   const etsdre::GammaStarResult g = etsdre::FindGammaStar(problem, {}, {}, /*hint=*/previous);
//   if (g.found) gamma_used = 1.2 * g.gamma_star;
#pragma once

#include <Eigen/Core>
#include <functional>
#include <limits>
#include <string>

#include "etsdre/synthesis/riccati/game_riccati.h"

namespace etsdre {

struct GammaStarOptions {
  /// Stop when hi / lo <= 1 + relative_tolerance.
  double relative_tolerance = 1e-3;
  /// Search range; gamma_min admissible gives gamma_star = gamma_min ("admissible down to
  /// gamma_min"), gamma_max not admissible gives found = false.
  double gamma_min = 1e-6;
  double gamma_max = 1e8;
  /// Cap on Riccati solves.
  int max_iterations = 200;
  bool IsValid(std::string* error) const;
};

struct GammaStarResult {
  bool found = false;
  double gamma_star = std::numeric_limits<double>::quiet_NaN();
  /// The bracket's inadmissible end when found by bisection: gamma* in (gamma_lower, gamma_star]
  /// with gamma_star / gamma_lower <= 1 + relative_tolerance (unless max_iterations ran out);
  /// 0 when admissible down to gamma_min or without a B2 term.
  double gamma_lower = std::numeric_limits<double>::quiet_NaN();
  /// Riccati solves spent.
  int solves = 0;
  std::string message;
};

/// Called after every trial: solves so far, the search range or bracket (lo, hi] and the solves
/// the bisection still needs to reach the tolerance from it (0 before the bracket is known).
using GammaStarProgress = std::function<void(int solves, double lo, double hi, int remaining)>;

/// Smallest admissible gamma of a monotone predicate (admissible(gamma) true for gamma >= gamma*).
GammaStarResult FindSmallestAdmissibleGamma(const std::function<bool(double)>& admissible,
                                            const GammaStarOptions& go, double hint = 0,
                                            const GammaStarProgress& progress = {});

/// gamma* of the full problem (p.gamma is ignored), each trial solved by the Schur path.
/// Without a B2 term: found with gamma_star = 0 if the LQR equation is solvable.
GammaStarResult FindGammaStar(const GameRiccatiProblem& p, const GammaStarOptions& go,
                              const GameRiccatiOptions& o, double hint = 0,
                              const GammaStarProgress& progress = {});

/// gamma* of the tracking form (tracking_riccati.h): admissible = the structured solve succeeds
/// (Aa - G11 P11 Hurwitz, full P >= 0; compute_p22 is forced on). Trials are warm-started from
/// the nearest admissible one.
GammaStarResult FindGammaStar(
    const Eigen::Ref<const Eigen::MatrixXd>& Aa, const Eigen::Ref<const Eigen::MatrixXd>& Aad,
    const Eigen::Ref<const Eigen::MatrixXd>& Ad, const Eigen::Ref<const Eigen::MatrixXd>& B1a,
    const Eigen::Ref<const Eigen::MatrixXd>& B2a, const Eigen::Ref<const Eigen::MatrixXd>& Qa,
    const Eigen::Ref<const Eigen::MatrixXd>& R, const GammaStarOptions& go,
    const GameRiccatiOptions& o, double hint = 0);

}  // namespace etsdre
