// An autonomous vector field as a user plugin (no inputs, no disturbances), for the
// region-of-attraction command: x1' = -x1 + x1^3, x2' = -x2. With V = x1^2 + x2^2,
// Vdot = -2 x1^2 + 2 x1^4 - 2 x2^2 >= 0 first on x2 = 0, |x1| = 1, so c* = 1 exactly.
#include <string>
#include <vector>

#include "etsdre/models/plugin.h"

struct CubicPlane {
  static constexpr int kStates = 2, kInputs = 0, kDisturbances = 0;
  static std::string Name() { return "cubic_plane"; }
  static std::vector<std::string> StateNames() { return {"x1", "x2"}; }
  static etsdre::ParameterSet DefaultParameters() { return {{"a", 1.0}}; }
  explicit CubicPlane(const etsdre::ParameterSet& p) : a_(p.Get("a")) {}
  template <typename T>
  void Drift(const T* x, T* f) const {
    f[0] = -a_ * x[0] + x[0] * x[0] * x[0];
    f[1] = -x[1];
  }

 private:
  double a_;
};

ETSDRE_MODEL_PLUGIN(CubicPlane)
