// A user-defined model compiled into a plugin: a mass-spring-damper with a hardening (cubic)
// spring and a force input,
//
//     m xddot = -k x - k3 x^3 - c xdot + u + w,   |u| <= u_max,
//
// state [x, xdot] (m, m/s), input u = force (N), disturbance w = force (N).
// Load it with etsdre::LoadModelPlugin("build/libmass_spring_damper.so") or from a scenario:
//     model: {plugin: path/to/libmass_spring_damper.so, parameters: {k3: 4.0}}
#include <string>
#include <vector>

#include "etsdre/models/plugin.h"

struct MassSpringDamper {
  static constexpr int kStates = 2, kInputs = 1, kDisturbances = 1;

  static std::string Name() { return "mass_spring_damper"; }
  static std::vector<std::string> StateNames() { return {"x", "xdot"}; }
  static std::vector<std::string> InputNames() { return {"force"}; }
  // Optional: the units the plots and reports print ("" = none).
  static std::vector<std::string> StateUnits() { return {"m", "m/s"}; }
  static std::vector<std::string> InputUnits() { return {"N"}; }
  static etsdre::ParameterSet DefaultParameters() {
    return {{"m", 1.0}, {"k", 2.0}, {"k3", 0.5}, {"c", 0.4}, {"u_max", 5.0}};
  }

  explicit MassSpringDamper(const etsdre::ParameterSet& p)
      : m_(p.Get("m")), k_(p.Get("k")), k3_(p.Get("k3")), c_(p.Get("c")), u_max_(p.Get("u_max")) {}

  std::vector<etsdre::InputBound> InputBounds() const { return {{-u_max_, u_max_}}; }

  template <typename T>
  void Drift(const T* x, T* f) const {
    f[0] = x[1];
    f[1] = (-k_ * x[0] - k3_ * x[0] * x[0] * x[0] - c_ * x[1]) / m_;
  }
  template <typename T>
  void InputMatrix(const T* x, T* b1) const {
    b1[0] = T(0.0);
    b1[1] = T(1.0 / m_);
  }
  template <typename T>
  void DisturbanceMatrix(const T* x, T* b2) const {
    b2[0] = T(0.0);
    b2[1] = T(1.0 / m_);
  }

  // The spring's stiffness at the current stretch: F = [0, 1; -(k + k3 x^2)/m, -c/m].
  static std::vector<std::string> FactorizationNames() { return {"stiffness"}; }
  template <typename T>
  void Sdc(int k, const T* x, T* F) const {
    F[0] = T(0.0);
    F[1] = -(k_ + k3_ * x[0] * x[0]) / m_;
    F[2] = T(1.0);
    F[3] = T(-c_ / m_);
  }

 private:
  double m_, k_, k3_, c_, u_max_;
};

ETSDRE_MODEL_PLUGIN(MassSpringDamper)
