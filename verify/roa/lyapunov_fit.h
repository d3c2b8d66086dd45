// etsdre/verify/roa/lyapunov_fit.h — a polynomial Lyapunov function fitted with Ceres.
//
//     V(x) = m(x)^T L^T L m(x) + delta |x|^2,
//
// m(x) the vector of monomials of degree 1..degree, L a full k x k matrix (k = len m). V is
// positive definite by construction (V >= delta |x|^2), whatever L. L is fitted by nonlinear
// least squares (Ceres, Levenberg-Marquardt) so that
//   * the decrease condition Vdot <= -eps V holds with margin on sampled states: one residual
//     per state, a smoothed hinge of  s = (Vdot + eps V) / |x|^2 + margin  (zero when s << 0);
//   * V follows the cost-to-go of simulated trajectories: one residual per trajectory point,
//     w (V(x) - J(x)) / J(x), J(x) = int_t^T |x(s)|^2 ds along the simulated trajectory;
//     this fixes the scale of V (the decrease condition alone is scale-invariant).
//     J is the maximal Lyapunov function of Vannelli and Vidyasagar for phi = |x|^2
//     (grad J . f = -|x|^2, J -> infinity at the boundary of the region of attraction).
//   * target "zubov" instead fits W = 1 - exp(-J / s) (s = zubov_scale), the solution of Zubov's
//     equation grad W . f = -(|x|^2 / s) (1 - W) with W in [0, 1) on the region of attraction
//     and W -> 1 at its boundary: residual w (V(x) - W(x)) per trajectory point; states whose
//     trajectories do not converge (FitData::outside_states) get the smoothed hinge
//     w_out max(0, 1 - V(x)) (V >= 1 outside the region), so the level sets of V near 1
//     approach the true boundary. With target cost_to_go and outside_level > 0 the same hinge,
//     w_out max(0, 1 - V(x) / outside_level), keeps V above that level outside the region, and
//     with inside_level > 0 the mirrored hinge w_in max(0, V(x) / inside_level - 1) keeps V
//     below that level on the states of converging trajectories.
// With k^2 parameters in k blocks and one residual per sample the Jacobian is dense in L; large
// fits (residuals x parameters above a threshold) use SPARSE_NORMAL_CHOLESKY (SuiteSparse
// CHOLMOD), which forms the k^2 x k^2 normal equations instead of a QR of the full Jacobian.
// L starts from the Cholesky factor of an initial quadratic P (e.g. the Lyapunov-equation P,
// which is the cost-to-go of the linearization for the integrand |x|^2).
//
//   FitData data = SimulateFitData(field, initial_states, {});        // trajectories
//   LyapunovFitResult fit = FitLyapunov(field, data, P0, {});
//   // fit.V (a PolynomialLyapunov or LiftedPolynomialLyapunov), fit.summary, CheckFit(*fit.V,
//   field, held_out, eps)
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "etsdre/verify/roa/lyapunov_candidate.h"

namespace etsdre {

struct LyapunovFitOptions {
  /// Largest monomial degree in m(x) (V has degree 2 * degree).
  int degree = 2;
  /// cost_to_go (V ~ J, relative residuals) | zubov (V ~ 1 - exp(-J / zubov_scale)).
  std::string target = "cost_to_go";
  /// s of the Zubov target W = 1 - exp(-J / s).
  double zubov_scale = 1.0;
  /// Weight of the hinge max(0, 1 - V) on non-converging states (target zubov), or of
  /// max(0, 1 - V / outside_level) (target cost_to_go with outside_level > 0).
  double outside_weight = 1.0;
  /// Target cost_to_go: the level V should exceed on non-converging states (0: no such term).
  double outside_level = 0.0;
  /// The level V should stay below on the states of converging trajectories
  /// (FitData::decrease_states): the smoothed hinge inside_weight max(0, V / inside_level - 1)
  /// (0: no such term). With outside_level above it, {V <= inside_level} is fitted to the
  /// simulated region, whatever the cost-to-go does near its boundary.
  double inside_level = 0.0;
  /// Weight of the inside_level hinge.
  double inside_weight = 1.0;
  /// V = |L m|^2 + delta |x|^2.
  double delta = 1e-3;
  /// eps of Vdot <= -eps V.
  double decrease_rate = 0.05;
  /// Required margin of (Vdot + eps V) / |x|^2.
  double margin = 0.02;
  /// Weight of the cost-to-go residuals relative to the decrease residuals.
  double cost_weight = 0.1;
  /// Smoothing width of the hinge.
  double hinge_smoothing = 1e-3;
  int max_iterations = 200;
  /// auto | dense_qr | dense_normal_cholesky | sparse_normal_cholesky (Ceres) |
  /// parallel_normal_cholesky (Ceres's Levenberg-Marquardt trust region on the same cost
  /// functions, run here on the dense normal equations: J^T J and J^T r in fixed chunks of 2048
  /// rows on `threads` threads, summed in chunk order, so the result does not depend on `threads`).
  std::string linear_solver = "auto";
  /// auto picks sparse_normal_cholesky above this many Jacobian entries.
  long sparse_threshold = 2000000;
  /// Ceres's num_threads, or the threads of parallel_normal_cholesky.
  int threads = 1;
  /// Coordinates j whose sin x_j and 2 sin^2(x_j / 2) join x as variables of m (empty: m is a
  /// polynomial in x; else V is a LiftedPolynomialLyapunov, m the monomials in z).
  std::vector<int> trig_coordinates;
  bool IsValid(std::string* error) const;
};

/// Training data: states where the decrease condition is imposed, and trajectory points with
/// their cost-to-go.
struct FitData {
  std::vector<Eigen::VectorXd> decrease_states;
  std::vector<Eigen::VectorXd> cost_states;
  std::vector<double> costs;
  /// States of trajectories that did not converge (kept with FitDataOptions::keep_outside).
  std::vector<Eigen::VectorXd> outside_states;
  int trajectories = 0;  ///< simulated
  int converged = 0;     ///< of which converged (only those contribute)
};

struct FitDataOptions {
  double horizon = 30.0;
  /// Trajectory points kept per trajectory (equally spaced in time, before convergence).
  int points_per_trajectory = 10;
  double converge_radius = 1e-3;
  double divergence_radius = 1e3;
  /// Points closer than this to the origin are not used (the hinge is normalized by |x|^2).
  double min_radius = 1e-2;
  /// Keep the states of non-converging trajectories (inside the box, when given) as outside_states.
  bool keep_outside = false;
  std::vector<double> box_lower, box_upper;
  /// Trajectories simulated in parallel (the data do not depend on it).
  int threads = 1;
};

/// Simulates `field` from each initial state and keeps the converged trajectories.
FitData SimulateFitData(const VectorField& field, const std::vector<Eigen::VectorXd>& initial,
                        const FitDataOptions& options = {});

struct LyapunovFitResult {
  bool success = false;
  std::string message;
  /// PolynomialLyapunov, or LiftedPolynomialLyapunov with trig_coordinates.
  std::unique_ptr<LyapunovCandidate> V;
  std::vector<std::vector<int>> monomials;  ///< exponents of m(x) (of m(z) when lifted)
  Eigen::MatrixXd L;
  double delta = 0;
  std::string linear_solver;  ///< the one used
  std::string ceres_report;   ///< Ceres BriefReport
  int residuals = 0, parameters = 0;
  double initial_cost = 0, final_cost = 0;
  double seconds = 0;
};

/// Fits L. `P0` (n x n, positive definite; empty: identity) initializes the linear block, or
/// `L0` (k x k, k the number of monomials; empty: not used) initializes all of L (a refit).
/// @throws std::invalid_argument for invalid options or data of the wrong dimension.
LyapunovFitResult FitLyapunov(const VectorField& field, const FitData& data,
                              const Eigen::MatrixXd& P0, const LyapunovFitOptions& options,
                              const Eigen::MatrixXd& L0 = {});

/// Appends b's states to a (the counts add).
void AppendFitData(FitData* a, const FitData& b);

/// H += G G^T on and below the diagonal (in 8 x 4 tiles, so a few entries above it too), G the
/// columns [begin, end) of the p x m column-major matrix at g (p a multiple of 8), H p x p
/// column-major: each entry one fused multiply-add chain over the columns in order. AVX2 when
/// the CPU has it and `portable` is false, else scalar std::fma: the same bits either way.
void GramLowerFma(const double* g, int p, int begin, int end, double* H, bool portable = false);

/// Decrease and positivity of a candidate on a set of states.
struct FitCheck {
  int states = 0;
  int decrease_satisfied = 0;  ///< Vdot <= -eps V
  int decrease_violated = 0;
  double worst_ratio = 0;    ///< max (Vdot + eps V) / |x|^2
  double min_v_over_r2 = 0;  ///< min V / |x|^2 (> 0: positive on the set)
};
FitCheck CheckFit(const LyapunovCandidate& V, const VectorField& field,
                  const std::vector<Eigen::VectorXd>& states, double eps);

}  // namespace etsdre
