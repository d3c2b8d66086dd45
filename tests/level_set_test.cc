// Level-set search c* = min V s.t. Vdot >= 0 against exact and independently computed values.
#include "etsdre/verify/roa/level_set.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>
#include <random>

#include "etsdre/models/registry.h"
#include "etsdre/verify/roa/lyapunov_candidate.h"

namespace etsdre {
namespace {

TEST(level_set, CubicWithXSquaredGivesOne) {
  auto model = CreateModel("cubic_1d");
  ModelVectorField field(*model);
  auto V = PolynomialLyapunov::Quadratic(Eigen::MatrixXd::Identity(1, 1));
  LevelSetOptions o;
  o.domain_lower = {-3};
  o.domain_upper = {3};
  const LevelSetResult r = FindLevelSet(field, *V, o);
  ASSERT_EQ(r.status, LevelSetStatus::kOk) << r.message;
  EXPECT_NEAR(r.c_star, 1.0, 1e-7);
  EXPECT_NEAR(std::abs(r.minimizer[0]), 1.0, 1e-7);
  EXPECT_TRUE(r.exact_derivatives);
  EXPECT_GE(r.starts_agreed, r.starts / 2);
  EXPECT_NEAR(r.nlopt.c_star, 1.0, 1e-7);
}

// Independent P for A = [[0, -1], [1, -1]]: A^T P + P A = -I in Kronecker form.
Eigen::Matrix2d IndependentLyapunovP() {
  // Write out vec(A^T P + P A) = -vec(I) by hand (column-major vec, P = [p q; q r]).
  // Unknowns p, q, r:
  //   (A^T P + P A)_{11} = 2 (A_11 p + A_21 q) = 2 q           = -1
  //   (A^T P + P A)_{12} = A_11 q + A_21 r + p A_12 + q A_22 = r - p - q = 0
  //   (A^T P + P A)_{22} = 2 (A_12 q + A_22 r) = 2 (-q - r)    = -1
  const double q = -0.5, r = 0.5 - q, p = r - q;
  Eigen::Matrix2d P;
  P << p, q, q, r;
  return P;
}

double VdpReversedVdot(const Eigen::Matrix2d& P, double x1, double x2) {
  const double f1 = -x2, f2 = x1 - (1 - x1 * x1) * x2;
  const Eigen::Vector2d grad = 2 * P * Eigen::Vector2d(x1, x2);
  return grad[0] * f1 + grad[1] * f2;
}

// c* by a dense sweep over the ellipse boundary {x^T P x = c}: the smallest c at which some
// boundary point has Vdot >= 0, by bisection on c.
double DenseSweepCStar(const Eigen::Matrix2d& P) {
  const Eigen::Matrix2d L = Eigen::LLT<Eigen::Matrix2d>(P).matrixU();  // P = L^T L
  const Eigen::Matrix2d Linv = L.inverse();
  auto violated = [&](double c) {
    const int N = 200000;
    for (int i = 0; i < N; ++i) {
      const double phi = 2 * M_PI * i / N;
      const Eigen::Vector2d x = std::sqrt(c) * Linv * Eigen::Vector2d(std::cos(phi), std::sin(phi));
      if (VdpReversedVdot(P, x[0], x[1]) >= 0) return true;
    }
    return false;
  };
  double lo = 1e-3, hi = 100;
  while (hi - lo > 1e-9 * hi) {
    const double mid = 0.5 * (lo + hi);
    (violated(mid) ? hi : lo) = mid;
  }
  return hi;
}

TEST(level_set, ReversedVanDerPolMatchesDenseEllipseSweep) {
  auto model = CreateModel("vanderpol_reversed");
  ModelVectorField field(*model);
  auto V = LyapunovEquationCandidate(field);
  const Eigen::Matrix2d P = IndependentLyapunovP();
  ASSERT_NEAR((V->QuadraticPart() - P).norm(), 0.0, 1e-12);
  const double reference = DenseSweepCStar(P);
  LevelSetOptions o;
  o.domain_lower = {-4, -4};
  o.domain_upper = {4, 4};
  const LevelSetResult r = FindLevelSet(field, *V, o);
  ASSERT_EQ(r.status, LevelSetStatus::kOk) << r.message;
  EXPECT_NEAR(r.c_star, reference, 1e-6 * reference) << "dense sweep " << reference;
  EXPECT_NEAR(r.nlopt.c_star, reference, 1e-6 * reference);
  EXPECT_GE(r.starts_agreed, 2);
  // The minimizer is on the boundary Vdot = 0 at level c*.
  EXPECT_NEAR(V->Value(r.minimizer), r.c_star, 1e-12 * r.c_star);
  EXPECT_NEAR(VdpReversedVdot(P, r.minimizer[0], r.minimizer[1]), 0.0, 1e-6);
  std::printf(
      "reversed Van der Pol: c* = %.10f (Ipopt, %d/%d starts agreed), NLopt %.10f, dense "
      "sweep %.10f\n",
      r.c_star, r.starts_agreed, r.starts_converged, r.nlopt.c_star, reference);
}

TEST(level_set, DecreaseHoldsInsideTheCertifiedSet) {
  auto model = CreateModel("vanderpol_reversed");
  ModelVectorField field(*model);
  auto V = LyapunovEquationCandidate(field);
  LevelSetOptions o;
  const LevelSetResult r = FindLevelSet(field, *V, o);
  ASSERT_EQ(r.status, LevelSetStatus::kOk);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(-3, 3);
  int inside = 0;
  for (int i = 0; i < 20000; ++i) {
    const Eigen::Vector2d x(U(rng), U(rng));
    const double v = V->Value(x);
    if (v >= r.c_star || x.norm() < 1e-3) continue;
    ++inside;
    EXPECT_LT(LyapunovDerivative(*V, field, x), 0.0) << x.transpose();
  }
  EXPECT_GT(inside, 1000);
}

TEST(level_set, PolynomialCandidateDerivativesAreExact) {
  // V = x1^2 + x1 x2 + 2 x2^2 + x1^4 x2^2: compare with central differences.
  PolynomialLyapunov V(2, {{1, {2, 0}}, {1, {1, 1}}, {2, {0, 2}}, {1, {4, 2}}});
  EXPECT_FALSE(V.quadratic_form());
  const Eigen::Vector2d x(0.3, -0.7);
  Eigen::Vector2d g;
  Eigen::Matrix2d H;
  V.Gradient(x, g);
  V.Hessian(x, H);
  const double h = 1e-6;
  for (int j = 0; j < 2; ++j) {
    Eigen::Vector2d xp = x, xm = x;
    xp[j] += h;
    xm[j] -= h;
    EXPECT_NEAR(g[j], (V.Value(xp) - V.Value(xm)) / (2 * h), 1e-8);
    Eigen::Vector2d gp, gm;
    V.Gradient(xp, gp);
    V.Gradient(xm, gm);
    EXPECT_NEAR((H.col(j) - (gp - gm) / (2 * h)).norm(), 0.0, 1e-7);
  }
  EXPECT_THROW(PolynomialLyapunov(2, {{1, {1, 0}}}), std::invalid_argument);
  EXPECT_THROW(PolynomialLyapunov(2, {{1, {2}}}), std::invalid_argument);
}

TEST(level_set, RejectsBadOptions) {
  auto model = CreateModel("cubic_1d");
  ModelVectorField field(*model);
  auto V = PolynomialLyapunov::Quadratic(Eigen::MatrixXd::Identity(1, 1));
  LevelSetOptions o;
  o.r_min = -1;
  EXPECT_THROW(FindLevelSet(field, *V, o), std::invalid_argument);
  o = LevelSetOptions();
  o.domain_lower = {1};
  o.domain_upper = {2};
  EXPECT_THROW(FindLevelSet(field, *V, o), std::invalid_argument);
  auto V2 = PolynomialLyapunov::Quadratic(Eigen::MatrixXd::Identity(2, 2));
  EXPECT_THROW(FindLevelSet(field, *V2, LevelSetOptions()), std::invalid_argument);
}

// V = u^2 (u - 2)^2, u = x / 3: a hump V = 1 at x = 3 and a second basin V = 0 at x = 6. For
// c = 0.9 the doubling bracket of LevelRadius (V at 1, 2, 4 below c, at 8 above) passes the hump
// and returns the crossing beyond the basin, x = 3 (1 + sqrt(1 + sqrt(c))); FirstLevelRadius
// returns the first, x = 3 (1 - sqrt(1 - sqrt(c))). Where the ray crosses once they agree bit
// for bit.
TEST(level_set, FirstLevelRadiusStopsAtTheFirstCrossing) {
  const PolynomialLyapunov V(1, {{4.0 / 9, {2}}, {-4.0 / 27, {3}}, {1.0 / 81, {4}}});
  const Eigen::VectorXd d = Eigen::VectorXd::Ones(1);
  const double c = 0.9;
  EXPECT_NEAR(LevelRadius(V, d, c, 100), 3 * (1 + std::sqrt(1 + std::sqrt(c))), 1e-9);
  EXPECT_NEAR(FirstLevelRadius(V, d, c, 100), 3 * (1 - std::sqrt(1 - std::sqrt(c))), 1e-9);
  EXPECT_EQ(FirstLevelRadius(V, d, 1.5, 100), LevelRadius(V, d, 1.5, 100));
  auto Q = PolynomialLyapunov::Quadratic(Eigen::MatrixXd::Identity(2, 2));
  const Eigen::Vector2d e = Eigen::Vector2d(3, 4).normalized();
  EXPECT_EQ(FirstLevelRadius(*Q, e, 7.3, 100), LevelRadius(*Q, e, 7.3, 100));
  EXPECT_NEAR(FirstLevelRadius(*Q, e, 7.3, 100), std::sqrt(7.3), 1e-10);
}

}  // namespace
}  // namespace etsdre
