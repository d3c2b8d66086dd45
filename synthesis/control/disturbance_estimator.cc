#include "etsdre/synthesis/control/disturbance_estimator.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "etsdre/synthesis/control/hold_analysis.h"
#include "etsdre/synthesis/control/tracking_form.h"

namespace etsdre {
namespace {

/// The mean of sat(u0 + s v) over s in [0, T]: the integral of the clamp over the ramp's range
/// [a, b] (below the lower bound, between, above the upper one) divided by its length.
double MeanSaturated(double u0, double v, double T, const InputBound& bound) {
  const double u1 = u0 + v * T;
  const double a = std::min(u0, u1), b = std::max(u0, u1);
  if (!(b - a > 1e-12 * std::max(1.0, std::abs(a)))) return Saturate(0.5 * (u0 + u1), bound);
  const double lo = bound.lower, hi = bound.upper;
  double integral = 0;
  if (a < lo) integral += (std::min(b, lo) - a) * lo;
  const double l = std::max(a, lo), h = std::min(b, hi);
  if (h > l) integral += 0.5 * (h - l) * (h + l);
  if (b > hi) integral += (b - std::max(a, hi)) * hi;
  return integral / (b - a);
}

}  // namespace

bool DisturbanceEstimatorOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!(gain > 0 && gain <= 1))
    return fail("disturbance_observer_gain: expected a number in (0, 1]");
  if (!(integrator.rtol > 0) || !(integrator.atol > 0))
    return fail("estimator integrator tolerances: expected positive numbers");
  if (input_gain.enabled) {
    if (!(input_gain.forgetting > 0 && input_gain.forgetting <= 1))
      return fail("input_gain_forgetting: expected a number in (0, 1]");
    if (!(input_gain.lower > 0 && input_gain.lower <= 1 && input_gain.upper >= 1 &&
          std::isfinite(input_gain.upper)))
      return fail(
          "input_gain_lower, input_gain_upper: expected 0 < lower <= 1 <= upper, upper finite");
    if (!(input_gain.covariance > 0) || !std::isfinite(input_gain.covariance))
      return fail("input_gain_covariance: expected a positive number");
  }
  return true;
}

DisturbanceEstimator::DisturbanceEstimator(const Model& design, bool augmented,
                                           double sampling_time,
                                           const DisturbanceEstimatorOptions& options,
                                           InputGainModel* gain_model)
    : model_(design),
      augmented_(augmented),
      T_(sampling_time),
      options_(options),
      n_(design.num_states()),
      m_(design.num_inputs()),
      q_(design.num_disturbances()),
      bounds_(design.input_bounds()),
      plant_(design),
      dp_(n_ + (augmented ? m_ : 0), options.integrator),
      dp8_(n_ + (augmented ? m_ : 0), options.integrator),
      gain_model_(options.input_gain.enabled ? gain_model : nullptr) {
  std::string err;
  if (!options_.IsValid(&err)) throw std::invalid_argument("disturbance estimator: " + err);
  if (q_ == 0)
    throw std::invalid_argument("disturbance estimator: model '" + design.name() +
                                "' has no disturbance channel");
  if (!(sampling_time > 0))
    throw std::invalid_argument("disturbance estimator: expected a positive sampling time");
  w0_.setZero(q_);
  model_.ConstantDisturbance(w0_);
  d_hat_ = w0_;
  held_.setZero(m_);
  y_.setZero(n_ + (augmented_ ? m_ : 0));
  y_prev_ = y_;
  fx_.setZero(n_);
  applied_.setZero(m_);
  dd_.setZero(q_);
  corr_.setZero(q_);
  b2_.setZero(n_, q_);
  J_.setZero(n_, n_);
  S_.setZero(n_, q_);
  StS_.setZero(q_, q_);
  // Factored once (of I) rather than assigned from LDLT(q): that leaves info() uninitialized, and
  // the assignment reads it (UBSan: invalid load of ComputationInfo). Update uses the factor only
  // after Sensitivity has computed it.
  normal_.compute(Eigen::MatrixXd::Identity(q_, q_));
  if (options_.input_gain.enabled) {
    if (gain_model == nullptr || static_cast<const Model*>(gain_model) != &design)
      throw std::invalid_argument(
          "disturbance estimator: input_gain needs the design model as an InputGainModel");
    D_.setZero(q_);
    g_.setZero(q_);
    psi_.setZero(q_);
    b1_.setZero(n_, m_);
    bth_.setZero(n_, 1);
    Sth_.setZero(n_, 1);
    P_ = options_.input_gain.covariance;
    gain_model_->set_gain(theta_);
  }
}

void DisturbanceEstimator::Reset() {
  d_hat_ = w0_;
  have_previous_ = false;
  ok_ = true;
  if (gain_model_ != nullptr) {
    theta_ = 1.0;
    P_ = options_.input_gain.covariance;
    D_.setZero();
    first_prediction_ = true;
    gain_model_->set_gain(theta_);
  }
}

void DisturbanceEstimator::UpdateInputGain() {
  // g = S^+ S_th, S_th = (int_0^T e^{J s} ds) b1(x_{i-1}) u_bar (J from Sensitivity).
  gain_model_->base().InputMatrix(y_prev_.head(n_), b1_);
  bth_.setZero();
  for (int j = 0; j < m_; ++j) {
    const double u0 = augmented_ ? y_prev_(n_ + j) : held_(j);
    const double ubar =
        augmented_ ? MeanSaturated(u0, held_(j), T_, bounds_[j]) : Saturate(u0, bounds_[j]);
    bth_.col(0) += ubar * b1_.col(j);
  }
  if (options_.reference_computation || !HeldInputResponse(J_, bth_, T_, Sth_, work_th_))
    HeldExponentials(J_, bth_, T_, nullptr, &Sth_);
  g_.noalias() = S_.transpose() * Sth_.col(0);
  g_ = normal_.solve(g_);
  // The first interval cannot separate d from theta: D_0 = -g_1, so psi_1 = 0.
  if (first_prediction_) D_ = -g_;
  first_prediction_ = false;
  psi_ = D_ + g_;
  // RLS with forgetting and a bounded covariance; r = corr_ (S^+ of the prediction error).
  const InputGainEstimatorOptions& o = options_.input_gain;
  const double Pm = std::min(P_ / o.forgetting, o.covariance);
  const double denom = 1.0 + Pm * psi_.squaredNorm();
  const double step = Pm * psi_.dot(corr_) / denom;
  P_ = Pm / denom;
  D_ -= options_.gain * psi_;
  const double theta = std::clamp(theta_ + step, o.lower, o.upper);
  if (std::isfinite(theta)) {
    d_hat_.noalias() += (theta - theta_) * D_;
    theta_ = theta;
  }
  gain_model_->set_gain(theta_);
}

void DisturbanceEstimator::Rhs(const Eigen::VectorXd& y, Eigen::VectorXd& dy) {
  for (int j = 0; j < m_; ++j)
    applied_(j) = Saturate(augmented_ ? y(n_ + j) : held_(j), bounds_[j]);
  // dy = f + b1 sat(u) + b2 (d_hat - w0); q >= 1 (checked at construction).
  plant_.Evaluate(y.data(), applied_.data(), dd_.data(), dy.data());
  if (augmented_)
    for (int j = 0; j < m_; ++j) dy(n_ + j) = held_(j);
}

void DisturbanceEstimator::Sensitivity(const VecRef& x) {
  model_.DriftJacobian(x, J_);
  model_.DisturbanceMatrix(x, b2_);
  if (options_.reference_computation || !HeldInputResponse(J_, b2_, T_, S_, work_))
    HeldExponentials(J_, b2_, T_, nullptr, &S_);
  StS_.noalias() = S_.transpose() * S_;
  normal_.compute(StS_);
}

const Eigen::VectorXd& DisturbanceEstimator::Update(const VecRef& x, const VecRef& u) {
  if (have_previous_) {
    Sensitivity(y_prev_.head(n_));
    y_ = y_prev_;
    dd_ = d_hat_ - w0_;  // f(x) already holds b2 w0
    const auto rhs = [this](double, const Eigen::VectorXd& y, Eigen::VectorXd& dy) { Rhs(y, dy); };
    ok_ = options_.reference_computation ? dp_.Integrate(rhs, 0.0, T_, y_)
                                         : dp8_.Integrate(rhs, 0.0, T_, y_);
    if (ok_ && normal_.info() == Eigen::Success) {
      // d_hat += L (S^T S)^-1 S^T (x - x_hat)
      fx_ = x - y_.head(n_);
      corr_.noalias() = S_.transpose() * fx_;
      corr_ = normal_.solve(corr_);
      d_hat_.noalias() += options_.gain * corr_;
      if (gain_model_ != nullptr) UpdateInputGain();
    }
  }
  y_prev_.head(n_) = x;
  if (augmented_) y_prev_.tail(m_) = u;
  have_previous_ = true;
  return d_hat_;
}

}  // namespace etsdre
