// etsdre/models/cubic_1d.h — the scalar autonomous system xdot = -x + x^3.
//
// The origin is exponentially stable with region of attraction exactly (-1, 1) (equilibria at
// +-1): the simplest exact reference for region-of-attraction estimates.
// Factorization "standard": F(x) = -1 + x^2.
#pragma once

#include <string>
#include <vector>

#include "etsdre/models/parameter_set.h"

namespace etsdre {

class Cubic1d {
 public:
  static constexpr int kStates = 1, kInputs = 0, kDisturbances = 0;

  static std::string Name() { return "cubic_1d"; }
  static std::vector<std::string> StateNames() { return {"x"}; }
  static ParameterSet DefaultParameters() { return {}; }
  static std::vector<std::string> FactorizationNames() { return {"standard"}; }

  explicit Cubic1d(const ParameterSet&) {}

  template <typename T>
  void Drift(const T* x, T* f) const {
    f[0] = -x[0] + x[0] * x[0] * x[0];
  }
  template <typename T>
  void Sdc(int k, const T* x, T* F) const {
    F[0] = T(-1.0) + x[0] * x[0];
  }
};

}  // namespace etsdre
