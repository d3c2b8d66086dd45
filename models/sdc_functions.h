// etsdre/models/sdc_functions.h — the removable singularities of SDC factorizations.
//
// Writing f(x) = F(x) x usually divides by a state: sin(th) = (sin(th)/th) th,
// cos(th) - 1 = ((cos(th) - 1)/th) th. These helpers evaluate the quotients with their limits
// at 0 and without cancellation near 0, for T = double and T = ceres::Jet (automatic
// differentiation). Near 0 they switch to a Taylor series, so the derivatives carried by a Jet
// are accurate too (the closed forms lose digits in their derivatives there).
#pragma once

#include <cmath>

namespace etsdre {

/// The scalar (value) part of a double or of a (possibly nested) ceres::Jet.
inline double ScalarPart(double x) { return x; }
template <typename J>
requires requires(const J& j) { j.a; }
double ScalarPart(const J& x) { return ScalarPart(x.a); }

/// |x| below which Sinc and CosM1OverX use their Taylor series (truncation error < 1e-22).
inline constexpr double kSdcSeriesThreshold = 0.1;

/// sin(x) / x, equal to 1 at x = 0.
template <typename T>
T Sinc(const T& x) {
  using std::sin;
  if (std::abs(ScalarPart(x)) < kSdcSeriesThreshold) {
    const T x2 = x * x;
    // 1 - x^2/3! + x^4/5! - x^6/7! + x^8/9! - x^10/11!
    return T(1.0) +
           x2 * (T(-1.0 / 6) +
                 x2 * (T(1.0 / 120) +
                       x2 * (T(-1.0 / 5040) + x2 * (T(1.0 / 362880) + x2 * T(-1.0 / 39916800)))));
  }
  return sin(x) / x;
}

/// (cos(x) - 1) / x, equal to 0 at x = 0. Evaluated as -sin(x/2) * sinc(x/2), which has no
/// cancellation for small x (cos(x) - 1 = -2 sin^2(x/2)).
template <typename T>
T CosM1OverX(const T& x) {
  using std::sin;
  const T h = x * T(0.5);
  return -sin(h) * Sinc(h);
}

}  // namespace etsdre
