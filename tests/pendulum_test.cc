// The torque-limited inverted pendulum: dynamics, its sinc factorization, bounds, parameters.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "etsdre/models/registry.h"
#include "model_test_checks.h"

namespace etsdre {
namespace {

TEST(pendulum, DynamicsAreTheUprightPendulum) {
  ParameterSet p;
  p.Set("m", 2.0);
  p.Set("l", 0.5);
  p.Set("b", 0.3);
  const auto m = CreateModel("pendulum", &p);
  const double g = 9.81, ml2 = 2.0 * 0.25;
  Eigen::Vector2d f, b1, b2;
  for (const auto& x : testing::SampleStates(*m, 50, 3)) {
    m->Drift(x, f);
    m->InputMatrix(x, b1);
    m->DisturbanceMatrix(x, b2);
    EXPECT_DOUBLE_EQ(f[0], x[1]);
    EXPECT_NEAR(f[1], g / 0.5 * std::sin(x[0]) - 0.3 * x[1] / ml2, 1e-13);
    EXPECT_EQ(b1, Eigen::Vector2d(0, 1 / ml2));
    EXPECT_EQ(b2, Eigen::Vector2d(0, 1 / ml2));
  }
}

TEST(pendulum, SincFactorizationAndLinearization) {
  const auto m = CreateModel("pendulum");
  EXPECT_EQ(m->factorization_names(), (std::vector<std::string>{"sinc", "generic"}));
  Eigen::Matrix2d F, J;
  m->Sdc(0, Eigen::Vector2d(0.0, 0.7), F);
  m->DriftJacobian(Eigen::Vector2d::Zero(), J);
  const Eigen::Matrix2d A{{0, 1}, {9.81, -0.1}};
  EXPECT_LE((F - A).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LE((J - A).cwiseAbs().maxCoeff(), 1e-15);
  m->Sdc(0, Eigen::Vector2d(std::numbers::pi / 2, 0.0), F);
  EXPECT_NEAR(F(1, 0), 9.81 / (std::numbers::pi / 2), 1e-14);
}

TEST(pendulum, TorqueIsBoundedBelowTheHoldingTorque) {
  const auto m = CreateModel("pendulum");
  ASSERT_EQ(m->input_bounds().size(), 1u);
  EXPECT_EQ(m->input_bounds()[0].upper, 3.0);
  EXPECT_EQ(m->input_bounds()[0].lower, -3.0);
  EXPECT_LT(m->input_bounds()[0].upper, 1.0 * 9.81 * 1.0);  // cannot hold at 90 deg
}

TEST(pendulum, InvalidParametersAreRejected) {
  for (const auto& [name, value] : std::vector<std::pair<std::string, double>>{
           {"m", 0.0}, {"l", -1.0}, {"u_max", 0.0}, {"b", -0.1}}) {
    ParameterSet p;
    p.Set(name, value);
    EXPECT_THROW(CreateModel("pendulum", &p), std::invalid_argument) << name;
  }
}

}  // namespace
}  // namespace etsdre
