// etsdre/models/model.h — the plant interface every etsdre algorithm works on.
//
// A model is a nonlinear plant in input-affine form
//
//     xdot = f(x) + b1(x) u + b2(x) w,                                     (paper eq. (1))
//
// with n states, m inputs (m may be 0: an autonomous vector field) and q disturbance
// channels, together with one or more state-dependent-coefficient (SDC) factorizations
//
//     f(x) = F_k(x) x + b2(x) w0,                                           (paper Sec. III-A)
//
// where w0 is the model's constant disturbance (zero for most plants; the ROV's net
// buoyancy d1 of eq. (19)). Any convex combination of valid factorizations is valid.
//
// Models are written as templated functors (see models/autodiff_model.h) and used through
// this runtime interface, which is what the controller, simulator, tuner and verifier see.
// Evaluations never allocate: outputs are caller-allocated Eigen objects of the right size.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "etsdre/models/parameter_set.h"

namespace etsdre {

/// Lower and upper bound of one input channel (+-infinity when unbounded).
struct InputBound {
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
  bool bounded() const { return std::isfinite(lower) || std::isfinite(upper); }
};

using VecRef = Eigen::Ref<const Eigen::VectorXd>;
using VecOut = Eigen::Ref<Eigen::VectorXd>;
using MatOut = Eigen::Ref<Eigen::MatrixXd>;

class Model {
 public:
  virtual ~Model();  // out of line (model.cc): anchors the vtable in libetsdre_models

  /// Registry name ("rov", "pendulum", "vanderpol", or a plugin's name).
  virtual std::string name() const = 0;
  virtual int num_states() const = 0;
  virtual int num_inputs() const = 0;
  virtual int num_disturbances() const = 0;
  virtual std::vector<std::string> state_names() const = 0;
  virtual std::vector<std::string> input_names() const = 0;
  /// Units of the states and inputs in SI notation as plots and reports print them ("m",
  /// "rad/s", "N m"); an empty string is a dimensionless or undeclared quantity. One entry per
  /// state / input; the defaults declare none.
  virtual std::vector<std::string> state_units() const {
    return std::vector<std::string>(num_states());
  }
  virtual std::vector<std::string> input_units() const {
    return std::vector<std::string>(num_inputs());
  }
  /// One bound per input; unbounded inputs have infinite bounds.
  virtual std::vector<InputBound> input_bounds() const = 0;

  /// The parameter set this instance was built with (Tables I-II for the ROV).
  virtual const ParameterSet& parameters() const = 0;
  /// A copy of this model with other parameter values (same names; unknown names are an
  /// error thrown as std::invalid_argument naming the parameter).
  virtual std::unique_ptr<Model> WithParameters(const ParameterSet& p) const = 0;
  /// Parameters that describe an operating condition, not an uncertain physical property
  /// (the ROV's forward speed v, held constant by another loop). Robustness studies such as
  /// the Monte Carlo of Fig. 6 keep them at their nominal values. Empty by default.
  virtual std::vector<std::string> fixed_parameters() const { return {}; }

  /// f(x): the drift (u = 0, w = 0), including the constant b2 w0 part.
  virtual void Drift(const VecRef& x, VecOut f) const = 0;
  /// b1(x), n x m.
  virtual void InputMatrix(const VecRef& x, MatOut b1) const = 0;
  /// b2(x), n x q.
  virtual void DisturbanceMatrix(const VecRef& x, MatOut b2) const = 0;
  /// df/dx at x, n x n (automatic differentiation for functor models).
  virtual void DriftJacobian(const VecRef& x, MatOut J) const = 0;
  /// w0 with f(0) = b2(0) w0 (length q). Zero unless the plant has a constant bias.
  virtual void ConstantDisturbance(VecOut w0) const { w0.setZero(); }

  /// Names of the SDC factorizations, index k in Sdc(). Always at least one; the generic
  /// Gauss-Legendre factorization F(x) = int_0^1 df/dx(s x) ds is always offered as "generic".
  virtual std::vector<std::string> factorization_names() const = 0;
  /// Number of factorizations. Virtual so that implementations can answer without allocating
  /// (AutoDiffModel does); the default counts factorization_names().
  virtual int num_factorizations() const { return static_cast<int>(factorization_names().size()); }
  /// F_k(x), n x n, with F_k(x) x = f(x) - b2(x) w0.
  virtual void Sdc(int k, const VecRef& x, MatOut F) const = 0;

  /// xdot = f(x) + b1(x) u + b2(x) w. Convenience; allocates nothing when the sizes match.
  void Dynamics(const VecRef& x, const VecRef& u, const VecRef& w, VecOut xdot, MatOut b1_work,
                MatOut b2_work) const {
    Drift(x, xdot);
    if (num_inputs() > 0) {
      InputMatrix(x, b1_work);
      xdot.noalias() += b1_work * u;
    }
    if (num_disturbances() > 0 && w.size() > 0) {
      DisturbanceMatrix(x, b2_work);
      xdot.noalias() += b2_work * w;
    }
  }

  /// Index of a factorization by name, or -1.
  int FactorizationIndex(const std::string& name) const {
    const auto names = factorization_names();
    for (size_t i = 0; i < names.size(); ++i)
      if (names[i] == name) return static_cast<int>(i);
    return -1;
  }
};

}  // namespace etsdre
