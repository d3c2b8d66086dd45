#include "etsdre/models/sdc_mixture.h"

#include <cmath>
#include <stdexcept>

namespace etsdre {

namespace {

std::string JoinNames(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

void RequireValid(const Model& model, const VecRef& weights, double tolerance) {
  std::string error;
  if (!IsValidSdcWeights(model, weights, &error, tolerance))
    throw std::invalid_argument("model '" + model.name() + "': SDC weights: " + error);
}

}  // namespace

bool IsValidSdcWeights(const Model& model, const VecRef& weights, std::string* error,
                       double tolerance) {
  const auto fail = [error](const std::string& message) {
    if (error) *error = message;
    return false;
  };
  const int count = model.num_factorizations();
  if (weights.size() != count)
    return fail("expected " + std::to_string(count) + " weights (" +
                JoinNames(model.factorization_names()) + "), got " +
                std::to_string(weights.size()));
  double sum = 0;
  for (int k = 0; k < count; ++k) {
    if (!std::isfinite(weights[k]) || weights[k] < -tolerance)
      return fail("weight " + std::to_string(k) + " is " + std::to_string(weights[k]) +
                  ", expected a finite number >= 0");
    sum += weights[k];
  }
  if (std::abs(sum - 1.0) > tolerance)
    return fail("weights sum to " + std::to_string(sum) + ", expected 1");
  return true;
}

void MixedSdc(const Model& model, const VecRef& weights, const VecRef& x, MatOut F, MatOut work,
              double tolerance) {
  if (weights.size() != model.num_factorizations() || !(weights.minCoeff() >= -tolerance) ||
      !(std::abs(weights.sum() - 1.0) <= tolerance))
    RequireValid(model, weights, tolerance);  // throws with the reason
  F.setZero();
  for (int k = 0; k < weights.size(); ++k) {
    if (weights[k] == 0.0) continue;
    model.Sdc(k, x, work);
    F += weights[k] * work;
  }
}

Eigen::VectorXd SdcWeights(const Model& model,
                           const std::vector<std::pair<std::string, double>>& named) {
  Eigen::VectorXd w = Eigen::VectorXd::Zero(model.num_factorizations());
  std::vector<bool> seen(w.size(), false);
  for (const auto& [name, value] : named) {
    const int k = model.FactorizationIndex(name);
    if (k < 0)
      throw std::invalid_argument("model '" + model.name() + "': unknown SDC factorization '" +
                                  name + "' (known: " + JoinNames(model.factorization_names()) +
                                  ")");
    if (seen[k])
      throw std::invalid_argument("model '" + model.name() + "': SDC factorization '" + name +
                                  "' given twice");
    seen[k] = true;
    w[k] = value;
  }
  RequireValid(model, w, kSdcSimplexTolerance);
  return w;
}

Eigen::VectorXd SdcWeights(const Model& model, const std::string& name) {
  return SdcWeights(model, {{name, 1.0}});
}

SdcMixture::SdcMixture(const Model& model, Eigen::VectorXd weights)
    : model_(&model), weights_(std::move(weights)), work_(model.num_states(), model.num_states()) {
  RequireValid(model, weights_, kSdcSimplexTolerance);
}

void SdcMixture::Evaluate(const VecRef& x, MatOut F) const {
  MixedSdc(*model_, weights_, x, F, work_);
}

}  // namespace etsdre
