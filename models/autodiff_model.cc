#include "etsdre/models/autodiff_model.h"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>

namespace etsdre {

bool AutoDiffModelOptions::IsValid(std::string* error) const {
  const auto fail = [error](const std::string& message) {
    if (error) *error = message;
    return false;
  };
  if (quadrature_nodes < 1 || quadrature_nodes > 64)
    return fail("quadrature_nodes must be in [1, 64], got " + std::to_string(quadrature_nodes));
  if (!(equilibrium_tolerance >= 0.0) || !std::isfinite(equilibrium_tolerance))
    return fail("equilibrium_tolerance must be finite and >= 0");
  return true;
}

namespace internal {

namespace {

/// P_n(t) and P_n'(t) by the three-term recurrence.
std::pair<double, double> Legendre(int n, double t) {
  double p0 = 1.0, p1 = t;
  for (int k = 2; k <= n; ++k) {
    const double p2 = ((2.0 * k - 1.0) * t * p1 - (k - 1.0) * p0) / k;
    p0 = p1;
    p1 = p2;
  }
  return {p1, n * (t * p1 - p0) / (t * t - 1.0)};
}

}  // namespace

void GaussLegendreUnitInterval(int n, std::vector<double>* nodes, std::vector<double>* weights) {
  if (n < 1 || n > 64) throw std::invalid_argument("Gauss-Legendre: n must be in [1, 64]");
  nodes->assign(n, 0.0);
  weights->assign(n, 0.0);
  // Newton's method on P_n from the usual cosine initial guesses; nodes symmetric about 0.
  for (int i = 0; i < (n + 1) / 2; ++i) {
    double t = std::cos(std::numbers::pi * (i + 0.75) / (n + 0.5));
    for (int iter = 0; iter < 100; ++iter) {
      const auto [p, dp] = Legendre(n, t);
      const double step = p / dp;
      t -= step;
      if (std::abs(step) < 1e-15) break;
    }
    const double dp = Legendre(n, t).second;
    const double w = 2.0 / ((1.0 - t * t) * dp * dp);
    // Map [-1, 1] to [0, 1]: s = (1 + t) / 2, weight w / 2.
    (*nodes)[i] = 0.5 * (1.0 - t);
    (*nodes)[n - 1 - i] = 0.5 * (1.0 + t);
    (*weights)[i] = (*weights)[n - 1 - i] = 0.5 * w;
  }
}

ParameterSet MergeParameters(const std::string& model, const ParameterSet& defaults,
                             const ParameterSet& overrides) {
  ParameterSet merged = defaults;
  for (const auto& [name, value] : overrides.values()) {
    if (!defaults.Has(name)) {
      std::string known;
      for (const auto& [n, v] : defaults.values()) known += (known.empty() ? "" : ", ") + n;
      throw std::invalid_argument("model '" + model + "': unknown parameter '" + name +
                                  "' (known: " + (known.empty() ? "none" : known) + ")");
    }
    if (!std::isfinite(value))
      throw std::invalid_argument("model '" + model + "': parameter '" + name +
                                  "' must be a finite number");
    merged.Set(name, value);
  }
  return merged;
}

void ThrowSizeMismatch(const std::string& model, const char* what, long got_rows, long got_cols,
                       long want_rows, long want_cols) {
  throw std::invalid_argument("model '" + model + "': " + what + " is " + std::to_string(got_rows) +
                              " x " + std::to_string(got_cols) + ", expected " +
                              std::to_string(want_rows) + " x " + std::to_string(want_cols));
}

void ThrowBadFactorization(const std::string& model, int k, int count) {
  throw std::out_of_range("model '" + model + "': factorization index " + std::to_string(k) +
                          " out of range [0, " + std::to_string(count) + ")");
}

}  // namespace internal
}  // namespace etsdre
