#include "etsdre/synthesis/control/input_gain_model.h"

#include <utility>

namespace etsdre {

InputGainModel::InputGainModel(const Model& base)
    : base_(base), rhs_(base), u_(Eigen::VectorXd::Zero(base.num_inputs())) {}

InputGainModel::InputGainModel(std::unique_ptr<Model> base) : InputGainModel(*base) {
  owned_ = std::move(base);  // base_ and rhs_ refer to the object, which owned_ now holds
}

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
  for (int j = 0; j < u_.size(); ++j) u_(j) = theta_ * u[j];
  rhs_.Evaluate(x, u_.data(), w, out);
}

}  // namespace etsdre
