// etsdre/models/roa_benchmarks.h — autonomous systems of the region-of-attraction benchmark set
// (scenarios/roa/, docs/roa.md).
//
// "power_two_machine": the two-machine power system (LyZNet's benchmark; Vannelli and
//   Vidyasagar 1985) shifted to its stable equilibrium,
//       x1' = x2,   x2' = -0.5 x2 - (sin(x1 + delta) - sin(delta)),   delta = pi/3,
//   written as sin(x1 + delta) - sin(delta) = cos(delta) sin(x1) - 2 sin(delta) sin^2(x1/2), so
//   that the field vanishes exactly at the origin in floating point and in interval arithmetic
//   (delta is the double nearest pi/3). Its region of attraction is bounded by the stable
//   manifold of the saddle at x1 = pi - 2 delta = pi/3.
// "parrilo": x' = -x + y,  y' = 0.1 x - 2 y - x^2 - 0.1 x^3 (Parrilo's thesis, 2000), with
//   equilibria on y = x at x = 0 and x = -5 +- sqrt(6) (-2.551, a saddle, and -7.449).
// "hachicho3": x1' = -x2,  x2' = -x3,  x3' = -0.915 x1 + (1 - 0.915 x1^2) x2 - x3
//   (Hachicho and Tibken 2002; Topcu, Packard and Seiler 2008), three states.
// No inputs, no disturbances. Factorizations "standard" (F(x) x = f(x), below) and generic.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "etsdre/models/parameter_set.h"
#include "etsdre/models/sdc_functions.h"

namespace etsdre {

class PowerTwoMachine {
 public:
  static constexpr int kStates = 2, kInputs = 0, kDisturbances = 0;
  static std::string Name() { return "power_two_machine"; }
  static std::vector<std::string> StateNames() { return {"x1", "x2"}; }
  /// damping 0.5, delta = pi/3.
  static ParameterSet DefaultParameters() { return {{"damping", 0.5}, {"delta", M_PI / 3}}; }
  explicit PowerTwoMachine(const ParameterSet& p)
      : damping_(p.Get("damping")),
        cos_delta_(std::cos(p.Get("delta"))),
        two_sin_delta_(2 * std::sin(p.Get("delta"))) {}

  template <typename T>
  void Drift(const T* x, T* f) const {
    using std::sin;
    const T s = sin(x[0] * 0.5);
    f[0] = x[1];
    f[1] = -damping_ * x[1] - (cos_delta_ * sin(x[0]) - two_sin_delta_ * (s * s));
  }
  static std::vector<std::string> FactorizationNames() { return {"standard"}; }
  /// sin x1 = Sinc(x1) x1, sin^2(x1/2) = (x1/4) Sinc(x1/2)^2 x1.
  template <typename T>
  void Sdc(int k, const T* x, T* F) const {
    const T h = Sinc(x[0] * 0.5);
    F[0] = T(0.0);
    F[1] = -cos_delta_ * Sinc(x[0]) + two_sin_delta_ * (x[0] * 0.25) * (h * h);
    F[2] = T(1.0);
    F[3] = T(-damping_);
  }

 private:
  double damping_, cos_delta_, two_sin_delta_;
};

class Parrilo {
 public:
  static constexpr int kStates = 2, kInputs = 0, kDisturbances = 0;
  static std::string Name() { return "parrilo"; }
  static std::vector<std::string> StateNames() { return {"x", "y"}; }
  static ParameterSet DefaultParameters() { return {}; }
  explicit Parrilo(const ParameterSet&) {}

  template <typename T>
  void Drift(const T* x, T* f) const {
    f[0] = -x[0] + x[1];
    f[1] = 0.1 * x[0] - 2.0 * x[1] - x[0] * x[0] - 0.1 * (x[0] * x[0] * x[0]);
  }
  static std::vector<std::string> FactorizationNames() { return {"standard"}; }
  /// F = [-1, 1; 0.1 - x - 0.1 x^2, -2].
  template <typename T>
  void Sdc(int k, const T* x, T* F) const {
    F[0] = T(-1.0);
    F[1] = T(0.1) - x[0] - 0.1 * (x[0] * x[0]);
    F[2] = T(1.0);
    F[3] = T(-2.0);
  }
};

class Hachicho3 {
 public:
  static constexpr int kStates = 3, kInputs = 0, kDisturbances = 0;
  static std::string Name() { return "hachicho3"; }
  static std::vector<std::string> StateNames() { return {"x1", "x2", "x3"}; }
  static ParameterSet DefaultParameters() { return {}; }
  explicit Hachicho3(const ParameterSet&) {}

  template <typename T>
  void Drift(const T* x, T* f) const {
    f[0] = -x[1];
    f[1] = -x[2];
    f[2] = -0.915 * x[0] + (T(1.0) - 0.915 * (x[0] * x[0])) * x[1] - x[2];
  }
  static std::vector<std::string> FactorizationNames() { return {"standard"}; }
  /// F = [0, -1, 0; 0, 0, -1; -0.915, 1 - 0.915 x1^2, -1] (column-major).
  template <typename T>
  void Sdc(int k, const T* x, T* F) const {
    for (int i = 0; i < 9; ++i) F[i] = T(0.0);
    F[3] = T(-1.0);
    F[7] = T(-1.0);
    F[2] = T(-0.915);
    F[5] = T(1.0) - 0.915 * (x[0] * x[0]);
    F[8] = T(-1.0);
  }
};

}  // namespace etsdre
