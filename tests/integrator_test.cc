// Dormand-Prince 5(4) and 8(5,3): accuracy on closed-form problems, exact end points, failure
// status; the 8th-order pair's order (error ratio under step halving) and its fewer evaluations.
#include "etsdre/synthesis/simulation/integrator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "etsdre/synthesis/simulation/dop853.h"

namespace etsdre {
namespace {

// y' = A y with rotation + decay: closed form y(t) = e^{-t/4} R(t) y0.
TEST(integrator, MatchesClosedFormToTolerance) {
  for (double rtol : {1e-6, 1e-9, 1e-11}) {
    DormandPrince dp(2, {.rtol = rtol, .atol = rtol * 1e-2});
    Eigen::VectorXd y(2);
    y << 1.0, 0.0;
    auto f = [](double, const Eigen::VectorXd& s, Eigen::VectorXd& ds) {
      ds(0) = -0.25 * s(0) + 3.0 * s(1);
      ds(1) = -3.0 * s(0) - 0.25 * s(1);
    };
    double t = 0;
    for (int k = 0; k < 50; ++k) {  // 50 calls of 0.2 s, like 50 samples
      ASSERT_TRUE(dp.Integrate(f, t, t + 0.2, y));
      t += 0.2;
    }
    const double ex0 = std::exp(-0.25 * t) * std::cos(3.0 * t);
    const double ex1 = -std::exp(-0.25 * t) * std::sin(3.0 * t);
    const double err = std::hypot(y(0) - ex0, y(1) - ex1);
    EXPECT_LT(err, 50 * rtol) << "rtol " << rtol;
  }
}

// The integrator lands exactly on t1 and integrates quadratures: int_0^1 cos = sin 1.
template <class Integrator>
void CheckQuadratureAndEndpoint() {
  Integrator dp(1, {.rtol = 1e-12, .atol = 1e-14});
  Eigen::VectorXd y = Eigen::VectorXd::Zero(1);
  double seen_t = -1;
  auto f = [&](double t, const Eigen::VectorXd&, Eigen::VectorXd& ds) {
    seen_t = std::max(seen_t, t);
    ds(0) = std::cos(t);
  };
  ASSERT_TRUE(dp.Integrate(f, 0.0, 1.0, y));
  EXPECT_NEAR(y(0), std::sin(1.0), 1e-12);
  EXPECT_EQ(seen_t, 1.0);
}

// Finite-time blow-up y' = y^2, y(0) = 1 (y = 1/(1 - t)): past t = 1 it must fail, not
// return garbage.
template <class Integrator>
void CheckFailureOnBlowUp() {
  Integrator dp(1, {.rtol = 1e-8, .atol = 1e-10, .max_steps = 20000});
  Eigen::VectorXd y = Eigen::VectorXd::Ones(1);
  auto f = [](double, const Eigen::VectorXd& s, Eigen::VectorXd& ds) { ds(0) = s(0) * s(0); };
  EXPECT_FALSE(dp.Integrate(f, 0.0, 2.0, y));
  EXPECT_LT(dp.failure_time(), 1.0 + 1e-6);
  EXPECT_GT(dp.failure_time(), 0.99);
}

TEST(integrator, QuadratureAndEndpoint) {
  CheckQuadratureAndEndpoint<DormandPrince>();
  CheckQuadratureAndEndpoint<DormandPrince853>();
}

TEST(integrator, ReportsFailureOnBlowUp) {
  CheckFailureOnBlowUp<DormandPrince>();
  CheckFailureOnBlowUp<DormandPrince853>();
}

// y' = A y with rotation + decay, as above: both pairs to the tolerance, the 8th-order one with
// fewer evaluations at tight tolerances.
TEST(integrator, Dop853MatchesClosedFormWithFewerEvaluations) {
  auto f = [](double, const Eigen::VectorXd& s, Eigen::VectorXd& ds) {
    ds(0) = -0.25 * s(0) + 3.0 * s(1);
    ds(1) = -3.0 * s(0) - 0.25 * s(1);
  };
  for (double rtol : {1e-6, 1e-9, 1e-11}) {
    DormandPrince853 dp8(2, {.rtol = rtol, .atol = rtol * 1e-2});
    DormandPrince dp5(2, {.rtol = rtol, .atol = rtol * 1e-2});
    Eigen::VectorXd y8(2), y5(2);
    y8 << 1.0, 0.0;
    y5 = y8;
    double t = 0;
    for (int k = 0; k < 50; ++k) {
      ASSERT_TRUE(dp8.Integrate(f, t, t + 0.2, y8));
      ASSERT_TRUE(dp5.Integrate(f, t, t + 0.2, y5));
      t += 0.2;
    }
    const double ex0 = std::exp(-0.25 * t) * std::cos(3.0 * t);
    const double ex1 = -std::exp(-0.25 * t) * std::sin(3.0 * t);
    EXPECT_LT(std::hypot(y8(0) - ex0, y8(1) - ex1), 50 * rtol) << "rtol " << rtol;
    if (rtol <= 1e-9) {
      EXPECT_LT(dp8.evaluations(), dp5.evaluations()) << "rtol " << rtol;
    }
  }
}

// The compile-time-length loops (4, 5 and 6 states) and the run-time one (2, 3, 7): damped
// oscillators in the pairs (y_2k, y_2k+1) with rates omega_k = 1 + k, and for an odd length a
// last state y' = -y, against the closed form over 10 s in 50 calls.
TEST(integrator, Dop853MatchesClosedFormAtEveryStateLength) {
  for (int n : {2, 3, 4, 5, 6, 7}) {
    auto f = [n](double, const Eigen::VectorXd& s, Eigen::VectorXd& ds) {
      for (int k = 0; 2 * k + 1 < n; ++k) {
        const double w = 1.0 + k;
        ds(2 * k) = -0.25 * s(2 * k) + w * s(2 * k + 1);
        ds(2 * k + 1) = -w * s(2 * k) - 0.25 * s(2 * k + 1);
      }
      if (n % 2 == 1) ds(n - 1) = -s(n - 1);
    };
    const double rtol = 1e-10;
    DormandPrince853 dp(n, {.rtol = rtol, .atol = rtol * 1e-2});
    Eigen::VectorXd y = Eigen::VectorXd::Zero(n);
    for (int k = 0; 2 * k + 1 < n; ++k) y(2 * k) = 1.0;
    if (n % 2 == 1) y(n - 1) = 1.0;
    double t = 0;
    for (int c = 0; c < 50; ++c) {
      ASSERT_TRUE(dp.Integrate(f, t, t + 0.2, y)) << "n " << n;
      t += 0.2;
    }
    double err = 0;
    for (int k = 0; 2 * k + 1 < n; ++k) {
      const double w = 1.0 + k, d = std::exp(-0.25 * t);
      err = std::max(
          err, std::hypot(y(2 * k) - d * std::cos(w * t), y(2 * k + 1) + d * std::sin(w * t)));
    }
    if (n % 2 == 1) err = std::max(err, std::abs(y(n - 1) - std::exp(-t)));
    EXPECT_LT(err, 50 * rtol) << "n " << n;
  }
}

// Order 8: one step of h and of h/2 on y' = y (the step forced by max_step and a span of h):
// the error ratio is 2^9 for the local error O(h^9), to within a factor 2^(1/2).
TEST(integrator, Dop853HasOrderEight) {
  auto f = [](double, const Eigen::VectorXd& s, Eigen::VectorXd& ds) { ds = s; };
  double err[2];
  for (int i = 0; i < 2; ++i) {
    const double h = 0.5 / (1 << i);
    DormandPrince853 dp(1, {.rtol = 1, .atol = 1, .max_step = h});  // one unrejected step
    Eigen::VectorXd y = Eigen::VectorXd::Ones(1);
    ASSERT_TRUE(dp.Integrate(f, 0.0, h, y));
    EXPECT_EQ(dp.accepted_steps(), 1);
    // f(t0), the starting-step probe and k_2 .. k_12: no FSAL evaluation after the last step.
    EXPECT_EQ(dp.evaluations(), 13);
    err[i] = std::abs(y(0) - std::exp(h));
  }
  EXPECT_GT(err[0] / err[1], 512.0 / std::sqrt(2.0));
  EXPECT_LT(err[0] / err[1], 512.0 * std::sqrt(2.0));
}

}  // namespace
}  // namespace etsdre
