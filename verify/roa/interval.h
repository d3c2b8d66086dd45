// etsdre/verify/roa/interval.h — rigorous interval arithmetic (Boost.Interval with an outward
// rounding policy) and interval forward-mode differentiation, for the region-of-attraction
// certificate (verify/roa/certificate.h).
//
// Interval = boost::numeric::interval<double> with the rounding policy OutwardRounding below.
// Boost's own rounded_arith_std switches the FPU rounding mode (fesetround) around each operation;
// GCC and Clang compile floating-point code assuming round-to-nearest (they may fold, reorder
// or hoist operations across a rounding-mode change unless -frounding-math, which GCC does not
// fully honour), so this policy stays in round-to-nearest and rounds outward exactly instead:
//   * + - * / sqrt: the rounding error of the nearest result is computed exactly by an
//     error-free transformation (TwoSum for + and -, fma residuals for *, / and sqrt); when the
//     exact result lies below (above) the rounded one, the lower (upper) bound steps one ulp
//     outward (std::nextafter). Exact results stay exact (0 + 0 = 0, 2 * 0.5 = 1), so a field
//     that vanishes at the origin evaluates to exactly [0, 0] there. Results with magnitude below
//     kTinyMagnitude (where an fma residual can underflow) step one ulp outward on both sides.
//   * exp, cos (and sin, which Boost evaluates as cos(x - pi/2) with a rigorous enclosure of
//     pi/2): the libm value in round-to-nearest widened by kTranscendentalUlps = 4 ulps on each
//     side (glibc documents at most 1 ulp of error for exp, sin and cos on x86-64), clipped to
//     the function's range ([-1, 1], [0, inf)); exp(0) = 1 and sin(0) = 0 are exact. Boost's
//     interval cos/sin split the argument into monotone pieces after a reduction modulo 2 pi
//     done in this interval arithmetic with Boost's outward-rounded enclosures of pi.
//
// IGrad<N>: an interval and an interval gradient with respect to N variables (forward-mode
// automatic differentiation over boxes). Evaluating a model functor's Drift<T> with T = IGrad<N>
// on a box X gives enclosures of {f(x) : x in X} and of {df/dx(x) : x in X}. |x| has the
// generalized derivative [-1, 1] at 0, a valid slope for mean-value forms (|x| is 1-Lipschitz).
#pragma once

#include <array>
#include <boost/numeric/interval.hpp>
#include <cmath>
#include <limits>

namespace etsdre {

/// Directed rounding in round-to-nearest by error-free transformations (see the file comment).
struct OutwardRounding : boost::numeric::interval_lib::rounded_arith_exact<double> {
  using unprotected_rounding = OutwardRounding;
  static constexpr double kTinyMagnitude = 1e-290;
  static constexpr int kTranscendentalUlps = 4;

  static double Down(double x) {
    return std::nextafter(x, -std::numeric_limits<double>::infinity());
  }
  static double Up(double x) { return std::nextafter(x, std::numeric_limits<double>::infinity()); }
  // r = the rounded result, e = sign of (exact - r) (0: exact).
  static double Lower(double r, double e) {
    if (!std::isfinite(r)) return r;
    if (std::abs(r) < kTinyMagnitude && r != 0) return Down(r);
    return e < 0 ? Down(r) : r;
  }
  static double Upper(double r, double e) {
    if (!std::isfinite(r)) return r;
    if (std::abs(r) < kTinyMagnitude && r != 0) return Up(r);
    return e > 0 ? Up(r) : r;
  }
  static double SumError(double x, double y, double s) {
    const double bb = s - x;
    return (x - (s - bb)) + (y - bb);
  }
  static double ProductError(double x, double y, double p) {
    if (p == 0) return (x == 0 || y == 0) ? 0.0 : std::numeric_limits<double>::quiet_NaN();
    return std::fma(x, y, -p);
  }
  // sign of x/y - q (exact quotient minus rounded).
  static double QuotientError(double x, double y, double q) {
    if (x == 0) return 0.0;
    if (q == 0) return std::numeric_limits<double>::quiet_NaN();
    const double r = std::fma(-q, y, x);
    return y > 0 ? r : -r;
  }
  // NaN error (an underflow): widen both ways.
  static double LowerE(double r, double e) { return e != e ? Down(r) : Lower(r, e); }
  static double UpperE(double r, double e) { return e != e ? Up(r) : Upper(r, e); }

  double add_down(double x, double y) {
    const double s = x + y;
    return LowerE(s, SumError(x, y, s));
  }
  double add_up(double x, double y) {
    const double s = x + y;
    return UpperE(s, SumError(x, y, s));
  }
  double sub_down(double x, double y) { return add_down(x, -y); }
  double sub_up(double x, double y) { return add_up(x, -y); }
  double mul_down(double x, double y) {
    const double p = x * y;
    return LowerE(p, ProductError(x, y, p));
  }
  double mul_up(double x, double y) {
    const double p = x * y;
    return UpperE(p, ProductError(x, y, p));
  }
  double div_down(double x, double y) {
    const double q = x / y;
    return LowerE(q, QuotientError(x, y, q));
  }
  double div_up(double x, double y) {
    const double q = x / y;
    return UpperE(q, QuotientError(x, y, q));
  }
  double sqrt_down(double x) {
    const double s = std::sqrt(x);
    return s == 0 ? 0.0 : LowerE(s, std::fma(-s, s, x));
  }
  double sqrt_up(double x) {
    const double s = std::sqrt(x);
    return s == 0 ? 0.0 : UpperE(s, std::fma(-s, s, x));
  }

  static double Widen(double v, int steps, double direction) {
    for (int i = 0; i < steps; ++i) v = std::nextafter(v, direction);
    return v;
  }
  double exp_down(double x) {
    if (x == 0) return 1.0;
    return std::max(0.0, Widen(std::exp(x), kTranscendentalUlps, -1.0));
  }
  double exp_up(double x) {
    if (x == 0) return 1.0;
    return Widen(std::exp(x), kTranscendentalUlps, std::numeric_limits<double>::infinity());
  }
  double cos_down(double x) {
    return std::max(-1.0, Widen(std::cos(x), kTranscendentalUlps, -2.0));
  }
  double cos_up(double x) { return std::min(1.0, Widen(std::cos(x), kTranscendentalUlps, 2.0)); }
};

using IntervalPolicies =
    boost::numeric::interval_lib::policies<OutwardRounding,
                                           boost::numeric::interval_lib::checking_base<double>>;
using Interval = boost::numeric::interval<double, IntervalPolicies>;

/// Rigorous enclosures of sin, cos, exp over an interval (Boost's, with the widened libm values
/// of OutwardRounding; sin of the point 0 is exactly 0).
inline Interval IntervalSin(const Interval& x) {
  if (x.lower() == 0 && x.upper() == 0) return Interval(0.0);
  return boost::numeric::sin(x);
}
inline Interval IntervalCos(const Interval& x) { return boost::numeric::cos(x); }
inline Interval IntervalExp(const Interval& x) { return boost::numeric::exp(x); }

/// Value and gradient (N variables), all intervals.
template <int N>
struct IGrad {
  Interval a;
  std::array<Interval, N> v;

  IGrad() : a(0.0) { v.fill(Interval(0.0)); }
  IGrad(double c) : a(c) { v.fill(Interval(0.0)); }  // NOLINT: constants T(1.0) in functors
  explicit IGrad(const Interval& c) : a(c) { v.fill(Interval(0.0)); }
  /// The variable number i ranging over x.
  IGrad(const Interval& x, int i) : a(x) {
    v.fill(Interval(0.0));
    v[i] = Interval(1.0);
  }

  friend IGrad operator+(const IGrad& x) { return x; }
  friend IGrad operator-(const IGrad& x) {
    IGrad r;
    r.a = -x.a;
    for (int i = 0; i < N; ++i) r.v[i] = -x.v[i];
    return r;
  }
  friend IGrad operator+(const IGrad& x, const IGrad& y) {
    IGrad r;
    r.a = x.a + y.a;
    for (int i = 0; i < N; ++i) r.v[i] = x.v[i] + y.v[i];
    return r;
  }
  friend IGrad operator-(const IGrad& x, const IGrad& y) {
    IGrad r;
    r.a = x.a - y.a;
    for (int i = 0; i < N; ++i) r.v[i] = x.v[i] - y.v[i];
    return r;
  }
  friend IGrad operator*(const IGrad& x, const IGrad& y) {
    IGrad r;
    r.a = x.a * y.a;
    for (int i = 0; i < N; ++i) r.v[i] = x.v[i] * y.a + x.a * y.v[i];
    return r;
  }
  friend IGrad operator/(const IGrad& x, const IGrad& y) {
    IGrad r;
    r.a = x.a / y.a;
    for (int i = 0; i < N; ++i) r.v[i] = (x.v[i] - r.a * y.v[i]) / y.a;
    return r;
  }
  friend IGrad operator*(double c, const IGrad& x) {
    IGrad r;
    r.a = c * x.a;
    for (int i = 0; i < N; ++i) r.v[i] = c * x.v[i];
    return r;
  }
  friend IGrad operator*(const IGrad& x, double c) { return c * x; }
  friend IGrad operator/(const IGrad& x, double c) {
    IGrad r;
    r.a = x.a / c;
    for (int i = 0; i < N; ++i) r.v[i] = x.v[i] / c;
    return r;
  }
  friend IGrad operator+(const IGrad& x, double c) {
    IGrad r = x;
    r.a = x.a + c;
    return r;
  }
  friend IGrad operator+(double c, const IGrad& x) { return x + c; }
  friend IGrad operator-(const IGrad& x, double c) { return x + (-c); }
  friend IGrad operator-(double c, const IGrad& x) { return (-x) + c; }
  IGrad& operator+=(const IGrad& y) { return *this = *this + y; }
  IGrad& operator-=(const IGrad& y) { return *this = *this - y; }
  IGrad& operator*=(const IGrad& y) { return *this = *this * y; }

  // Chain rule with the derivative enclosure d over the argument's range.
  static IGrad Chain(const IGrad& x, const Interval& value, const Interval& d) {
    IGrad r;
    r.a = value;
    for (int i = 0; i < N; ++i) r.v[i] = d * x.v[i];
    return r;
  }
  friend IGrad sin(const IGrad& x) { return Chain(x, IntervalSin(x.a), IntervalCos(x.a)); }
  friend IGrad cos(const IGrad& x) { return Chain(x, IntervalCos(x.a), -IntervalSin(x.a)); }
  friend IGrad exp(const IGrad& x) {
    const Interval e = IntervalExp(x.a);
    return Chain(x, e, e);
  }
  friend IGrad abs(const IGrad& x) {
    if (x.a.lower() >= 0) return x;
    if (x.a.upper() <= 0) return -x;
    return Chain(x, boost::numeric::abs(x.a), Interval(-1.0, 1.0));
  }
};

}  // namespace etsdre
