// etsdre/models/sdc_mixture.h — convex combinations of a model's SDC factorizations.
//
// If F_1, ..., F_K are valid factorizations (F_k(x) x = f(x) - b2 w0), so is
//     F(x) = sum_k w_k F_k(x),   w_k >= 0,  sum_k w_k = 1,
// and the SDRE controller's behaviour depends on the choice: the tuner searches the weights on
// the simplex. Index k follows Model::factorization_names().
#pragma once

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "etsdre/models/model.h"

namespace etsdre {

/// Default tolerance on |sum_k w_k - 1| (weights are also required to be >= -tolerance).
inline constexpr double kSdcSimplexTolerance = 1e-9;

/// True if `weights` has one entry per factorization of `model`, every entry is finite and
/// >= -tolerance, and |sum - 1| <= tolerance. Otherwise false with a reason in *error.
bool IsValidSdcWeights(const Model& model, const VecRef& weights, std::string* error,
                       double tolerance = kSdcSimplexTolerance);

/// F = sum_k weights[k] F_k(x). `work` is an n x n scratch matrix (no allocation when F and
/// work are preallocated); factorizations with zero weight are not evaluated.
/// @throws std::invalid_argument if the weights are not on the simplex (IsValidSdcWeights).
void MixedSdc(const Model& model, const VecRef& weights, const VecRef& x, MatOut F, MatOut work,
              double tolerance = kSdcSimplexTolerance);

/// Weight vector from names: {{"paper", 0.7}, {"generic", 0.3}}; unnamed factorizations get 0.
/// @throws std::invalid_argument for an unknown name (listing the model's factorizations), a
///         repeated name, or weights not on the simplex.
Eigen::VectorXd SdcWeights(const Model& model,
                           const std::vector<std::pair<std::string, double>>& named);

/// The pure choice of one factorization by name (a unit vector).
/// @throws std::invalid_argument for an unknown name.
Eigen::VectorXd SdcWeights(const Model& model, const std::string& name);

/// A model with a fixed mixture and its workspace: Evaluate() never allocates.
class SdcMixture {
 public:
  /// @throws std::invalid_argument if the weights are not on the simplex.
  SdcMixture(const Model& model, Eigen::VectorXd weights);
  const Eigen::VectorXd& weights() const { return weights_; }
  void Evaluate(const VecRef& x, MatOut F) const;

 private:
  const Model* model_;
  Eigen::VectorXd weights_;
  mutable Eigen::MatrixXd work_;
};

}  // namespace etsdre
