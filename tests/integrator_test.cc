// Dormand-Prince 5(4): accuracy on closed-form problems, exact end points, failure status.
#include "etsdre/synthesis/simulation/integrator.h"

#include <gtest/gtest.h>

#include <cmath>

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
TEST(integrator, QuadratureAndEndpoint) {
  DormandPrince dp(1, {.rtol = 1e-12, .atol = 1e-14});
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
TEST(integrator, ReportsFailureOnBlowUp) {
  DormandPrince dp(1, {.rtol = 1e-8, .atol = 1e-10, .max_steps = 20000});
  Eigen::VectorXd y = Eigen::VectorXd::Ones(1);
  auto f = [](double, const Eigen::VectorXd& s, Eigen::VectorXd& ds) { ds(0) = s(0) * s(0); };
  EXPECT_FALSE(dp.Integrate(f, 0.0, 2.0, y));
  EXPECT_LT(dp.failure_time(), 1.0 + 1e-6);
  EXPECT_GT(dp.failure_time(), 0.99);
}

}  // namespace
}  // namespace etsdre
