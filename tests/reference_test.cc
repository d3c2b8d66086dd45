// The reference exosystem: closed form vs. integrating zdot = F_d z between jumps.
#include "etsdre/synthesis/control/reference.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <unsupported/Eigen/MatrixFunctions>

namespace etsdre {
namespace {

TEST(reference, PaperStepsAreRightContinuous) {
  ReferenceExosystem r;
  r.AddSteps(2, -1.5, {{15, -1}, {30, -1}});
  EXPECT_EQ(r.size(), 1);
  EXPECT_DOUBLE_EQ(r.OutputAt(2, 0.0), -1.5);
  EXPECT_DOUBLE_EQ(r.OutputAt(2, 14.999), -1.5);
  EXPECT_DOUBLE_EQ(r.OutputAt(2, 15.0), -2.5);
  EXPECT_DOUBLE_EQ(r.OutputAt(2, 30.0), -3.5);
  EXPECT_DOUBLE_EQ(r.OutputAt(0, 30.0), 0.0);  // other states untouched
  const auto jumps = r.Jumps();
  ASSERT_EQ(jumps.size(), 2u);
  EXPECT_DOUBLE_EQ(jumps[0].value, -2.5);
  EXPECT_DOUBLE_EQ(jumps[1].value, -3.5);
  EXPECT_TRUE(r.Fd().isZero());
  const Eigen::MatrixXd H = r.Hd(5);
  EXPECT_EQ(H(2, 0), 1.0);
  EXPECT_EQ(H.sum(), 1.0);
}

// Between jumps the closed form must equal expm(F_d dt) applied to the state: the
// exosystem really is zdot = F_d z (what the controller's A12 = F H_d - G_d assumes).
TEST(reference, DampedSineFollowsItsExosystem) {
  ReferenceExosystem r;
  r.AddSteps(2, -1.5, {{15, -1}});
  r.AddDampedSine(2, 0.5, 0.1, 0.8, 0.0, 30.0);
  r.AddSine(0, 0.2, 2.0, 0.3, 0.0);
  ASSERT_EQ(r.size(), 5);
  for (double t0 : {31.0, 40.0, 55.5}) {
    const double dt = 0.7;
    const Eigen::VectorXd z0 = r.StateAt(t0);
    const Eigen::MatrixXd Phi = (r.Fd() * dt).exp();
    const Eigen::VectorXd z1 = Phi * z0;
    EXPECT_LT((z1 - r.StateAt(t0 + dt)).norm(), 1e-12);
  }
  // The Fig. 7 reference of rov-paper-scenario.md.
  const double t = 33.0;
  const double expect = -2.5 + 0.5 * std::exp(-0.1 * 3.0) * std::sin(0.8 * 3.0);
  EXPECT_NEAR(r.OutputAt(2, t), expect, 1e-15);
  EXPECT_NEAR(r.OutputAt(2, 29.9), -2.5, 1e-15);
  // The jump at the sine's start sets both of its states.
  int at30 = 0;
  for (const auto& j : r.Jumps()) at30 += j.t == 30.0;
  EXPECT_EQ(at30, 2);
}

}  // namespace
}  // namespace etsdre
