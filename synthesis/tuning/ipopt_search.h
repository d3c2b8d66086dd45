// etsdre/synthesis/tuning/ipopt_search.h — Ipopt (interior point, Ipopt 3.11) on a smooth
// formulation of a tuning subproblem:
//     minimize f(z)  subject to  g_j(z) <= 0,  z in [0, 1]^d,
// with gradients by forward differences (step `fd_step` in cube coordinates, backward at the
// upper bound) whose d + 1 simulations run as one parallel batch, and a limited-memory
// quasi-Newton Hessian. It is meant for problems where f and g are smooth in z: the periodic
// controller's cost over Q, R, gamma, or the event-triggered problem with the transmission
// count replaced by the smooth surrogate Evaluation::smooth_rate (docs/tuning.md compares it
// with the NLopt path).
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace etsdre {

struct SmoothProblem {
  int dimension = 0;
  int constraints = 0;
  /// values[i] = {f, g_1, ..., g_m} at zs[i]; the batch may be evaluated in parallel.
  std::function<std::vector<std::vector<double>>(const std::vector<std::vector<double>>& zs)> batch;
};

struct IpoptSearchOptions {
  int max_iterations = 25;
  double fd_step = 1e-2;
  double tol = 1e-5;
  int print_level = 0;
};

struct IpoptOutcome {
  std::vector<double> z;
  double f = 0;
  std::string status;   ///< Ipopt's return status, as text
  int evaluations = 0;  ///< points simulated (including the difference steps)
};

/// Runs Ipopt from z0. Never throws for a failed solve (status says why).
IpoptOutcome IpoptMinimize(const SmoothProblem& p, std::vector<double> z0,
                           const IpoptSearchOptions& o);

}  // namespace etsdre
