#include "etsdre/synthesis/control/disturbance_estimator.h"

#include <stdexcept>

#include "etsdre/synthesis/control/hold_analysis.h"
#include "etsdre/synthesis/control/tracking_form.h"

namespace etsdre {

bool DisturbanceEstimatorOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!(gain > 0 && gain <= 1))
    return fail("disturbance_observer_gain: expected a number in (0, 1]");
  if (!(integrator.rtol > 0) || !(integrator.atol > 0))
    return fail("estimator integrator tolerances: expected positive numbers");
  return true;
}

DisturbanceEstimator::DisturbanceEstimator(const Model& design, bool augmented,
                                           double sampling_time,
                                           const DisturbanceEstimatorOptions& options)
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
      dp8_(n_ + (augmented ? m_ : 0), options.integrator) {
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
}

void DisturbanceEstimator::Reset() {
  d_hat_ = w0_;
  have_previous_ = false;
  ok_ = true;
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
    }
  }
  y_prev_.head(n_) = x;
  if (augmented_) y_prev_.tail(m_) = u;
  have_previous_ = true;
  return d_hat_;
}

}  // namespace etsdre
