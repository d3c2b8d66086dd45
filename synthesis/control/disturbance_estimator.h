// etsdre/synthesis/control/disturbance_estimator.h — the constant-disturbance estimate d_hat
// of offset-free tracking (controller.offset_free: disturbance_model; tracking_form.h) from the
// sampled plant state and the design model.
//
// The controller sees the plant state at the samples t_i = iT only. Between samples the actuator
// holds the command transmitted at t_{i-1} (zero-order hold; with input augmentation the held
// command is the fin rate u~ and the actuator position u is a measured state). At sample i the
// estimator
//   1. predicts x_hat(t_i) by integrating the design model from the measured x(t_{i-1}),
//          x' = F(x) x + b1(x) sat(u) + b2(x) d_hat_{i-1},    u' = u~_held (augmented)
//      (F(x) x = f(x) - b2(x) w0: the model's w0 is replaced by the estimate), with the
//      8th-order Dormand-Prince pair (dop853.h) at rtol 1e-10, atol 1e-12;
//   2. corrects  d_hat_i = d_hat_{i-1} + L S^+ (x(t_i) - x_hat(t_i)),
//      with S = dx(T)/dd = (int_0^T e^{J s} ds) b2 the sensitivity of the prediction to d at the
//      linearization J = df/dx(x(t_{i-1})) (Van Loan, HeldExponentials of hold_analysis.h; the
//      x-derivatives of b1(x) sat(u) and b2(x) (d - w0), zero for the ROV, are left out), S^+ its
//      least-squares pseudo-inverse (q <= n), and the gain L in (0, 1]. S is the top right block
//      of the Van Loan exponential alone, by scaling and squaring with a Taylor polynomial
//      truncated below one unit roundoff (HeldInputResponse, hold_analysis.h).
// d_hat_0 = w0, the design model's constant disturbance (ConstantDisturbance).
//
// Properties. A constant d_hat is a fixed point iff the design model with d = d_hat reproduces
// the measured sample-to-sample motion, whatever S (S only sets the rate): on the nominal plant
// (plant = design, no external w) d_hat stays at w0 up to the integration tolerances. For a
// plant whose dynamics differ from the design's only by a constant disturbance d, the prediction
// error is x(t_i) - x_hat(t_i) = S (d - d_hat_{i-1}) + O(|d - d_hat|^2, T |d - d_hat| |dJ|),
// so the estimation error shrinks by (1 - L) per sample (to first order): L = 1 is one-step
// (deadbeat) for a linear plant. Other parameter errors (a Monte Carlo plant's masses and
// hydrodynamic coefficients) enter d_hat as an equivalent input disturbance that follows the
// transients; the default L = 0.5 halves that sample-to-sample echo and still reaches 1e-3 of
// an initial error in 10 samples (2 s at T = 0.2 s, fast next to the 15 s set-point steps).
//
// Accuracy. Both integrators hold each step's local error to the same tolerances, so the
// prediction is accurate to about rtol |x| over an interval either way, a tenth of the plant's
// own integration error at its rtol 1e-9; a prediction error e moves d_hat by L S^+ e in that
// sample and by at most |S^+ e| in all (the corrections sum L (1 - L)^k = 1), so the two
// computations' estimates agree to |S^+| times the tolerance (tests/disturbance_estimator_test.cc
// checks the shipped offset-free scenarios against the reference computation).
//
// The input effectiveness theta (controller.input_gain_estimate: scalar). The design model is
// then an InputGainModel (input_gain_model.h): x' = f(x) + theta b1(x) sat(u) + b2(x) d, theta
// an unknown scalar near 1 (the fins' effectiveness against the design's b1), estimated beside
// d_hat. With both estimates taken at sample i - 1 the prediction error is, to first order,
//     x(t_i) - x_hat(t_i) = S (d - d_hat_{i-1}) + S_th,i (theta - theta_hat_{i-1}),
//     S_th,i = (int_0^T e^{J s} ds) b1(x(t_{i-1})) u_bar_i,
// u_bar_i the mean of sat(u) over the interval (the held command, or, augmented, the mean of sat
// of the position's ramp u_{i-1} + s u~, in closed form). In d units: r_i = S^+ (x - x_hat)
// (the correction of the d update above) and g_i = S^+ S_th,i. The d update (gain L) keeps
// running; it absorbs a theta error as d, so its own error is d - d_hat_i = a_i + D_i (theta -
// theta_hat),
//     D_i = D_{i-1} - L psi_i,      psi_i = D_{i-1} + g_i,       r_i = a_{i-1} + psi_i dtheta,
// (a_i the part not due to theta: (1 - L)^i of the initial error and the other model errors),
// D_0 = -g_1: the first interval cannot tell d from theta (psi_1 = 0, d_hat takes it all).
// psi_i is the regressor of theta: with L = 1, psi_i = g_i - g_{i-1}, the change of sat(u)'s
// d-equivalent between intervals. theta is estimated by recursive least squares with
// forgetting lambda and a bounded covariance (P_0 = p_max):
//     P^- = min(P_{i-1} / lambda, p_max),   k = P^- psi / (1 + P^- |psi|^2),
//     theta_hat_i = clamp(theta_hat_{i-1} + k^T r_i, lower, upper),   P_i = P^- / (1 + P^-
//     |psi|^2),
// then d_hat_i += D_i (theta_hat_i - theta_hat_{i-1}) (the d error's share of the theta change:
// with L = 1 this keeps the model's prediction at the last interval's input unchanged) and the
// InputGainModel is set to theta_hat_i for the law and the next prediction.
// Without excitation (sat(u) constant, L = 1: psi = 0) k = 0: theta_hat is kept exactly, and P
// is bounded by p_max, so a later excitation does not meet a covariance blown up by the
// forgetting. The projection keeps theta_hat in [lower, upper]. No convergence guarantee for the
// nonlinear loop: for a plant that differs from the design only by d and theta, with the
// linearization exact and psi persistently exciting, theta_hat -> theta (the least-squares
// fixed point); other model errors that correlate with sat(u) move theta_hat too.
//
// Update() does not allocate after its first call, except in the reference computation (Eigen's
// MatrixFunctions exponential).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <string>
#include <vector>

#include "etsdre/models/model.h"
#include "etsdre/synthesis/control/hold_analysis.h"
#include "etsdre/synthesis/control/input_gain_model.h"
#include "etsdre/synthesis/control/small_products.h"
#include "etsdre/synthesis/simulation/dop853.h"
#include "etsdre/synthesis/simulation/integrator.h"

namespace etsdre {

/// The estimate of the input effectiveness theta (above).
struct InputGainEstimatorOptions {
  /// controller.input_gain_estimate: none (false) | scalar (true).
  bool enabled = false;
  /// Forgetting factor lambda in (0, 1] (controller.input_gain_forgetting).
  double forgetting = 0.98;
  /// Projection interval of theta_hat, 0 < lower <= 1 <= upper (controller.input_gain_lower,
  /// input_gain_upper).
  double lower = 0.5;
  double upper = 2.0;
  /// p_max > 0, the initial and largest covariance of theta_hat, in the inverse square of the
  /// disturbance's units (controller.input_gain_covariance).
  double covariance = 100.0;
};

struct DisturbanceEstimatorOptions {
  /// Correction gain L in (0, 1] (scenario key controller.disturbance_observer_gain).
  double gain = 0.5;
  /// Tolerances of the prediction (tighter than the plant's 1e-9 so the nominal estimate stays
  /// at w0 to the plant's integration error).
  DormandPrinceOptions integrator{.rtol = 1e-10, .atol = 1e-12};
  /// The reference computation: the 5th-order pair (integrator.h) for the prediction and the
  /// Van Loan exponential for S at every sample (the tests and closed_loop_benchmark compare
  /// the default against it; not a scenario key).
  bool reference_computation = false;
  InputGainEstimatorOptions input_gain{};
  bool IsValid(std::string* error) const;
};

class DisturbanceEstimator {
 public:
  /// `design` must outlive the estimator; `augmented` as in TrackingForm; T the sampling time.
  /// Throws std::invalid_argument for a model without disturbance channels or bad options.
  /// With options.input_gain.enabled `gain_model` is required: the design model (so `design` is
  /// *gain_model), whose theta the estimator sets.
  DisturbanceEstimator(const Model& design, bool augmented, double sampling_time,
                       const DisturbanceEstimatorOptions& options = {},
                       InputGainModel* gain_model = nullptr);

  /// Back to d_hat = w0 (and theta_hat = 1, P = p_max, D = 0) with no previous sample.
  void Reset();
  /// Sample at the measured plant state x and actuator position u (used when augmented): the
  /// first call after construction or Reset() keeps d_hat = w0, later ones predict from the
  /// previous sample under the command passed to Hold() and correct. Returns d_hat. False from
  /// ok() when the prediction failed (d_hat then kept).
  const Eigen::VectorXd& Update(const VecRef& x, const VecRef& u);
  /// The command the actuator holds from this sample on (u~ when augmented, else u).
  void Hold(const VecRef& command) { held_ = command; }

  const Eigen::VectorXd& estimate() const { return d_hat_; }
  /// theta_hat (1 without input_gain) and its covariance P.
  double input_gain() const { return theta_; }
  double input_gain_covariance() const { return P_; }
  /// The last prediction x_hat(t_i) (plant states) and its sensitivity S (n x q).
  Eigen::VectorXd predicted() const { return y_.head(n_); }
  const Eigen::MatrixXd& sensitivity() const { return S_; }
  bool ok() const { return ok_; }

 private:
  void Rhs(const Eigen::VectorXd& y, Eigen::VectorXd& dy);
  void Sensitivity(const VecRef& x);
  void UpdateInputGain();

  const Model& model_;
  const bool augmented_;
  const double T_;
  const DisturbanceEstimatorOptions options_;
  const int n_, m_, q_;
  const std::vector<InputBound> bounds_;
  PlantRhs plant_;        // f + b1 u + b2 w of the design model
  DormandPrince dp_;      // reference computation
  DormandPrince853 dp8_;  // default
  Eigen::VectorXd w0_, d_hat_, held_, y_, y_prev_, fx_, applied_, dd_, corr_;
  Eigen::MatrixXd b2_, J_, S_, StS_;
  HeldResponseWork work_;
  // input_gain
  InputGainModel* const gain_model_;
  double theta_ = 1.0, P_ = 0;
  bool first_prediction_ = true;
  Eigen::VectorXd D_, g_, psi_;
  Eigen::MatrixXd b1_, bth_, Sth_;
  HeldResponseWork work_th_;
  Eigen::LDLT<Eigen::MatrixXd> normal_;
  bool have_previous_ = false;
  bool ok_ = true;
};

}  // namespace etsdre
