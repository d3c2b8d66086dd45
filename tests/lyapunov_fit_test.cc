// The Ceres-fitted V = m^T L^T L m + delta |x|^2: positive definite by construction, satisfies its
// decrease condition on held-out samples, and the sparse normal Cholesky path agrees with QR.
#include "etsdre/verify/roa/lyapunov_fit.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <random>

#include "etsdre/models/registry.h"
#include "etsdre/verify/roa/level_set.h"
#include "etsdre/verify/roa/roa_validation.h"

namespace etsdre {
namespace {

struct VdpFit {
  std::unique_ptr<Model> model = CreateModel("vanderpol_reversed");
  ModelVectorField field{*model};
  std::unique_ptr<PolynomialLyapunov> V0 = LyapunovEquationCandidate(field);
  double c0 = FindLevelSet(field, *V0, {}).c_star;
  FitData Data(std::uint64_t seed, int n = 300) const {
    return SimulateFitData(field, SampleSublevelSet(*V0, 1.5 * c0, n, seed), {});
  }
};

TEST(lyapunov_fit, PositiveDefiniteAndDecreasingOnHeldOutSamples) {
  VdpFit f;
  ASSERT_NEAR(f.c0, 2.3044775, 1e-6);
  const FitData train = f.Data(1), held = f.Data(2);
  ASSERT_GT(train.converged, 250);
  LyapunovFitOptions o;
  const LyapunovFitResult fit = FitLyapunov(f.field, train, *f.V0->quadratic_form(), o);
  ASSERT_TRUE(fit.success) << fit.message;
  ASSERT_TRUE(fit.V);
  EXPECT_LT(fit.final_cost, fit.initial_cost);
  EXPECT_EQ(fit.V->degree(), 4);
  // Positive definite by construction: V >= delta |x|^2, quadratic part positive definite.
  const Eigen::VectorXd eig =
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(fit.V->QuadraticPart()).eigenvalues();
  EXPECT_GE(eig.minCoeff(), o.delta * (1 - 1e-9));
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U(-5, 5);
  for (int i = 0; i < 5000; ++i) {
    const Eigen::Vector2d x(U(rng), U(rng));
    EXPECT_GE(fit.V->Value(x), o.delta * x.squaredNorm() * (1 - 1e-12));
  }
  // Decrease Vdot <= -eps V on held-out trajectory states (not used in the fit).
  const FitCheck c = CheckFit(*fit.V, f.field, held.decrease_states, o.decrease_rate);
  std::printf("held-out: %d states, %d violate Vdot <= -%.2f V, min V/|x|^2 = %.4f\n", c.states,
              c.decrease_violated, o.decrease_rate, c.min_v_over_r2);
  ASSERT_GT(c.states, 1000);
  EXPECT_LE(c.decrease_violated, c.states / 50);  // >= 98 % satisfy the soft-fitted condition
  // Inside the fitted V's own certified level every held-out state has Vdot < 0.
  const LevelSetResult l = FindLevelSet(f.field, *fit.V, {});
  ASSERT_EQ(l.status, LevelSetStatus::kOk);
  int inside = 0;
  for (const auto& x : held.decrease_states)
    if (fit.V->Value(x) < l.c_star) {
      ++inside;
      EXPECT_LT(LyapunovDerivative(*fit.V, f.field, x), 0.0);
    }
  EXPECT_GT(inside, 500);
}

TEST(lyapunov_fit, SparseNormalCholeskyAgreesWithDenseQr) {
  VdpFit f;
  const FitData train = f.Data(5, 150);
  LyapunovFitOptions o;
  o.linear_solver = "dense_qr";
  const LyapunovFitResult a = FitLyapunov(f.field, train, *f.V0->quadratic_form(), o);
  o.linear_solver = "sparse_normal_cholesky";
  const LyapunovFitResult b = FitLyapunov(f.field, train, *f.V0->quadratic_form(), o);
  ASSERT_TRUE(a.success && b.success);
  EXPECT_NE(b.linear_solver.find("sparse_normal_cholesky"), std::string::npos);
  EXPECT_NEAR(a.final_cost, b.final_cost, 1e-6 * (1 + a.final_cost));
}

TEST(lyapunov_fit, RejectsBadInput) {
  VdpFit f;
  LyapunovFitOptions o;
  o.degree = 0;
  EXPECT_THROW(FitLyapunov(f.field, FitData{}, {}, o), std::invalid_argument);
  o = LyapunovFitOptions();
  o.linear_solver = "cholmod";
  EXPECT_THROW(FitLyapunov(f.field, FitData{}, {}, o), std::invalid_argument);
  FitData bad;
  bad.decrease_states.push_back(Eigen::VectorXd::Ones(3));
  EXPECT_THROW(FitLyapunov(f.field, bad, {}, LyapunovFitOptions()), std::invalid_argument);
}

}  // namespace
}  // namespace etsdre
