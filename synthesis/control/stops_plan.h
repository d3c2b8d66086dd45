// etsdre/synthesis/control/stops_plan.h — a packet planned with the actuator's stops (scenario
// key controller.packet_plan: stops; input augmentation, hold: packet).
//
// At a transmitting sample t_k the controller knows the tracking form frozen at the measured
// state (tracking_form.h), the error e and exosystem state z = [z_d; d_hat] of that sample and
// the P = [P11, P12] of its game Riccati solve (8). With s = [e; z] the frozen form without the
// discount shift alpha, s' = (A + alpha I) s + B1 v (v the actuator-rate command, A, B1 of (6)),
// sampled with the rate held over each interval (Van Loan: Phi, G), predicts over H samples
//     s_{i+1} = Phi s_i + G v_i,   i = 0 .. H-1,
// and the actuator position u is a state of it: u_{i+1} = u_i + T v_i (B1 = [0; I; 0]). The plan
// minimizes the sampled quadratic cost with the Riccati value as terminal cost,
//     J_H(v) = sum_{i=1}^{H-1} T e_i^T Qa e_i + sum_{i=0}^{H-1} T v_i^T R v_i
//              + e_H^T P11 e_H + 2 e_H^T P12 z_H,                                       (P)
// subject to the stops at every sample, lower <= u_i <= upper (i = 1 .. H). u is affine in t on
// each interval, so the stops hold at every instant of the horizon. In the positions
// y = (u_1, ..., u_H) the rates are v_i = (u_{i+1} - u_i) / T, (P) is a convex quadratic
// 0.5 y^T A y + b^T y (A positive definite: R > 0) over a box, solved by SolveBoxQp below.
//
// The packet: when the unconstrained minimizer of (P) keeps u inside the stops at every sample,
// no constraint of (P) is active and the packet is today's (packet_law, bit for bit: Plan
// returns false and the caller composes the SDRE packet). Otherwise the packet is the first N
// rates of the constrained minimizer (N = packet_length <= H). Guarantee: the planned positions
// are inside the stops (to the solver's tolerance; the actuator's rate clamp of rate_limit: stops
// removes the rest) and the plan is the exact minimizer of (P) when SolveBoxQp reports
// convergence (KKT residual below its tolerance). (P) is a model of the frozen linearization: it
// gives no closed-loop guarantee for the nonlinear plant (no terminal set, no recursive
// feasibility argument beyond the box being feasible for every u_0 inside the stops).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "etsdre/models/model.h"
#include "etsdre/synthesis/control/tracking_form.h"

namespace etsdre {

/// What SolveBoxQp did.
struct BoxQpResult {
  bool converged = false;  ///< KKT residual below the tolerance
  int iterations = 0;
  /// || y - clamp(y - (A y + b)) ||_inf, zero exactly at the minimizer.
  double kkt_residual = 0;
};

/// min 0.5 y^T A y + b^T y subject to lo <= y <= hi (A symmetric positive definite, lo <= hi),
/// by the primal active-set method (Nocedal and Wright, Algorithm 16.3, for bounds): the
/// minimizer over the free coordinates with the working set fixed, a step to the first bound it
/// meets (which joins the set), and, where stationary, the release of the fixed coordinate whose
/// gradient points most into the box; optimal when none does. The objective does not increase
/// along the steps and decreases on every step of positive length, so without degenerate (zero
/// length) steps no working set repeats and the method ends in finitely many iterations; the
/// iteration cap and `converged` (the KKT residual) cover the rest.
/// `y` is the start (clamped into the box) and the result.
BoxQpResult SolveBoxQp(const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
                       const Eigen::VectorXd& lo, const Eigen::VectorXd& hi, Eigen::VectorXd& y,
                       int max_iterations = 500, double tolerance = 1e-10);

/// The plan (P) above for one form; reused across messages.
class StopsPlanner {
 public:
  /// `form` must outlive the planner; Qa (na x na), R (m x m) the design weights, T the
  /// sampling time, H >= 1 the horizon. Throws std::invalid_argument on bad sizes.
  StopsPlanner(const TrackingForm& form, const Eigen::MatrixXd& Qa, const Eigen::MatrixXd& R,
               double T, int horizon);
  /// From the form's last Evaluate, the error e, exosystem state z, the actuator position u and
  /// the Riccati blocks. True when a stop is active in (P): rates() then holds the H planned
  /// rates (m x H). False when the unconstrained minimizer stays inside the stops (rates()
  /// holds it) or the model could not be sampled (non-finite; rates() untouched).
  bool Plan(const Eigen::VectorXd& e, const Eigen::VectorXd& z, const Eigen::VectorXd& u,
            const Eigen::MatrixXd& P11, const Eigen::MatrixXd& P12);
  const Eigen::MatrixXd& rates() const { return rates_; }
  /// The planned positions u_1 .. u_H (m x H) of the last Plan.
  const Eigen::MatrixXd& positions() const { return positions_; }
  const BoxQpResult& last_solve() const { return last_; }
  /// 0.5 y^T A y + b^T y of the last Plan's problem at positions y (m H, sample-major).
  double Objective(const Eigen::VectorXd& y) const;
  /// A and b of the last Plan's problem 0.5 y^T A y + b^T y.
  const Eigen::MatrixXd& A() const { return A_; }
  const Eigen::VectorXd& b() const { return b_; }
  int horizon() const { return H_; }

 private:
  const TrackingForm& form_;
  Eigen::MatrixXd Qa_, R_;
  const double T_;
  const int H_;
  std::vector<InputBound> bounds_;
  Eigen::MatrixXd A_, rates_, positions_;
  Eigen::VectorXd b_;
  BoxQpResult last_;
};

}  // namespace etsdre
