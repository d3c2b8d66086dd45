// etsdre/models/fused_dynamics.h — an optional capability of a Model: the whole right-hand side
// f(x) + b1(x) u + b2(x) w in one call on raw arrays.
//
// The simulator, the disturbance estimator and the actuator's model copy evaluate the plant's
// right-hand side tens of thousands of times per run on 4- to 6-entry vectors; through Drift,
// InputMatrix and DisturbanceMatrix each evaluation costs three virtual calls, their size checks
// and copies, more than the model itself. AutoDiffModel implements this interface with its
// compile-time sizes; callers find it with dynamic_cast once (PlantRhs,
// synthesis/control/small_products.h) and fall back to the three calls for other models.
#pragma once

namespace etsdre {

class FusedDynamics {
 public:
  virtual ~FusedDynamics();  // out of line (autodiff_model.cc): one vtable and typeinfo
  /// out = (f(x) + b1(x) u) + b2(x) w, x and out n entries, u m, w q (nullptr: no b2 term, as
  /// for w = 0 but b2 not evaluated); each product summed over its inner index in increasing
  /// order, then added, which are the bits of Drift, InputMatrix, DisturbanceMatrix and Eigen's
  /// coefficient-based lazyProduct. out must not alias x, u or w.
  virtual void EvaluateDynamics(const double* x, const double* u, const double* w,
                                double* out) const = 0;
};

}  // namespace etsdre
