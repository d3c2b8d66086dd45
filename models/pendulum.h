// etsdre/models/pendulum.h — a torque-limited inverted pendulum, upright at the origin.
//
//     theta'' = (g/l) sin(theta) - b omega / (m l^2) + (u + w) / (m l^2),   |u| <= u_max,
//
// state [theta, omega] (rad, rad/s), input u = torque (N m), disturbance w = torque (N m).
// With the default u_max = 3 N m < m g l the pendulum cannot be held beyond ~18 deg, which makes
// it a small test bed for saturation and regions of attraction.
// Factorization "sinc": F = [0, 1; (g/l) sin(theta)/theta, -b/(m l^2)].
#pragma once

#include <string>
#include <vector>

#include "etsdre/models/model.h"
#include "etsdre/models/parameter_set.h"
#include "etsdre/models/sdc_functions.h"

namespace etsdre {

class Pendulum {
 public:
  static constexpr int kStates = 2, kInputs = 1, kDisturbances = 1;

  static std::string Name() { return "pendulum"; }
  static std::vector<std::string> StateNames() { return {"theta", "omega"}; }
  static std::vector<std::string> InputNames() { return {"torque"}; }
  static std::vector<std::string> StateUnits() { return {"rad", "rad/s"}; }
  static std::vector<std::string> InputUnits() { return {"N m"}; }
  /// m = 1 kg, l = 1 m, g = 9.81 m/s^2, b = 0.1 N m s/rad, u_max = 3 N m.
  static ParameterSet DefaultParameters();
  static std::vector<std::string> FactorizationNames() { return {"sinc"}; }

  /// @throws std::invalid_argument unless m > 0, l > 0, u_max > 0, b >= 0.
  explicit Pendulum(const ParameterSet& p);

  std::vector<InputBound> InputBounds() const { return {{-u_max_, u_max_}}; }

  template <typename T>
  void Drift(const T* x, T* f) const {
    using std::sin;
    f[0] = x[1];
    f[1] = g_over_l_ * sin(x[0]) - damping_ * x[1];
  }
  template <typename T>
  void InputMatrix(const T* x, T* b1) const {
    b1[0] = T(0.0);
    b1[1] = T(inv_inertia_);
  }
  template <typename T>
  void DisturbanceMatrix(const T* x, T* b2) const {
    b2[0] = T(0.0);
    b2[1] = T(inv_inertia_);
  }
  template <typename T>
  void Sdc(int k, const T* x, T* F) const {
    F[0] = T(0.0);
    F[1] = g_over_l_ * Sinc(x[0]);
    F[2] = T(1.0);
    F[3] = T(-damping_);
  }

 private:
  double g_over_l_, damping_, inv_inertia_, u_max_;
};

}  // namespace etsdre
