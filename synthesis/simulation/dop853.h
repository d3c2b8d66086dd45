// etsdre/synthesis/simulation/dop853.h — the explicit Runge-Kutta method of order 8 of Dormand
// and Prince with its embedded 5th- and 3rd-order error estimates (DOP853: Hairer, Norsett,
// Wanner, "Solving ODEs I", 2nd ed., Sec. II.10; the coefficients of Hairer's dop853.f, as SciPy's
// solve_ivp(method="DOP853") carries them), with adaptive step size.
//
// For tight tolerances on smooth right-hand sides: at rtol = 1e-10 it takes about a quarter of the
// steps of the 5th-order pair of integrator.h for 12 instead of 6 evaluations a step (the
// disturbance estimator's prediction, disturbance_estimator.h). Same options and calling
// convention as DormandPrince, without dense output: each call integrates from t0 exactly to t1
// (the last step is shortened), the step size is carried over between calls, and all work vectors
// are preallocated at construction (a call allocates nothing).
//
// Step: k_1 = f(t, y), k_s = f(t + c_s h, y + h sum_{j<s} a_sj k_j) for s = 2..12,
// y_new = y + h sum_j b_j k_j, and f(t + h, y_new) is the next step's k_1 (12 evaluations a step,
// 11 for a call's last step, plus one at the start of each call). Error
// norm (Hairer's): with sc_i = atol + rtol max(|y_i|, |y_new_i|), e5 = sum_j E5_j k_j and
// e3 = sum_j E3_j k_j,
//     s5 = sum_i (e5_i / sc_i)^2,  s3 = sum_i (e3_i / sc_i)^2,  err = |h| s5 / sqrt(N (s5 + 0.01
//     s3)),
// accepted when err <= 1. New step 0.9 err^(-1/8) h, within [h/3, 6 h] (no growth after a
// rejection).
//
//   DormandPrince853 dp(n, {.rtol = 1e-10, .atol = 1e-12});
//   bool ok = dp.Integrate([&](double t, const Eigen::VectorXd& y, Eigen::VectorXd& dy) {...},
//                          t0, t1, y);
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>

#include "etsdre/synthesis/simulation/integrator.h"

namespace etsdre {

class DormandPrince853 : public RungeKuttaState {
 public:
  explicit DormandPrince853(int n, const DormandPrinceOptions& options = {})
      : RungeKuttaState(options), y_(n), ynew_(n) {
    for (Eigen::VectorXd& k : k_) k.setZero(n);
  }

  /// Integrates y' = rhs(t, y, dy) from t0 to t1, in place. Returns false if the step size
  /// underflowed, the step cap was hit or a non-finite value appeared (y is then the last
  /// accepted state and failure_time() the time reached).
  template <class Rhs>
  bool Integrate(Rhs&& rhs, double t0, double t1, Eigen::VectorXd& y) {
    // The loops over the state with a compile-time length for the small systems (the ROV's 4 and
    // 5 states): the same operations in the same order, unrolled.
    switch (y.size()) {
      case 4:
        return IntegrateN<4>(rhs, t0, t1, y);
      case 5:
        return IntegrateN<5>(rhs, t0, t1, y);
      case 6:
        return IntegrateN<6>(rhs, t0, t1, y);
      default:
        return IntegrateN<Eigen::Dynamic>(rhs, t0, t1, y);
    }
  }

  /// Forget the carried-over step size (after a discontinuity in the right-hand side).
  void Reset() { h_ = 0; }

 private:
  /// Integrate with the state's length N (Eigen::Dynamic: y.size()).
  template <int N, class Rhs>
  bool IntegrateN(Rhs&& rhs, double t0, double t1, Eigen::VectorXd& y) {
    const double span = t1 - t0;
    if (!(span > 0)) return span == 0;
    const Eigen::Index n = N == Eigen::Dynamic ? y.size() : N;
    double t = t0;
    rhs(t, y, k_[0]);
    ++evaluations_;
    double h = h_;
    if (!(h > 0)) h = InitialStep(rhs, t, y, span);
    if (options_.max_step > 0) h = std::min(h, options_.max_step);
    int steps = 0;
    bool rejected_last = false;
    while (t < t1) {
      if (++steps > options_.max_steps) return Fail(t);
      double hs;
      const bool last = ClipStep(t, t1, h, &hs);
      for (int s = 1; s < 12; ++s) {
        Combine<N>(y, hs, kA[s], s, y_);
        rhs(t + kC[s] * hs, y_, k_[s]);
      }
      Combine<N>(y, hs, kA[12], 12, ynew_);
      evaluations_ += 11;
      double s5 = 0, s3 = 0;
      for (Eigen::Index i = 0; i < n; ++i) {
        double e5 = 0, e3 = 0;
        for (int j = 0; j < 12; ++j) {
          e5 += kE5[j] * k_[j](i);
          e3 += kE3[j] * k_[j](i);
        }
        const double sc =
            options_.atol + options_.rtol * std::max(std::abs(y(i)), std::abs(ynew_(i)));
        s5 += (e5 / sc) * (e5 / sc);
        s3 += (e3 / sc) * (e3 / sc);
      }
      const double denom = s5 + 0.01 * s3;
      const double err =
          denom > 0 ? std::abs(hs) * s5 / std::sqrt(static_cast<double>(n) * denom) : 0.0;
      if (!std::isfinite(err) || !ynew_.allFinite()) {
        h = 0.1 * hs;
        ++rejected_;
        rejected_last = true;
        if (h < options_.min_step * (std::abs(t) + 1)) return Fail(t);
        continue;
      }
      // 0.9 err^(-1/8) = 0.9 / sqrt(sqrt(sqrt(err))).
      const double grow = err > 0 ? 0.9 / std::sqrt(std::sqrt(std::sqrt(err))) : 6.0;
      if (err <= 1.0) {
        t = last ? t1 : t + hs;
        y = ynew_;
        ++accepted_;
        if (!last) {
          rhs(t, y, k_[0]);  // k_1 of the next step
          ++evaluations_;
        }
        const double fac = std::clamp(grow, 1.0 / 3.0, rejected_last ? 1.0 : 6.0);
        rejected_last = false;
        if (!last || hs >= h) h = hs * fac;
        if (options_.max_step > 0) h = std::min(h, options_.max_step);
      } else {
        ++rejected_;
        rejected_last = true;
        h = hs * std::max(1.0 / 3.0, grow);
        if (h < options_.min_step * (std::abs(t) + 1)) return Fail(t);
      }
    }
    h_ = h;
    return true;
  }

  static constexpr double kC[12] = {0.0,
                                    0.05260015195876773,
                                    0.0789002279381516,
                                    0.1183503419072274,
                                    0.2816496580927726,
                                    0.3333333333333333,
                                    0.25,
                                    0.3076923076923077,
                                    0.6512820512820513,
                                    0.6,
                                    0.8571428571428571,
                                    1.0};
  // kA[k][j], j < k: stage k+1 = y + h sum_j kA[k][j] k_{j+1}; row 12 is the solution weights.
  static constexpr double kA[13][12] = {
      {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0},
      {0.05260015195876773, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0},
      {0.0197250569845379, 0.0591751709536137, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0},
      {0.02958758547680685, 0.0, 0.08876275643042054, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0},
      {0.2413651341592667, 0.0, -0.8845494793282861, 0.924834003261792, 0.0, 0.0, 0.0, 0.0, 0.0,
       0.0, 0.0, 0.0},
      {0.037037037037037035, 0.0, 0.0, 0.17082860872947386, 0.12546768756682242, 0.0, 0.0, 0.0, 0.0,
       0.0, 0.0, 0.0},
      {0.037109375, 0.0, 0.0, 0.17025221101954405, 0.06021653898045596, -0.017578125, 0.0, 0.0, 0.0,
       0.0, 0.0, 0.0},
      {0.03709200011850479, 0.0, 0.0, 0.17038392571223998, 0.10726203044637328,
       -0.015319437748624402, 0.008273789163814023, 0.0, 0.0, 0.0, 0.0, 0.0},
      {0.6241109587160757, 0.0, 0.0, -3.3608926294469414, -0.868219346841726, 27.59209969944671,
       20.154067550477894, -43.48988418106996, 0.0, 0.0, 0.0, 0.0},
      {0.47766253643826434, 0.0, 0.0, -2.4881146199716677, -0.590290826836843, 21.230051448181193,
       15.279233632882423, -33.28821096898486, -0.020331201708508627, 0.0, 0.0, 0.0},
      {-0.9371424300859873, 0.0, 0.0, 5.186372428844064, 1.0914373489967295, -8.149787010746927,
       -18.52006565999696, 22.739487099350505, 2.4936055526796523, -3.0467644718982196, 0.0, 0.0},
      {2.273310147516538, 0.0, 0.0, -10.53449546673725, -2.0008720582248625, -17.9589318631188,
       27.94888452941996, -2.8589982771350235, -8.87285693353063, 12.360567175794303,
       0.6433927460157636, 0.0},
      {0.054293734116568765, 0.0, 0.0, 0.0, 0.0, 4.450312892752409, 1.8915178993145003,
       -5.801203960010585, 0.3111643669578199, -0.1521609496625161, 0.20136540080403034,
       0.04471061572777259},
  };
  static constexpr double kE3[12] = {-0.18980075407240762,
                                     0.0,
                                     0.0,
                                     0.0,
                                     0.0,
                                     4.450312892752409,
                                     1.8915178993145003,
                                     -5.801203960010585,
                                     -0.4226823213237919,
                                     -0.1521609496625161,
                                     0.20136540080403034,
                                     0.02265179219836082};
  static constexpr double kE5[12] = {0.01312004499419488,
                                     0.0,
                                     0.0,
                                     0.0,
                                     0.0,
                                     -1.2251564463762044,
                                     -0.4957589496572502,
                                     1.6643771824549864,
                                     -0.35032884874997366,
                                     0.3341791187130175,
                                     0.08192320648511571,
                                     -0.022355307863886294};

  /// out = y + h sum_{j < s} a[j] k_j (the zero coefficients, about half, skipped).
  template <int N>
  void Combine(const Eigen::VectorXd& y, double h, const double* a, int s,
               Eigen::VectorXd& out) const {
    const Eigen::Index n = N == Eigen::Dynamic ? y.size() : N;
    double* o = out.data();
    const double* yy = y.data();
    for (Eigen::Index i = 0; i < n; ++i) o[i] = yy[i];
    for (int j = 0; j < s; ++j) {
      if (a[j] == 0) continue;
      const double c = h * a[j];
      const double* k = k_[j].data();
      for (Eigen::Index i = 0; i < n; ++i) o[i] += c * k[i];
    }
  }

  template <class Rhs>
  double InitialStep(Rhs&& rhs, double t, const Eigen::VectorXd& y, double span) {
    return StartingStep(rhs, t, y, k_[0], span, options_, 8, y_, k_[1], &evaluations_);
  }

  std::array<Eigen::VectorXd, 12> k_;
  Eigen::VectorXd y_, ynew_;
};

}  // namespace etsdre
