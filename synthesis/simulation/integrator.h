// etsdre/synthesis/simulation/integrator.h — Dormand-Prince 5(4) with adaptive step size.
//
// The plant between samples is integrated with the embedded Runge-Kutta pair of Dormand and
// Prince (Hairer, Norsett, Wanner, "Solving ODEs I", Sec. II.4-5, Table 5.2; the method of
// MATLAB's ode45 and of Boost.Odeint's runge_kutta_dopri5), with the standard error norm
//     err = sqrt(mean_i (e_i / (atol + rtol max(|y_i|, |y_new_i|)))^2)
// and a PI step-size controller (Hairer-Wanner II, Sec. IV.2). Each call integrates from t0
// exactly to t1 (the last step is shortened), so sample instants and reference jumps are
// never stepped over; the step size is carried over between calls. Written here rather than
// taken from Boost.Odeint to keep the per-sample path allocation-free with Eigen vectors
// and to report failures as a status. All work vectors are preallocated at construction.
//
//   DormandPrince dp(n, {.rtol = 1e-10, .atol = 1e-12});
//   bool ok = dp.Integrate([&](double t, const Eigen::VectorXd& y, Eigen::VectorXd& dy) {...},
//                          t0, t1, y);
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

namespace etsdre {

struct DormandPrinceOptions {
  /// Relative tolerance per component.
  double rtol = 1e-10;
  /// Absolute tolerance per component.
  double atol = 1e-12;
  /// Smallest step before the integration is declared failed (relative to |t| + 1).
  double min_step = 1e-14;
  /// Largest step (0: no limit besides the interval length).
  double max_step = 0;
  /// Cap on accepted + rejected steps per Integrate call.
  int max_steps = 200000;
};

/// The step from t towards t1 for the proposed h: h, or the rest of the interval when h reaches
/// within 1 % of t1 (then true: the last step).
inline bool ClipStep(double t, double t1, double h, double* hs) {
  *hs = h;
  if (t + h >= t1 || t + 1.01 * h >= t1) {
    *hs = t1 - t;
    return true;
  }
  return false;
}

/// Hairer-Norsett-Wanner's starting step heuristic (Solving ODEs I, Sec. II.4) for a method of
/// the given order: f0 = f(t, y); one evaluation at t + h0 into f1 (y_work holds y + h0 f0).
template <class Rhs>
double StartingStep(Rhs&& rhs, double t, const Eigen::VectorXd& y, const Eigen::VectorXd& f0,
                    double span, const DormandPrinceOptions& options, int order,
                    Eigen::VectorXd& y_work, Eigen::VectorXd& f1, long* evaluations) {
  double d0 = 0, d1 = 0;
  for (Eigen::Index i = 0; i < y.size(); ++i) {
    const double sc = options.atol + options.rtol * std::abs(y(i));
    d0 += (y(i) / sc) * (y(i) / sc);
    d1 += (f0(i) / sc) * (f0(i) / sc);
  }
  d0 = std::sqrt(d0 / y.size());
  d1 = std::sqrt(d1 / y.size());
  double h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
  h0 = std::min(h0, span);
  y_work = y + h0 * f0;
  rhs(t + h0, y_work, f1);
  ++*evaluations;
  double d2 = 0;
  for (Eigen::Index i = 0; i < y.size(); ++i) {
    const double sc = options.atol + options.rtol * std::abs(y(i));
    const double r = (f1(i) - f0(i)) / sc;
    d2 += r * r;
  }
  d2 = std::sqrt(d2 / y.size()) / h0;
  const double m = std::max(d1, d2);
  const double h1 = m <= 1e-15 ? std::max(1e-6, 1e-3 * h0) : std::pow(0.01 / m, 1.0 / order);
  return std::min({100 * h0, h1, span});
}

/// What both Dormand-Prince pairs (this one and dop853.h) keep besides their stages: options,
/// the carried-over step size, the counters and the failure time.
class RungeKuttaState {
 public:
  long accepted_steps() const { return accepted_; }
  long rejected_steps() const { return rejected_; }
  long evaluations() const { return evaluations_; }
  double failure_time() const { return failure_time_; }
  const DormandPrinceOptions& options() const { return options_; }

 protected:
  explicit RungeKuttaState(const DormandPrinceOptions& options) : options_(options) {}
  bool Fail(double t) {
    failure_time_ = t;
    h_ = 0;
    return false;
  }
  DormandPrinceOptions options_;
  double h_ = 0;
  double failure_time_ = 0;
  long accepted_ = 0, rejected_ = 0, evaluations_ = 0;
};

class DormandPrince : public RungeKuttaState {
 public:
  DormandPrince(int n, const DormandPrinceOptions& options = {})
      : RungeKuttaState(options),
        k1_(n),
        k2_(n),
        k3_(n),
        k4_(n),
        k5_(n),
        k6_(n),
        k7_(n),
        y_(n),
        ynew_(n),
        err_(n),
        r2_(n),
        r3_(n),
        r4_(n),
        r5_(n),
        dense_(n) {}

  /// Integrates y' = rhs(t, y, dy) from t0 to t1, in place. Returns false if the step size
  /// underflowed, the step cap was hit or a non-finite value appeared (y is then the last
  /// accepted state and failure_time() the time reached).
  template <class Rhs>
  bool Integrate(Rhs&& rhs, double t0, double t1, Eigen::VectorXd& y) {
    return Integrate(rhs, t0, t1, y, nullptr, 0, [](double, const Eigen::VectorXd&) {});
  }

  /// Same, and for each of the `n_out` sorted times `out[i]` strictly inside (t0, t1) calls
  /// `on_output(t, y(t))` with y(t) from the method's continuous extension of order 4
  /// (Hairer-Norsett-Wanner I, Sec. II.6, the dense output of DOPRI5), in increasing order,
  /// without shortening steps to hit them.
  template <class Rhs, class Out>
  bool Integrate(Rhs&& rhs, double t0, double t1, Eigen::VectorXd& y, const double* out, int n_out,
                 Out&& on_output) {
    // Butcher tableau of Dormand-Prince 5(4).
    constexpr double c2 = 1.0 / 5, c3 = 3.0 / 10, c4 = 4.0 / 5, c5 = 8.0 / 9;
    constexpr double a21 = 1.0 / 5;
    constexpr double a31 = 3.0 / 40, a32 = 9.0 / 40;
    constexpr double a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9;
    constexpr double a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561,
                     a54 = -212.0 / 729;
    constexpr double a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247, a64 = 49.0 / 176,
                     a65 = -5103.0 / 18656;
    constexpr double b1 = 35.0 / 384, b3 = 500.0 / 1113, b4 = 125.0 / 192, b5 = -2187.0 / 6784,
                     b6 = 11.0 / 84;
    // Error coefficients b - bhat.
    constexpr double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920,
                     e5 = -17253.0 / 339200, e6 = 22.0 / 525, e7 = -1.0 / 40;
    const double span = t1 - t0;
    next_out_ = 0;
    while (next_out_ < n_out && out[next_out_] <= t0) ++next_out_;
    if (!(span > 0)) return span == 0;
    double t = t0;
    rhs(t, y, k1_);
    ++evaluations_;
    double h = h_;
    if (!(h > 0)) h = InitialStep(rhs, t, y, span);
    if (options_.max_step > 0) h = std::min(h, options_.max_step);
    int steps = 0;
    while (t < t1) {
      if (++steps > options_.max_steps) return Fail(t);
      double hs;
      const bool last = ClipStep(t, t1, h, &hs);
      y_ = y + hs * a21 * k1_;
      rhs(t + c2 * hs, y_, k2_);
      y_ = y + hs * (a31 * k1_ + a32 * k2_);
      rhs(t + c3 * hs, y_, k3_);
      y_ = y + hs * (a41 * k1_ + a42 * k2_ + a43 * k3_);
      rhs(t + c4 * hs, y_, k4_);
      y_ = y + hs * (a51 * k1_ + a52 * k2_ + a53 * k3_ + a54 * k4_);
      rhs(t + c5 * hs, y_, k5_);
      y_ = y + hs * (a61 * k1_ + a62 * k2_ + a63 * k3_ + a64 * k4_ + a65 * k5_);
      rhs(t + hs, y_, k6_);
      ynew_ = y + hs * (b1 * k1_ + b3 * k3_ + b4 * k4_ + b5 * k5_ + b6 * k6_);
      rhs(t + hs, ynew_, k7_);
      evaluations_ += 6;
      err_ = hs * (e1 * k1_ + e3 * k3_ + e4 * k4_ + e5 * k5_ + e6 * k6_ + e7 * k7_);
      double sum = 0;
      for (Eigen::Index i = 0; i < y.size(); ++i) {
        const double sc =
            options_.atol + options_.rtol * std::max(std::abs(y(i)), std::abs(ynew_(i)));
        const double r = err_(i) / sc;
        sum += r * r;
      }
      const double err = std::sqrt(sum / static_cast<double>(y.size()));
      if (!std::isfinite(err)) {
        // Non-finite trial: shrink hard and retry.
        h = 0.1 * hs;
        ++rejected_;
        if (h < options_.min_step * (std::abs(t) + 1)) return Fail(t);
        continue;
      }
      if (err <= 1.0) {
        if (next_out_ < n_out && out[next_out_] <= t + hs)
          DenseOutput(t, hs, y, out, n_out, on_output);
        t = last ? t1 : t + hs;
        y = ynew_;
        k1_ = k7_;  // FSAL
        ++accepted_;
        // PI controller (beta = 0.04), factor limits [0.2, 10].
        const double e = std::max(err, 1e-10);
        double fac = 0.9 * std::pow(e, -0.17) * std::pow(err_prev_, 0.04);
        fac = std::clamp(fac, 0.2, 10.0);
        err_prev_ = std::max(err, 1e-4);
        if (!last || hs >= h) h = hs * fac;
        if (options_.max_step > 0) h = std::min(h, options_.max_step);
      } else {
        ++rejected_;
        h = hs * std::max(0.2, 0.9 * std::pow(err, -1.0 / 5.0));
        if (h < options_.min_step * (std::abs(t) + 1)) return Fail(t);
      }
    }
    h_ = h;
    return true;
  }

  /// Forget the carried-over step size (after a discontinuity in the right-hand side).
  void Reset() {
    h_ = 0;
    err_prev_ = 1e-4;
  }

 private:
  // Continuous extension on the accepted step [t, t + h] (y: start, ynew_: end, k1..k7 stages).
  template <class Out>
  void DenseOutput(double t, double h, const Eigen::VectorXd& y, const double* out, int n_out,
                   Out&& on_output) {
    constexpr double d1 = -12715105075.0 / 11282082432.0, d3 = 87487479700.0 / 32700410799.0,
                     d4 = -10690763975.0 / 1880347072.0, d5 = 701980252875.0 / 199316789632.0,
                     d6 = -1453857185.0 / 822651844.0, d7 = 69997945.0 / 29380423.0;
    // r2 = ynew - y, r3 = h k1 - r2, r4 = r2 - h k7 - r3, r5 = h (d . k).
    r2_ = ynew_ - y;
    r3_ = h * k1_ - r2_;
    r4_ = r2_ - h * k7_ - r3_;
    r5_ = h * (d1 * k1_ + d3 * k3_ + d4 * k4_ + d5 * k5_ + d6 * k6_ + d7 * k7_);
    while (next_out_ < n_out && out[next_out_] <= t + h) {
      const double th = (out[next_out_] - t) / h, th1 = 1.0 - th;
      dense_ = y + th * (r2_ + th1 * (r3_ + th * (r4_ + th1 * r5_)));
      on_output(out[next_out_], dense_);
      ++next_out_;
    }
  }

  template <class Rhs>
  double InitialStep(Rhs&& rhs, double t, const Eigen::VectorXd& y, double span) {
    return StartingStep(rhs, t, y, k1_, span, options_, 5, y_, k2_, &evaluations_);
  }

  Eigen::VectorXd k1_, k2_, k3_, k4_, k5_, k6_, k7_, y_, ynew_, err_;
  Eigen::VectorXd r2_, r3_, r4_, r5_, dense_;
  int next_out_ = 0;
  double err_prev_ = 1e-4;
};

}  // namespace etsdre
