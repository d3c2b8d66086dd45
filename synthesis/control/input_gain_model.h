// etsdre/synthesis/control/input_gain_model.h — a design model whose input matrix is scaled by
// an estimated effectiveness theta (controller.input_gain_estimate: scalar):
//
//     xdot = f(x) + theta b1(x) u + b2(x) w,
//
// everything else (drift, b2, its Jacobian, w0, the SDC factorizations, bounds) forwarded to the
// base model. theta starts at 1 (the base model bit for bit in every method but the fused
// right-hand side, which scales u instead of b1) and is set by the estimator at each sample
// (disturbance_estimator.h); the tracking form, the law's Riccati solve and feedforward, the
// packet planner and the estimator's own prediction all see theta b1 through this one object.
// Not thread-safe to mutate: one per closed-loop run.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "etsdre/models/fused_dynamics.h"
#include "etsdre/models/model.h"
#include "etsdre/synthesis/control/small_products.h"

namespace etsdre {

class InputGainModel final : public Model, public FusedDynamics {
 public:
  /// `base` must outlive this model.
  explicit InputGainModel(const Model& base);
  /// Owns its base (WithParameters).
  explicit InputGainModel(std::unique_ptr<Model> base);

  double gain() const { return theta_; }
  void set_gain(double theta) { theta_ = theta; }
  const Model& base() const { return base_; }

  std::string name() const override { return base_.name(); }
  int num_states() const override { return base_.num_states(); }
  int num_inputs() const override { return base_.num_inputs(); }
  int num_disturbances() const override { return base_.num_disturbances(); }
  std::vector<std::string> state_names() const override { return base_.state_names(); }
  std::vector<std::string> input_names() const override { return base_.input_names(); }
  std::vector<std::string> state_units() const override { return base_.state_units(); }
  std::vector<std::string> input_units() const override { return base_.input_units(); }
  std::vector<InputBound> input_bounds() const override { return base_.input_bounds(); }
  const ParameterSet& parameters() const override { return base_.parameters(); }
  /// The base with other parameters, wrapped at the same theta.
  std::unique_ptr<Model> WithParameters(const ParameterSet& p) const override;
  std::vector<std::string> fixed_parameters() const override { return base_.fixed_parameters(); }
  void Drift(const VecRef& x, VecOut f) const override { base_.Drift(x, f); }
  /// theta b1(x).
  void InputMatrix(const VecRef& x, MatOut b1) const override;
  void DisturbanceMatrix(const VecRef& x, MatOut b2) const override {
    base_.DisturbanceMatrix(x, b2);
  }
  void DriftJacobian(const VecRef& x, MatOut J) const override { base_.DriftJacobian(x, J); }
  void ConstantDisturbance(VecOut w0) const override { base_.ConstantDisturbance(w0); }
  std::vector<std::string> factorization_names() const override {
    return base_.factorization_names();
  }
  int num_factorizations() const override { return base_.num_factorizations(); }
  void Sdc(int k, const VecRef& x, MatOut F) const override { base_.Sdc(k, x, F); }
  /// f(x) + b1(x) (theta u) + b2(x) w: the base's PlantRhs (its fused form when it has one).
  void EvaluateDynamics(const double* x, const double* u, const double* w,
                        double* out) const override;

 private:
  std::unique_ptr<Model> owned_;
  const Model& base_;
  mutable PlantRhs rhs_;
  double theta_ = 1.0;
  mutable Eigen::VectorXd u_;
};

}  // namespace etsdre
