// etsdre/synthesis/tuning/nlopt_search.h — the NLopt local polish of one epsilon-constraint
// subproblem:  minimize objective(z)  subject to  rate(z) <= budget,  violation(z) <= 0,
// z in [0, 1]^d (the DesignSpace cube).
//
// The transmission rate is piecewise constant in z (a count over samples), so it never has a
// useful gradient. COBYLA treats it as a constraint through linear models built on a simplex
// of trial points (steps of size `step` see across the jumps); the other methods (Subplex,
// BOBYQA, Nelder-Mead) minimize the exact penalty
//     objective / scale + 100 (violation + max(0, rate - budget)) + [any violation],
// which is discontinuous, and which simplex methods tolerate. All are deterministic.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "etsdre/synthesis/tuning/objectives.h"

namespace etsdre {

/// Evaluates (and records) the design at z.
using CubeObjective = std::function<Evaluation(const std::vector<double>& z)>;

struct LocalPolishOptions {
  std::string method = "cobyla";  ///< cobyla | sbplx | bobyqa | neldermead
  double budget = 1;              ///< transmission-rate budget of the subproblem
  double cost_scale = 1;          ///< objective normalization (e.g. the periodic baseline's)
  double step = 0.1;              ///< initial step in cube coordinates
  int max_evaluations = 100;
  double xtol = 1e-4;
};

/// Runs the local method from z0; returns the number of evaluations used.
/// @throws std::invalid_argument for an unknown method.
int NloptPolish(const CubeObjective& f, std::vector<double> z0, const LocalPolishOptions& o);

/// The penalized scalar the non-COBYLA methods minimize (and the selection rule of a start).
double PenalizedObjective(const Evaluation& e, double budget, double cost_scale);

}  // namespace etsdre
