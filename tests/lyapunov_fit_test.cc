// The Ceres-fitted V = m^T L^T L m + delta |x|^2: positive definite by construction, satisfies its
// decrease condition on held-out samples, and the sparse normal Cholesky path agrees with QR.
#include "etsdre/verify/roa/lyapunov_fit.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <functional>
#include <limits>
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
  EXPECT_EQ(dynamic_cast<const PolynomialLyapunov&>(*fit.V).degree(), 4);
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

// The default fit of `train` from V0 with `solver` on `threads` threads.
LyapunovFitResult FitWith(const VdpFit& f, const FitData& train, const std::string& solver,
                          int threads = 1) {
  LyapunovFitOptions o;
  o.linear_solver = solver;
  o.threads = threads;
  return FitLyapunov(f.field, train, *f.V0->quadratic_form(), o);
}

TEST(lyapunov_fit, SparseNormalCholeskyAgreesWithDenseQr) {
  VdpFit f;
  const FitData train = f.Data(5, 150);
  const LyapunovFitResult a = FitWith(f, train, "dense_qr");
  const LyapunovFitResult b = FitWith(f, train, "sparse_normal_cholesky");
  ASSERT_TRUE(a.success && b.success);
  EXPECT_NE(b.linear_solver.find("sparse_normal_cholesky"), std::string::npos);
  EXPECT_NEAR(a.final_cost, b.final_cost, 1e-6 * (1 + a.final_cost));
}

// The Levenberg-Marquardt of lyapunov_fit.cc on the normal equations (parallel_normal_cholesky)
// reaches the least-squares minimum Ceres reaches (same cost; its J^T r vanishes there, checked
// by central differences of the cost), and its result does not depend on the thread count (the
// rows of J are summed in fixed chunks of 2048 rows: 2314 residuals give two).
TEST(lyapunov_fit, ParallelNormalCholeskyAgreesWithCeres) {
  VdpFit f;
  const FitData train = f.Data(5, 300);
  const LyapunovFitResult a = FitWith(f, train, "dense_qr");
  const LyapunovFitResult b = FitWith(f, train, "parallel_normal_cholesky");
  const LyapunovFitResult c = FitWith(f, train, "parallel_normal_cholesky", 2);
  ASSERT_TRUE(a.success && b.success && c.success) << b.message;
  ASSERT_GT(b.residuals, 2048);
  EXPECT_EQ(b.linear_solver, "parallel_normal_cholesky");
  EXPECT_NE(b.ceres_report.find("Termination: CONVERGENCE"), std::string::npos) << b.ceres_report;
  EXPECT_DOUBLE_EQ(b.initial_cost, a.initial_cost);
  EXPECT_LT(b.final_cost, 0.9 * b.initial_cost);
  EXPECT_NEAR(b.final_cost, a.final_cost, 1e-6 * a.final_cost);
  EXPECT_EQ(b.L, c.L);  // bit for bit
  EXPECT_EQ(b.final_cost, c.final_cost);
  // Stationary: the cost along L + h E_ij changes by O(h^2) only, for every entry of L.
  LyapunovFitOptions one;
  one.linear_solver = "parallel_normal_cholesky";
  one.max_iterations = 1;
  auto cost_at = [&](const Eigen::MatrixXd& L) {
    return FitLyapunov(f.field, train, {}, one, L).initial_cost;
  };
  const double h = 1e-6;
  for (int i = 0; i < b.L.rows(); ++i)
    for (int j = 0; j < b.L.cols(); ++j) {
      Eigen::MatrixXd up = b.L, down = b.L;
      up(i, j) += h;
      down(i, j) -= h;
      EXPECT_NEAR((cost_at(up) - cost_at(down)) / (2 * h), 0.0, 1e-4 * (1 + b.final_cost))
          << i << ", " << j;
    }
}

// The normal equations' kernel: the AVX2 and the portable path give the same bits, and both
// equal G G^T (Eigen) to rounding on and below the diagonal, over a column range and added to H.
TEST(lyapunov_fit, GramKernelIsTheLowerTriangleOfGGt) {
  const int p = 24, m = 700;  // columns 7 .. 639: three of the kernel's 256-column blocks
  std::mt19937_64 rng(11);
  std::normal_distribution<double> N01;
  Eigen::MatrixXd G(p, m), H0(p, p);
  for (int i = 0; i < G.size(); ++i) G.data()[i] = N01(rng);
  for (int i = 0; i < H0.size(); ++i) H0.data()[i] = N01(rng);
  Eigen::MatrixXd fast = H0, portable = H0;
  GramLowerFma(G.data(), p, 7, 640, fast.data());
  GramLowerFma(G.data(), p, 7, 640, portable.data(), true);
  const Eigen::MatrixXd exact = H0 + G.middleCols(7, 633) * G.middleCols(7, 633).transpose();
  for (int b = 0; b < p; ++b)
    for (int a = b; a < p; ++a) {
      EXPECT_EQ(fast(a, b), portable(a, b)) << a << ", " << b;
      EXPECT_NEAR(fast(a, b), exact(a, b), 1e-11 * 633) << a << ", " << b;
    }
  EXPECT_EQ(fast(0, p - 1), H0(0, p - 1));  // far above the diagonal: untouched
}

TEST(lyapunov_fit, TrainingTrajectoriesDoNotDependOnTheThreadCount) {
  VdpFit f;
  const std::vector<Eigen::VectorXd> x0 = SampleSublevelSet(*f.V0, 3 * f.c0, 200, 7);
  FitDataOptions o;
  const FitData a = SimulateFitData(f.field, x0, o);
  o.threads = 2;
  const FitData b = SimulateFitData(f.field, x0, o);
  EXPECT_EQ(a.trajectories, 200);
  EXPECT_LT(a.converged, 200);  // some leave the region from {V0 <= 3 c0*}
  EXPECT_EQ(a.converged, b.converged);
  EXPECT_EQ(a.decrease_states, b.decrease_states);
  EXPECT_EQ(a.cost_states, b.cost_states);
  EXPECT_EQ(a.costs, b.costs);
}

// xdot = A x (Hurwitz): the maximal Lyapunov function for phi = |x|^2 is J = x^T P x with
// A^T P + P A = -I; the simulated cost-to-go must reproduce it.
class LinearField final : public VectorField {
 public:
  explicit LinearField(Eigen::Matrix2d A) : A_(A) {}
  int dim() const override { return 2; }
  bool Eval(const VecRef& x, VecOut g) const override {
    g = A_ * x;
    return true;
  }
  std::vector<std::string> coordinate_names() const override { return {"x1", "x2"}; }

 private:
  Eigen::Matrix2d A_;
};

TEST(lyapunov_fit, CostToGoIsTheLyapunovEquationSolutionOfALinearSystem) {
  Eigen::Matrix2d A;
  A << -1, 2, -0.5, -1.5;
  const LinearField field(A);
  const std::unique_ptr<PolynomialLyapunov> V0 = LyapunovEquationCandidate(field);
  const Eigen::Matrix2d P = *V0->quadratic_form();
  ASSERT_LT((A.transpose() * P + P * A + Eigen::Matrix2d::Identity()).norm(), 1e-12);
  std::vector<Eigen::VectorXd> x0;
  for (double a : {0.1, 1.3, 2.9, 4.4}) x0.push_back(Eigen::Vector2d(2 * std::cos(a), std::sin(a)));
  FitDataOptions o;
  o.converge_radius = 1e-6;
  const FitData d = SimulateFitData(field, x0, o);
  ASSERT_EQ(d.converged, 4);
  ASSERT_GE(d.cost_states.size(), 8u);
  // J(x) = x^T P x minus the neglected tail (below converge_radius^2 * |P|).
  for (size_t i = 0; i < d.costs.size(); ++i) {
    const Eigen::VectorXd& x = d.cost_states[i];
    EXPECT_NEAR(d.costs[i], x.dot(P * x), 1e-7 * (1 + x.dot(P * x))) << i;
  }
}

// Fit data of x' = -x + x^3 from 40 states evenly over [-1.5, 1.5], the diverging ones kept as
// outside states (box [-2, 2], horizon 20).
FitData CubicFitData(const ModelVectorField& field) {
  std::vector<Eigen::VectorXd> x0;
  for (int i = 0; i < 40; ++i) x0.push_back(Eigen::VectorXd::Constant(1, -1.5 + 3.0 * i / 39));
  FitDataOptions fo;
  fo.keep_outside = true;
  fo.box_lower = {-2};
  fo.box_upper = {2};
  fo.horizon = 20;
  return SimulateFitData(field, x0, fo);
}

// x' = -x + x^3: grad J . f = -x^2 gives J(x) = -ln(1 - x^2) / 2 on (-1, 1), the maximal Lyapunov
// function, and with s = 1/2 Zubov's W = 1 - exp(-2 J) = x^2 exactly. The zubov fit (degree 1:
// V = (L^2 + delta) x^2) recovers it, and states outside (-1, 1) are collected as outside states.
TEST(lyapunov_fit, ZubovTargetRecoversTheClosedFormOfTheCubicSystem) {
  const std::unique_ptr<Model> model = CreateModel("cubic_1d");
  const ModelVectorField field(*model);
  const FitData d = CubicFitData(field);
  ASSERT_GT(d.converged, 20);
  ASSERT_FALSE(d.outside_states.empty());
  for (const auto& x : d.outside_states) EXPECT_GT(std::abs(x[0]), 1.0);
  for (size_t i = 0; i < d.costs.size(); ++i) {
    const double x = d.cost_states[i][0];
    EXPECT_NEAR(d.costs[i], -0.5 * std::log1p(-x * x), 1e-6 * (1 + d.costs[i])) << x;
  }
  LyapunovFitOptions o;
  o.degree = 1;
  o.target = "zubov";
  o.zubov_scale = 0.5;
  o.cost_weight = 1;
  o.delta = 1e-3;
  const LyapunovFitResult fit = FitLyapunov(field, d, Eigen::MatrixXd::Constant(1, 1, 0.5), o);
  ASSERT_TRUE(fit.success) << fit.message;
  const Eigen::VectorXd one = Eigen::VectorXd::Constant(1, 1.0);
  EXPECT_NEAR(fit.V->Value(one), 1.0, 2e-3);  // V = x^2: {V < 1} is the true region (-1, 1)
  // The cost_to_go target on the same data cannot be a quadratic: J is unbounded on (-1, 1).
  o.target = "cost_to_go";
  const LyapunovFitResult ctg = FitLyapunov(field, d, Eigen::MatrixXd::Constant(1, 1, 0.5), o);
  EXPECT_GT(ctg.final_cost, 100 * fit.final_cost);
  // With sin/cos features (m = [x, sin x, 2 sin^2(x / 2)]) x^2 is still in the span: the fit
  // is a LiftedPolynomialLyapunov, at least as good as the polynomial one, and again V(1) = 1.
  o.target = "zubov";
  o.trig_coordinates = {0};
  const LyapunovFitResult lifted = FitLyapunov(field, d, Eigen::MatrixXd::Constant(1, 1, 0.5), o);
  ASSERT_TRUE(lifted.success) << lifted.message;
  ASSERT_NE(dynamic_cast<const LiftedPolynomialLyapunov*>(lifted.V.get()), nullptr);
  EXPECT_EQ(lifted.parameters, 9);
  EXPECT_LE(lifted.final_cost, fit.final_cost * (1 + 1e-6));
  EXPECT_NEAR(lifted.V->Value(one), 1.0, 2e-3);
  EXPECT_EQ(lifted.V->Value(Eigen::VectorXd::Zero(1)), 0.0);
}

// The decrease residuals of a fit with sin/cos features use dm/dt through z = [x, sin x,
// 2 sin^2(x / 2)]: Ceres's initial cost at a given L0 equals 0.5 sum r^2 with r the smoothed hinge
// of (Vdot + eps V) / x^2 + margin, Vdot from the LiftedPolynomialLyapunov's own chain rule.
TEST(lyapunov_fit, LiftedDecreaseResidualsUseTheChainRule) {
  const std::unique_ptr<Model> model = CreateModel("cubic_1d");
  const ModelVectorField field(*model);
  FitData d;
  for (double x : {-1.3, -0.8, -0.3, 0.2, 0.7, 1.1, 1.6})
    d.decrease_states.push_back(Eigen::VectorXd::Constant(1, x));
  LyapunovFitOptions o;
  o.degree = 1;
  o.trig_coordinates = {0};
  o.max_iterations = 1;
  Eigen::MatrixXd L0(3, 3);
  L0 << 0.3, 1.2, -0.7, 0.1, -0.4, 0.9, 0.5, 0.2, 0.6;
  const LyapunovFitResult fit = FitLyapunov(field, d, {}, o, L0);
  std::vector<PolynomialTerm> terms;
  const Eigen::MatrixXd S = L0.transpose() * L0;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) {
      std::vector<int> e(3, 0);
      ++e[a];
      ++e[b];
      terms.push_back({S(a, b), e});
    }
  terms.push_back({o.delta, {2, 0, 0}});
  const LiftedPolynomialLyapunov V0(1, {0}, PolynomialLyapunov(3, terms, "fitted"));
  double cost = 0;
  for (const Eigen::VectorXd& x : d.decrease_states) {
    const double r2 = x.squaredNorm();
    const double s =
        (LyapunovDerivative(V0, field, x) + o.decrease_rate * V0.Value(x)) / r2 + o.margin;
    const double r = 0.5 * (s + std::sqrt(s * s + o.hinge_smoothing * o.hinge_smoothing));
    cost += 0.5 * r * r;
  }
  EXPECT_NEAR(fit.initial_cost, cost, 1e-12 * (1 + cost));
  EXPECT_GT(cost, 1e-3);  // the check is not vacuous: some hinges are active at L0
}

// The smallest (largest) fitted V over `states`.
double MinV(const LyapunovFitResult& f, const std::vector<Eigen::VectorXd>& states) {
  double m = std::numeric_limits<double>::infinity();
  for (const auto& x : states) m = std::min(m, f.V->Value(x));
  return m;
}
double MaxV(const LyapunovFitResult& f, const std::vector<Eigen::VectorXd>& states) {
  double m = -std::numeric_limits<double>::infinity();
  for (const auto& x : states) m = std::max(m, f.V->Value(x));
  return m;
}

// The fit of the cubic system's data with options `o`, then again with `hinge` applied to the
// options (given the first fit): the floor or the ceiling tests below.
struct HingeFits {
  LyapunovFitResult plain, hinged;
};
HingeFits FitWithHinge(const ModelVectorField& field, const FitData& d, LyapunovFitOptions& o,
                       const std::function<void(const LyapunovFitResult&)>& hinge) {
  const Eigen::MatrixXd P0 = Eigen::MatrixXd::Constant(1, 1, 0.5);
  HingeFits f;
  f.plain = FitLyapunov(field, d, P0, o);
  EXPECT_TRUE(f.plain.success) << f.plain.message;
  hinge(f.plain);
  f.hinged = FitLyapunov(field, d, P0, o);
  EXPECT_TRUE(f.hinged.success) << f.hinged.message;
  return f;
}

// fit.outside_level: the cost_to_go target ignores the outside states unless asked; with the
// floor c_out the fitted V exceeds (nearly) c_out on every one of them, and the states inside are
// still fitted (V below c_out near 0).
TEST(lyapunov_fit, OutsideLevelKeepsVAboveItWhereTrajectoriesDiverge) {
  const std::unique_ptr<Model> model = CreateModel("cubic_1d");
  const ModelVectorField field(*model);
  const FitData d = CubicFitData(field);
  ASSERT_FALSE(d.outside_states.empty());
  LyapunovFitOptions o;
  o.degree = 2;
  const Eigen::MatrixXd P0 = Eigen::MatrixXd::Constant(1, 1, 0.5);
  const auto [plain, floor] = FitWithHinge(field, d, o, [&](const LyapunovFitResult& f) {
    o.outside_level = 2 * MinV(f, d.outside_states);
    o.outside_weight = 10;
  });
  EXPECT_EQ(floor.residuals, plain.residuals + static_cast<int>(d.outside_states.size()));
  EXPECT_GT(MinV(floor, d.outside_states), 0.95 * o.outside_level);
  EXPECT_LT(floor.V->Value(Eigen::VectorXd::Constant(1, 0.5)), 0.5 * o.outside_level);
  o.outside_level = -1;
  EXPECT_THROW(FitLyapunov(field, d, P0, o), std::invalid_argument);
}

// fit.inside_level: the mirrored hinge inside_weight max(0, V / c_in - 1) on the states of
// converging trajectories. At a given L0 the cost is the closed form of the hinges (the cost-to-go
// weight is taken to ~0, so that only the decrease and the ceiling residuals count); the fitted V
// stays (nearly) below c_in on every converging state, where the plain fit exceeds it; and the
// fit is stationary (central differences of the cost along every entry of L: a wrong Jacobian
// of the new residual would leave the minimizer elsewhere).
TEST(lyapunov_fit, InsideLevelKeepsVBelowItWhereTrajectoriesConverge) {
  const std::unique_ptr<Model> model = CreateModel("cubic_1d");
  const ModelVectorField field(*model);
  const FitData d = CubicFitData(field);
  ASSERT_GT(d.decrease_states.size(), 50u);
  const Eigen::MatrixXd P0 = Eigen::MatrixXd::Constant(1, 1, 0.5);
  LyapunovFitOptions o;
  o.degree = 2;
  o.linear_solver = "parallel_normal_cholesky";  // its own LM: the Jacobian of the new residual
  const auto [plain, ceiling] = FitWithHinge(field, d, o, [&](const LyapunovFitResult& f) {
    o.inside_level = 0.5 * MaxV(f, d.decrease_states);
    o.inside_weight = 10;
  });
  EXPECT_EQ(ceiling.residuals, plain.residuals + static_cast<int>(d.decrease_states.size()));
  EXPECT_LT(MaxV(ceiling, d.decrease_states), 1.05 * o.inside_level);
  EXPECT_GT(MaxV(plain, d.decrease_states), 1.9 * o.inside_level);  // the ceiling is not vacuous
  LyapunovFitOptions one = o;
  one.max_iterations = 1;
  auto cost_at = [&](const Eigen::MatrixXd& L) {
    return FitLyapunov(field, d, P0, one, L).initial_cost;
  };
  // Central differences of the cost: at the plain fit's L (where the ceiling is violated) and at
  // the ceiling fit's solution, which must be stationary relative to the former.
  auto gradient = [&](const Eigen::MatrixXd& L) {
    const double h = 1e-6;
    Eigen::MatrixXd g(L.rows(), L.cols());
    for (int i = 0; i < L.rows(); ++i)
      for (int j = 0; j < L.cols(); ++j) {
        Eigen::MatrixXd up = L, down = L;
        up(i, j) += h;
        down(i, j) -= h;
        g(i, j) = (cost_at(up) - cost_at(down)) / (2 * h);
      }
    return g;
  };
  const double g_plain = gradient(plain.L).cwiseAbs().maxCoeff();
  EXPECT_GT(g_plain, 0.1);
  EXPECT_LT(gradient(ceiling.L).cwiseAbs().maxCoeff(), 1e-3 * g_plain);
  // The closed form at L0 = [1.5, 0.2]: V = (1.5 x + 0.2 x^2)^2 + delta x^2, Vdot = V'(x) f(x).
  one.cost_weight = 1e-300;
  Eigen::MatrixXd L0 = Eigen::MatrixXd::Zero(2, 2);
  L0(0, 0) = 1.5;
  L0(0, 1) = 0.2;
  double cost = 0;
  auto hinge = [&](double s) { return 0.5 * (s + std::hypot(s, one.hinge_smoothing)); };
  for (const Eigen::VectorXd& x : d.decrease_states) {
    const double y = x[0], p = 1.5 * y + 0.2 * y * y;
    const double V = p * p + one.delta * y * y, dV = 2 * p * (1.5 + 0.4 * y) + 2 * one.delta * y;
    const double r_dec =
        hinge((dV * (-y + y * y * y) + one.decrease_rate * V) / (y * y) + one.margin);
    const double r_in = one.inside_weight * hinge(V / one.inside_level - 1);
    cost += 0.5 * (r_dec * r_dec + r_in * r_in);
  }
  EXPECT_NEAR(FitLyapunov(field, d, P0, one, L0).initial_cost, cost, 1e-9 * (1 + cost));
  o.inside_level = -1;
  EXPECT_THROW(FitLyapunov(field, d, P0, o), std::invalid_argument);
}

TEST(lyapunov_fit, RefitStartsFromTheGivenL) {
  VdpFit f;
  const FitData train = f.Data(7, 100);
  LyapunovFitOptions o;
  o.max_iterations = 30;
  const LyapunovFitResult a = FitLyapunov(f.field, train, *f.V0->quadratic_form(), o);
  // Started from its own optimum, the refit stays there (no increase of the cost).
  const LyapunovFitResult b = FitLyapunov(f.field, train, *f.V0->quadratic_form(), o, a.L);
  EXPECT_LE(b.initial_cost, a.final_cost * (1 + 1e-9));
  EXPECT_LE(b.final_cost, b.initial_cost);
  EXPECT_THROW(FitLyapunov(f.field, train, {}, o, Eigen::MatrixXd::Identity(2, 2)),
               std::invalid_argument);
  FitData both = train;
  AppendFitData(&both, train);
  EXPECT_EQ(both.decrease_states.size(), 2 * train.decrease_states.size());
  EXPECT_EQ(both.trajectories, 2 * train.trajectories);
}

TEST(lyapunov_fit, RejectsBadInput) {
  VdpFit f;
  LyapunovFitOptions o;
  o.degree = 0;
  EXPECT_THROW(FitLyapunov(f.field, FitData{}, {}, o), std::invalid_argument);
  o = LyapunovFitOptions();
  o.target = "hjb";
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
