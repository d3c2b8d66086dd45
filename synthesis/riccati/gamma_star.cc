#include "etsdre/synthesis/riccati/gamma_star.h"

#include <algorithm>
#include <cmath>

#include "etsdre/synthesis/riccati/internal/riccati_internal.h"
#include "etsdre/synthesis/riccati/tracking_riccati.h"

namespace etsdre {

using internal::Format;

bool GammaStarOptions::IsValid(std::string* error) const {
  const auto fail = [&](const char* what) {
    if (error) *error = what;
    return false;
  };
  if (!(relative_tolerance > 0)) return fail("relative_tolerance must be > 0");
  if (!(gamma_min > 0) || !(gamma_max > gamma_min) || !std::isfinite(gamma_max))
    return fail("expected 0 < gamma_min < gamma_max < inf");
  if (max_iterations < 2) return fail("max_iterations must be >= 2");
  return true;
}

GammaStarResult FindSmallestAdmissibleGamma(const std::function<bool(double)>& admissible,
                                            const GammaStarOptions& go, double hint,
                                            const GammaStarProgress& progress) {
  GammaStarResult r;
  if (!go.IsValid(&r.message)) return r;
  double lo = go.gamma_min, hi = go.gamma_max;
  bool bracketed = false;
  const auto report = [&]() {
    if (!progress) return;
    // Bisection halves log(hi / lo) down to log(1 + tol).
    const double steps = std::log2(std::log(hi / lo) / std::log1p(go.relative_tolerance));
    const int remaining = bracketed && steps > 0 ? static_cast<int>(std::ceil(steps)) : 0;
    progress(r.solves, lo, hi, std::max(0, std::min(remaining, go.max_iterations - r.solves)));
  };
  const auto test = [&](double g) {
    ++r.solves;
    const bool ok = admissible(g);
    if (!bracketed) report();
    return ok;
  };
  const auto at_min = [&]() {
    r.found = true;
    r.gamma_lower = 0;
    r.gamma_star = go.gamma_min;
    r.message = Format("admissible down to gamma_min = %g", go.gamma_min);
    return r;
  };
  const auto none = [&]() {
    r.message = Format("no admissible gamma <= gamma_max = %g", go.gamma_max);
    return r;
  };
  if (hint > 0 && std::isfinite(hint)) {
    // Bracket around the hint with steps growing as f, f^2, f^4, ...
    const double h = std::clamp(hint, go.gamma_min, go.gamma_max);
    double f = 1.0 + 2.0 * go.relative_tolerance;
    if (test(h)) {
      hi = h;
      for (;;) {
        const double g = std::max(hi / f, go.gamma_min);
        if (!test(g)) {
          lo = g;
          break;
        }
        hi = g;
        if (g <= go.gamma_min) return at_min();
        f *= f;
      }
    } else {
      lo = h;
      for (;;) {
        const double g = std::min(lo * f, go.gamma_max);
        if (test(g)) {
          hi = g;
          break;
        }
        lo = g;
        if (g >= go.gamma_max) return none();
        f *= f;
      }
    }
  } else {
    if (!test(hi)) return none();
    if (test(lo)) return at_min();
  }
  bracketed = true;
  report();
  while (hi / lo > 1.0 + go.relative_tolerance && r.solves < go.max_iterations) {
    const double mid = std::sqrt(lo * hi);
    (test(mid) ? hi : lo) = mid;
    report();
  }
  r.found = true;
  r.gamma_star = hi;
  r.gamma_lower = lo;
  r.message = Format("gamma* in (%.9g, %.9g] after %d solves%s", lo, hi, r.solves,
                     hi / lo > 1.0 + go.relative_tolerance ? " (max_iterations reached)" : "");
  return r;
}

GammaStarResult FindGammaStar(const GameRiccatiProblem& p, const GammaStarOptions& go,
                              const GameRiccatiOptions& o, double hint,
                              const GammaStarProgress& progress) {
  GameRiccatiProblem trial = p;
  Eigen::MatrixXd P;
  GameRiccatiSummary last;
  const auto admissible = [&](double gamma) {
    trial.gamma = gamma;
    last = SolveGameRiccati(trial, o, &P);
    return last.ok();
  };
  if (p.B2.cols() == 0) {
    GammaStarResult r;
    r.solves = 1;
    r.found = admissible(INFINITY);
    r.gamma_star = r.found ? 0.0 : NAN;
    r.gamma_lower = r.found ? 0.0 : NAN;
    if (progress) progress(1, 0, r.found ? 0.0 : INFINITY, 0);
    r.message = r.found
                    ? "no B2 term: every gamma > 0 is admissible"
                    : std::string("the LQR equation has no admissible solution: ") + last.message;
    return r;
  }
  GammaStarResult r = FindSmallestAdmissibleGamma(admissible, go, hint, progress);
  if (!r.found && r.solves > 0 && last.status == RiccatiStatus::kInvalidInput)
    r.message = last.message;
  return r;
}

GammaStarResult FindGammaStar(
    const Eigen::Ref<const Eigen::MatrixXd>& Aa, const Eigen::Ref<const Eigen::MatrixXd>& Aad,
    const Eigen::Ref<const Eigen::MatrixXd>& Ad, const Eigen::Ref<const Eigen::MatrixXd>& B1a,
    const Eigen::Ref<const Eigen::MatrixXd>& B2a, const Eigen::Ref<const Eigen::MatrixXd>& Qa,
    const Eigen::Ref<const Eigen::MatrixXd>& R, const GammaStarOptions& go,
    const GameRiccatiOptions& o, double hint) {
  GameRiccatiOptions options = o;
  options.compute_p22 = true;
  TrackingRiccatiSolver solver(static_cast<int>(Aa.rows()), static_cast<int>(Ad.rows()),
                               static_cast<int>(B1a.cols()), static_cast<int>(B2a.cols()), options);
  const auto admissible = [&](double gamma) {
    return solver.Solve(Aa, Aad, Ad, B1a, B2a, Qa, R, gamma).ok();
  };
  if (B2a.cols() == 0) {
    GammaStarResult r;
    r.solves = 1;
    r.found = admissible(INFINITY);
    r.gamma_star = r.found ? 0.0 : NAN;
    r.message = r.found ? "no B2 term: every gamma > 0 is admissible" : solver.summary().message;
    return r;
  }
  GammaStarResult r = FindSmallestAdmissibleGamma(admissible, go, hint);
  if (!r.found && r.solves > 0 && solver.summary().status == RiccatiStatus::kInvalidInput)
    r.message = solver.summary().message;
  return r;
}

}  // namespace etsdre
