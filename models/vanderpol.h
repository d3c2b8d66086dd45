// etsdre/models/vanderpol.h — the controlled Van der Pol oscillator and its time reversal.
//
// "vanderpol":          x1' = x2,   x2' = mu (1 - x1^2) x2 - x1 + u + w   (u unbounded)
//   factorizations "standard": F = [0, 1; -1, mu (1 - x1^2)]
//                  "split":    F = [0, 1; -1 - mu x1 x2, mu]
// Both are written in dimensionless time and states: their units are "1" (SI's unit of a
// dimensionless quantity), as plots print them.
// "vanderpol_reversed": x1' = -x2,  x2' = x1 - mu (1 - x1^2) x2   (autonomous: no inputs, no
//   disturbances; mu = 1 is the classic region-of-attraction benchmark, whose origin is stable
//   and whose region of attraction is bounded by the reversed limit cycle)
//   factorizations "standard": F = [0, -1; 1, -mu (1 - x1^2)]
//                  "split":    F = [0, -1; 1 + mu x1 x2, -mu]
#pragma once

#include <string>
#include <vector>

#include "etsdre/models/parameter_set.h"

namespace etsdre {

class VanDerPol {
 public:
  static constexpr int kStates = 2, kInputs = 1, kDisturbances = 1;

  static std::string Name() { return "vanderpol"; }
  static std::vector<std::string> StateNames() { return {"x1", "x2"}; }
  static std::vector<std::string> StateUnits() { return {"1", "1"}; }
  static std::vector<std::string> InputNames() { return {"u"}; }
  static std::vector<std::string> InputUnits() { return {"1"}; }
  static ParameterSet DefaultParameters() { return {{"mu", 1.0}}; }
  static std::vector<std::string> FactorizationNames() { return {"standard", "split"}; }

  explicit VanDerPol(const ParameterSet& p) : mu_(p.Get("mu")) {}

  template <typename T>
  void Drift(const T* x, T* f) const {
    f[0] = x[1];
    f[1] = mu_ * (T(1.0) - x[0] * x[0]) * x[1] - x[0];
  }
  template <typename T>
  void InputMatrix(const T* x, T* b1) const {
    b1[0] = T(0.0);
    b1[1] = T(1.0);
  }
  template <typename T>
  void DisturbanceMatrix(const T* x, T* b2) const {
    b2[0] = T(0.0);
    b2[1] = T(1.0);
  }
  template <typename T>
  void Sdc(int k, const T* x, T* F) const {
    F[0] = T(0.0);
    F[2] = T(1.0);
    if (k == 0) {
      F[1] = T(-1.0);
      F[3] = mu_ * (T(1.0) - x[0] * x[0]);
    } else {
      F[1] = T(-1.0) - mu_ * x[0] * x[1];
      F[3] = T(mu_);
    }
  }

 private:
  double mu_;
};

class VanDerPolReversed {
 public:
  static constexpr int kStates = 2, kInputs = 0, kDisturbances = 0;

  static std::string Name() { return "vanderpol_reversed"; }
  static std::vector<std::string> StateNames() { return {"x1", "x2"}; }
  static std::vector<std::string> StateUnits() { return {"1", "1"}; }
  static ParameterSet DefaultParameters() { return {{"mu", 1.0}}; }
  static std::vector<std::string> FactorizationNames() { return {"standard", "split"}; }

  explicit VanDerPolReversed(const ParameterSet& p) : mu_(p.Get("mu")) {}

  template <typename T>
  void Drift(const T* x, T* f) const {
    f[0] = -x[1];
    f[1] = x[0] - mu_ * (T(1.0) - x[0] * x[0]) * x[1];
  }
  template <typename T>
  void Sdc(int k, const T* x, T* F) const {
    F[0] = T(0.0);
    F[2] = T(-1.0);
    if (k == 0) {
      F[1] = T(1.0);
      F[3] = -mu_ * (T(1.0) - x[0] * x[0]);
    } else {
      F[1] = T(1.0) + mu_ * x[0] * x[1];
      F[3] = T(-mu_);
    }
  }

 private:
  double mu_;
};

}  // namespace etsdre
