// The controlled Van der Pol oscillator and the reversed (autonomous) one.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include "etsdre/models/registry.h"
#include "model_test_checks.h"

namespace etsdre {
namespace {

TEST(vanderpol, DynamicsAndFactorizations) {
  ParameterSet p;
  p.Set("mu", 0.7);
  const auto m = CreateModel("vanderpol", &p);
  EXPECT_EQ(m->factorization_names(), (std::vector<std::string>{"standard", "split", "generic"}));
  EXPECT_FALSE(m->input_bounds()[0].bounded());
  Eigen::Vector2d f, b1;
  Eigen::Matrix2d F;
  for (const auto& x : testing::SampleStates(*m, 50, 5)) {
    m->Drift(x, f);
    m->InputMatrix(x, b1);
    EXPECT_DOUBLE_EQ(f[0], x[1]);
    EXPECT_NEAR(f[1], 0.7 * (1 - x[0] * x[0]) * x[1] - x[0], 1e-14);
    EXPECT_EQ(b1, Eigen::Vector2d(0, 1));
    m->Sdc(0, x, F);
    EXPECT_NEAR(F(1, 1), 0.7 * (1 - x[0] * x[0]), 1e-15);
    m->Sdc(1, x, F);
    EXPECT_NEAR(F(1, 0), -1 - 0.7 * x[0] * x[1], 1e-15);
    // The polynomial plant's generic factorization is exact: int_0^1 J(s x) ds in closed form,
    // J = [0 1; -1 - 2 mu x1 x2, mu (1 - x1^2)] -> [0 1; -1 - (2/3) mu x1 x2, mu (1 - x1^2/3)].
    m->Sdc(2, x, F);
    EXPECT_NEAR(F(1, 0), -1 - 2.0 / 3 * 0.7 * x[0] * x[1], 1e-14);
    EXPECT_NEAR(F(1, 1), 0.7 * (1 - x[0] * x[0] / 3), 1e-14);
  }
}

TEST(vanderpol, ReversedIsAutonomousWithAStableOrigin) {
  const auto m = CreateModel("vanderpol_reversed");
  EXPECT_EQ(m->num_inputs(), 0);
  EXPECT_EQ(m->num_disturbances(), 0);
  EXPECT_TRUE(m->input_names().empty());
  Eigen::MatrixXd b1(2, 0), b2(2, 0);
  m->InputMatrix(Eigen::Vector2d(1, 1), b1);  // empty, must not throw
  m->DisturbanceMatrix(Eigen::Vector2d(1, 1), b2);
  Eigen::Vector2d f;
  for (const auto& x : testing::SampleStates(*m, 50, 6)) {
    m->Drift(x, f);
    EXPECT_DOUBLE_EQ(f[0], -x[1]);
    EXPECT_NEAR(f[1], x[0] - (1 - x[0] * x[0]) * x[1], 1e-14);
  }
  Eigen::Matrix2d J;
  m->DriftJacobian(Eigen::Vector2d::Zero(), J);
  EXPECT_EQ(J, (Eigen::Matrix2d() << 0, -1, 1, -1).finished());
  EXPECT_LT(J.eigenvalues().real().maxCoeff(), 0.0);
}

}  // namespace
}  // namespace etsdre
