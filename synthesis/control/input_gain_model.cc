#include "etsdre/synthesis/control/input_gain_model.h"

#include <utility>

namespace etsdre {

InputGainModel::InputGainModel(const Model& base)
    : base_(base),
      fused_(dynamic_cast<const FusedDynamics*>(&base)),
      u_(Eigen::VectorXd::Zero(base.num_inputs())),
      fx_(Eigen::VectorXd::Zero(base.num_states())),
      b1_(Eigen::MatrixXd::Zero(base.num_states(), base.num_inputs())),
      b2_(Eigen::MatrixXd::Zero(base.num_states(), base.num_disturbances())) {}

InputGainModel::InputGainModel(std::unique_ptr<Model> base)
    : owned_(std::move(base)),
      base_(*owned_),
      fused_(dynamic_cast<const FusedDynamics*>(owned_.get())),
      u_(Eigen::VectorXd::Zero(base_.num_inputs())),
      fx_(Eigen::VectorXd::Zero(base_.num_states())),
      b1_(Eigen::MatrixXd::Zero(base_.num_states(), base_.num_inputs())),
      b2_(Eigen::MatrixXd::Zero(base_.num_states(), base_.num_disturbances())) {}

std::unique_ptr<Model> InputGainModel::WithParameters(const ParameterSet& p) const {
  auto m = std::make_unique<InputGainModel>(base_.WithParameters(p));
  m->set_gain(theta_);
  return m;
}

void InputGainModel::InputMatrix(const VecRef& x, MatOut b1) const {
  base_.InputMatrix(x, b1);
  b1 *= theta_;
}

void InputGainModel::EvaluateDynamics(const double* x, const double* u, const double* w,
                                      double* out) const {
  const int n = base_.num_states(), m = base_.num_inputs(), q = base_.num_disturbances();
  for (int j = 0; j < m; ++j) u_(j) = theta_ * u[j];
  if (fused_ != nullptr) return fused_->EvaluateDynamics(x, u_.data(), w, out);
  const Eigen::Map<const Eigen::VectorXd> xv(x, n);
  base_.Drift(xv, fx_);
  Eigen::Map<Eigen::VectorXd> o(out, n);
  o = fx_;
  if (m > 0) {
    base_.InputMatrix(xv, b1_);
    o.noalias() += b1_ * u_;
  }
  if (w != nullptr && q > 0) {
    base_.DisturbanceMatrix(xv, b2_);
    o.noalias() += b2_ * Eigen::Map<const Eigen::VectorXd>(w, q);
  }
}

}  // namespace etsdre
