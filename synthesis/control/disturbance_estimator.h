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
// Update() does not allocate after its first call, except in the reference computation (Eigen's
// MatrixFunctions exponential).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <string>
#include <vector>

#include "etsdre/models/model.h"
#include "etsdre/synthesis/control/hold_analysis.h"
#include "etsdre/synthesis/control/small_products.h"
#include "etsdre/synthesis/simulation/dop853.h"
#include "etsdre/synthesis/simulation/integrator.h"

namespace etsdre {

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
  bool IsValid(std::string* error) const;
};

class DisturbanceEstimator {
 public:
  /// `design` must outlive the estimator; `augmented` as in TrackingForm; T the sampling time.
  /// Throws std::invalid_argument for a model without disturbance channels or bad options.
  DisturbanceEstimator(const Model& design, bool augmented, double sampling_time,
                       const DisturbanceEstimatorOptions& options = {});

  /// Back to d_hat = w0 with no previous sample.
  void Reset();
  /// Sample at the measured plant state x and actuator position u (used when augmented): the
  /// first call after construction or Reset() keeps d_hat = w0, later ones predict from the
  /// previous sample under the command passed to Hold() and correct. Returns d_hat. False from
  /// ok() when the prediction failed (d_hat then kept).
  const Eigen::VectorXd& Update(const VecRef& x, const VecRef& u);
  /// The command the actuator holds from this sample on (u~ when augmented, else u).
  void Hold(const VecRef& command) { held_ = command; }

  const Eigen::VectorXd& estimate() const { return d_hat_; }
  /// The last prediction x_hat(t_i) (plant states) and its sensitivity S (n x q).
  Eigen::VectorXd predicted() const { return y_.head(n_); }
  const Eigen::MatrixXd& sensitivity() const { return S_; }
  bool ok() const { return ok_; }

 private:
  void Rhs(const Eigen::VectorXd& y, Eigen::VectorXd& dy);
  void Sensitivity(const VecRef& x);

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
  Eigen::LDLT<Eigen::MatrixXd> normal_;
  bool have_previous_ = false;
  bool ok_ = true;
};

}  // namespace etsdre
