// etsdre/synthesis/control/small_products.h — the plant's right-hand side and matrix-vector
// products on the loop's tiny dynamic-size blocks, in plain loops.
//
// Eigen's coefficient-based lazyProduct sums each coefficient over the inner index in increasing
// order; these loops do the same, so they give the same bits, without Eigen's per-call size
// handling, which costs more than the arithmetic at these sizes (n = 4, m = 1 for the ROV).
#pragma once

#include <Eigen/Core>

#include "etsdre/models/fused_dynamics.h"
#include "etsdre/models/model.h"

namespace etsdre {

/// The sums p_i = sum_j A[i + rows j] v[j], j in increasing order (A column-major rows x cols,
/// cols >= 1), stored (kAdd false) or added (kAdd true) to out[i].
template <bool kAdd>
inline void ColumnMajorProduct(const double* A, int rows, int cols, const double* v, double* out) {
  for (int i = 0; i < rows; ++i) {
    double p = A[i] * v[0];
    for (int j = 1; j < cols; ++j) p += A[i + rows * j] * v[j];
    if constexpr (kAdd) {
      out[i] += p;
    } else {
      out[i] = p;
    }
  }
}

/// out[i] = sum_j A[i + rows j] v[j] for i < rows; cols >= 1.
inline void SetProduct(const double* A, int rows, int cols, const double* v, double* out) {
  ColumnMajorProduct<false>(A, rows, cols, v, out);
}

/// out[i] += sum_j A[i + rows j] v[j] for i < rows (the sum first, then added); nothing when
/// cols == 0.
inline void AddProduct(const double* A, int rows, int cols, const double* v, double* out) {
  if (cols > 0) ColumnMajorProduct<true>(A, rows, cols, v, out);
}

class PlantRhs {
 public:
  explicit PlantRhs(const Model& model)
      : model_(model),
        fused_(dynamic_cast<const FusedDynamics*>(&model)),
        n_(model.num_states()),
        m_(model.num_inputs()),
        q_(model.num_disturbances()),
        fx_(Eigen::VectorXd::Zero(n_)),
        b1_(Eigen::MatrixXd::Zero(n_, m_)),
        b2_(Eigen::MatrixXd::Zero(n_, q_)) {}

  /// out[0, n) for the state x (n entries), the applied input u (m) and the disturbance w (q;
  /// nullptr: no b2 term, DisturbanceMatrix not called). out must not alias x, u or w.
  void Evaluate(const double* x, const double* u, const double* w, double* out) {
    if (fused_ != nullptr) return fused_->EvaluateDynamics(x, u, q_ > 0 ? w : nullptr, out);
    const Eigen::Map<const Eigen::VectorXd> xv(x, n_);
    model_.Drift(xv, fx_);
    model_.InputMatrix(xv, b1_);
    const double* f = fx_.data();
    for (int i = 0; i < n_; ++i) out[i] = f[i];
    AddProduct(b1_.data(), n_, m_, u, out);
    if (w != nullptr && q_ > 0) {
      model_.DisturbanceMatrix(xv, b2_);
      AddProduct(b2_.data(), n_, q_, w, out);
    }
  }

 private:
  const Model& model_;
  const FusedDynamics* const fused_;
  const int n_, m_, q_;
  Eigen::VectorXd fx_;
  Eigen::MatrixXd b1_, b2_;
};

}  // namespace etsdre
