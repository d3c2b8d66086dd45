// TrackingForm (synthesis/control/tracking_form.h): the blocks of (5)-(6) against hand-built
// matrices for the Van der Pol oscillator, the identity "error-form dynamics = plant f minus the
// reference's" at random states (plain and input-augmented), and A12 = F H_d - H_d F_d (Aad) for
// an exosystem with coupled (damped-sine) modes; with disturbance states (offset_free) the
// extended blocks against hand-built ones and the identity with d_hat = the total disturbance.
#include "etsdre/synthesis/control/tracking_form.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "etsdre/models/registry.h"

namespace etsdre {
namespace {

constexpr double kAlpha = 0.05;

/// x1 tracks steps, x2 a damped sine (exosystem states: [step; sine; cosine]).
ReferenceExosystem TwoStateReference() {
  ReferenceExosystem r;
  r.AddSteps(0, 0.5, {{1.0, -0.2}});
  r.AddDampedSine(1, 0.3, 0.1, 0.8, 0.2, 0.0);
  return r;
}

/// F(x) of the Van der Pol model for weights (w_standard, w_split), by hand (vanderpol.h).
Eigen::Matrix2d VanDerPolSdc(const Eigen::Vector2d& x, double w_standard, double mu) {
  Eigen::Matrix2d standard, split;
  standard << 0, 1, -1, mu * (1 - x(0) * x(0));
  split << 0, 1, -1 - mu * x(0) * x(1), mu;
  return w_standard * standard + (1 - w_standard) * split;
}

/// SDC weights on the first factorizations of `model` (the rest, generic ones, weight 0).
std::vector<double> Weights(const Model& model, std::vector<double> first) {
  first.resize(model.num_factorizations(), 0.0);
  return first;
}

/// xdot = f(x) + b1(x) u + b2(x) w of a model with two states, one input and one disturbance.
Eigen::VectorXd PlantRate(const Model& model, const Eigen::Vector2d& x, double u, double w) {
  Eigen::VectorXd f(2);
  Eigen::MatrixXd b1(2, 1), b2(2, 1);
  model.Drift(x, f);
  model.InputMatrix(x, b1);
  model.DisturbanceMatrix(x, b2);
  return f + b1 * u + b2 * w;
}

TEST(tracking_form, BlocksMatchHandBuiltMatrices) {
  const std::unique_ptr<Model> model = CreateModel("vanderpol");
  const ReferenceExosystem ref = TwoStateReference();
  TrackingForm form(*model, ref, Weights(*model, {0.3, 0.7}), /*augment_input=*/false, kAlpha);
  ASSERT_EQ(form.na(), 2);
  ASSERT_EQ(form.nd(), 3);
  ASSERT_EQ(form.m(), 1);
  ASSERT_EQ(form.q(), 1);

  const Eigen::Vector2d x(0.7, -1.3);
  form.Evaluate(x, Eigen::VectorXd::Zero(1));
  const Eigen::Matrix2d F = VanDerPolSdc(x, 0.3, 1.0);
  Eigen::MatrixXd Hd = Eigen::MatrixXd::Zero(2, 3);
  Hd(0, 0) = 1;
  Hd(1, 1) = 1;
  Eigen::Matrix3d Fd;
  Fd << 0, 0, 0,     //
      0, -0.1, 0.8,  //
      0, -0.8, -0.1;
  const Eigen::Matrix3d I3 = Eigen::Matrix3d::Identity();

  EXPECT_EQ(form.Hd(), Hd);
  EXPECT_LT((form.Aa() - (F - kAlpha * Eigen::Matrix2d::Identity())).norm(), 1e-15);
  EXPECT_LT((form.Aad() - (F * Hd - Hd * Fd)).norm(), 1e-15);
  EXPECT_LT((form.Ad() - (Fd - kAlpha * I3)).norm(), 1e-15);
  EXPECT_EQ(form.B1a(), Eigen::Vector2d(0, 1));
  EXPECT_EQ(form.B2a(), Eigen::Vector2d(0, 1));

  // The full matrices of (6): block upper triangular, B1 and B2 zero in the reference rows.
  const Eigen::MatrixXd A = form.FullA();
  ASSERT_EQ(A.rows(), 5);
  EXPECT_EQ(A.topLeftCorner(2, 2), form.Aa());
  EXPECT_EQ(A.topRightCorner(2, 3), form.Aad());
  EXPECT_TRUE(A.bottomLeftCorner(3, 2).isZero(0));
  EXPECT_EQ(A.bottomRightCorner(3, 3), form.Ad());
  EXPECT_TRUE(form.FullB1().bottomRows(3).isZero(0));
  EXPECT_TRUE(form.FullB2().bottomRows(3).isZero(0));
  EXPECT_EQ(form.FullB1().topRows(2), form.B1a());
}

// d/dt e = f(x) + b1 u + b2 w - H_d F_d z_d for e = x - H_d z_d: the undiscounted error form
// (Aa + alpha I) e + Aad z_d + B1a u + B2a w must be that, for every state (F(x) x = f(x)).
TEST(tracking_form, ErrorDynamicsArePlantMinusReference) {
  const std::unique_ptr<Model> model = CreateModel("vanderpol");
  const ReferenceExosystem ref = TwoStateReference();
  TrackingForm form(*model, ref, Weights(*model, {0.3, 0.7}), false, kAlpha);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uni(-2, 2);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector2d x(uni(rng), uni(rng));
    const Eigen::Vector3d zd(uni(rng), uni(rng), uni(rng));
    const Eigen::VectorXd u = Eigen::VectorXd::Constant(1, uni(rng));
    const Eigen::VectorXd w = Eigen::VectorXd::Constant(1, uni(rng));
    form.Evaluate(x, u);
    const Eigen::VectorXd plant_minus_ref =
        PlantRate(*model, x, u(0), w(0)) - form.Hd() * (ref.Fd() * zd);
    const Eigen::VectorXd e = x - form.Hd() * zd;
    const Eigen::VectorXd error_form = (form.Aa() + kAlpha * Eigen::Matrix2d::Identity()) * e +
                                       form.Aad() * zd + form.B1a() * u + form.B2a() * w;
    EXPECT_LT((error_form - plant_minus_ref).norm(), 1e-12 * (1 + plant_minus_ref.norm()))
        << "trial " << trial;
  }
}

// With augmentation xi = [x; u] and the design input u~ = udot: the error form must give
// [f(x) + b1 sat(u) + b2 w; u~] - H_d F_d z_d, saturated or not.
TEST(tracking_form, AugmentedErrorDynamicsArePlantMinusReference) {
  const std::unique_ptr<Model> model = CreateModel("pendulum");
  const InputBound bound = model->input_bounds()[0];
  ReferenceExosystem ref;
  ref.AddDampedSine(0, 0.4, 0.2, 1.5, 0.0, 0.0);
  ref.AddSteps(2, 0.5, {});  // the actuator position tracks a constant
  TrackingForm form(*model, ref, Weights(*model, {1.0}), /*augment_input=*/true, kAlpha);
  ASSERT_EQ(form.na(), 3);
  ASSERT_EQ(form.nd(), 3);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> uni(-1, 1);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector2d x(3 * uni(rng), 3 * uni(rng));
    // Inside and beyond the bound (saturated).
    const Eigen::VectorXd u = Eigen::VectorXd::Constant(1, 2 * bound.upper * uni(rng));
    const Eigen::VectorXd u_rate = Eigen::VectorXd::Constant(1, uni(rng));
    const Eigen::VectorXd w = Eigen::VectorXd::Constant(1, uni(rng));
    const Eigen::Vector3d zd(uni(rng), uni(rng), uni(rng));
    form.Evaluate(x, u);
    Eigen::VectorXd xi_dot(3);
    xi_dot.head(2) = PlantRate(*model, x, Saturate(u(0), bound), w(0));
    xi_dot(2) = u_rate(0);
    const Eigen::VectorXd plant_minus_ref = xi_dot - form.Hd() * (ref.Fd() * zd);
    Eigen::VectorXd xi(3);
    xi << x, u;
    const Eigen::VectorXd e = xi - form.Hd() * zd;
    const Eigen::VectorXd error_form = (form.Aa() + kAlpha * Eigen::Matrix3d::Identity()) * e +
                                       form.Aad() * zd + form.B1a() * u_rate + form.B2a() * w;
    EXPECT_LT((error_form - plant_minus_ref).norm(), 1e-12 * (1 + plant_minus_ref.norm()))
        << "trial " << trial << ", u = " << u(0);
  }
  EXPECT_EQ(form.B1a(), Eigen::Vector3d(0, 0, 1));  // the design input is the rate
}

// A12 = F H_d - G_d with G_d = H_d F_d (Aad of (5)) for a damped sine on each state (F_d with
// 2 x 2 rotation blocks), written out column by column: for the mode driving state k, the sine
// column is F e_k + decay e_k, the cosine column (which drives nothing) is -frequency e_k.
TEST(tracking_form, CouplingBlockIsFHdMinusGd) {
  const std::unique_ptr<Model> model = CreateModel("vanderpol");
  ReferenceExosystem ref;
  const double decay[2] = {0.1, 0.3}, freq[2] = {0.8, 2.0};
  ref.AddDampedSine(0, 0.3, decay[0], freq[0], 0.0, 0.0);
  ref.AddDampedSine(1, 0.2, decay[1], freq[1], 0.5, 0.0);
  TrackingForm form(*model, ref, Weights(*model, {1.0}), false, kAlpha);
  const Eigen::Vector2d x(-0.4, 0.9);
  form.Evaluate(x, Eigen::VectorXd::Zero(1));
  const Eigen::Matrix2d F = VanDerPolSdc(x, 1.0, 1.0);
  Eigen::MatrixXd expect(2, 4);
  for (int k = 0; k < 2; ++k) {
    const int s = 2 * k, c = s + 1;  // sine (drives state k) and cosine states of mode k
    const Eigen::Vector2d ek = Eigen::Vector2d::Unit(k);
    // (H_d F_d)(:, s) = e_k F_d(s, s) = -decay e_k; (H_d F_d)(:, c) = e_k F_d(s, c) = freq e_k.
    expect.col(s) = F.col(k) + decay[k] * ek;
    expect.col(c) = -freq[k] * ek;
  }
  EXPECT_LT((form.Aad() - expect).norm(), 1e-15) << form.Aad() << "\n vs \n" << expect;
  EXPECT_GT((form.Hd() * ref.Fd()).norm(), 1.0);  // G_d is not zero: the test means something
}

// Disturbance states: z = [z_d; d_hat], H_d = [H_d, 0], Aad = [F H_d - H_d F_d, b2],
// Ad = blkdiag(F_d - alpha I, -alpha I); the other blocks as without.
TEST(tracking_form, DisturbanceStatesExtendTheExosystem) {
  const std::unique_ptr<Model> model = CreateModel("vanderpol");
  const ReferenceExosystem ref = TwoStateReference();
  const std::vector<double> w = Weights(*model, {0.3, 0.7});
  TrackingForm plain(*model, ref, w, false, kAlpha);
  TrackingForm form(*model, ref, w, false, kAlpha, /*disturbance_states=*/true);
  ASSERT_EQ(form.nr(), 3);
  ASSERT_EQ(form.nd(), 4);
  EXPECT_TRUE(form.disturbance_states());
  EXPECT_FALSE(plain.disturbance_states());
  const Eigen::Vector2d x(0.7, -1.3);
  form.Evaluate(x, Eigen::VectorXd::Zero(1));
  plain.Evaluate(x, Eigen::VectorXd::Zero(1));
  const Eigen::Matrix2d F = VanDerPolSdc(x, 0.3, 1.0);
  Eigen::MatrixXd Hd = Eigen::MatrixXd::Zero(2, 4);
  Hd(0, 0) = 1;
  Hd(1, 1) = 1;
  Eigen::Matrix4d Fd = Eigen::Matrix4d::Zero();
  Fd.block(1, 1, 2, 2) << -0.1, 0.8, -0.8, -0.1;
  const Eigen::Vector2d b2(0, 1);
  Eigen::MatrixXd Aad(2, 4);
  Aad << F * Hd.leftCols(3) - Hd.leftCols(3) * Fd.topLeftCorner(3, 3), b2;
  EXPECT_EQ(form.Hd(), Hd);
  EXPECT_LT((form.Aad() - Aad).norm(), 1e-15);
  EXPECT_LT((form.Ad() - (Fd - kAlpha * Eigen::Matrix4d::Identity())).norm(), 1e-15);
  EXPECT_EQ(form.Ad()(3, 3), -kAlpha);
  EXPECT_EQ(form.Aa(), plain.Aa());
  EXPECT_EQ(form.B1a(), plain.B1a());
  EXPECT_EQ(form.B2a(), plain.B2a());
  EXPECT_EQ(form.Aad().leftCols(3), plain.Aad());
}

// With D = d_hat (w~ = 0) the extended form gives the ROV's error dynamics exactly:
// (Aa + alpha I) e + Aad [z_d; d_hat] + B1a u~ = [f(x) + b1 sat(u) + b2 w; u~] - H_d F_d z_d for
// d_hat = w0 + w (F(x) x = f(x) - b2 w0), input-augmented, saturated or not.
TEST(tracking_form, DisturbanceStatesErrorDynamicsWithTheTrueDisturbance) {
  const std::unique_ptr<Model> rov = CreateModel("rov");
  const InputBound bound = rov->input_bounds()[0];
  ReferenceExosystem ref;
  ref.AddSteps(2, -1.5, {{15.0, -1.0}});
  TrackingForm form(*rov, ref, Weights(*rov, {1.0}), /*augment_input=*/true, kAlpha, true);
  ASSERT_EQ(form.na(), 5);
  ASSERT_EQ(form.nd(), 1 + 2);
  Eigen::VectorXd w0(2);
  rov->ConstantDisturbance(w0);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> uni(-1, 1);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector4d x(uni(rng), 0.3 * uni(rng), -2 + uni(rng), 0.5 * uni(rng));
    const Eigen::VectorXd u = Eigen::VectorXd::Constant(1, 2 * bound.upper * uni(rng));
    const Eigen::VectorXd rate = Eigen::VectorXd::Constant(1, uni(rng));
    const Eigen::Vector2d w(0.05 * uni(rng), 0.05 * uni(rng));
    const Eigen::VectorXd zd = Eigen::VectorXd::Constant(1, -2 + uni(rng));
    form.Evaluate(x, u);
    Eigen::VectorXd f(4);
    Eigen::MatrixXd b1(4, 1), b2(4, 2);
    rov->Drift(x, f);
    rov->InputMatrix(x, b1);
    rov->DisturbanceMatrix(x, b2);
    Eigen::VectorXd xi_dot(5);
    xi_dot << f + b1 * Saturate(u(0), bound) + b2 * w, rate;
    const Eigen::VectorXd plant_minus_ref = xi_dot - form.Hd().leftCols(1) * (ref.Fd() * zd);
    Eigen::VectorXd xi(5), z(3);
    xi << x, u;
    z << zd, w0 + w;
    const Eigen::VectorXd e = xi - form.Hd() * z;
    const Eigen::VectorXd error_form = (form.Aa() + kAlpha * Eigen::MatrixXd::Identity(5, 5)) * e +
                                       form.Aad() * z + form.B1a() * rate;
    EXPECT_LT((error_form - plant_minus_ref).norm(), 1e-12 * (1 + plant_minus_ref.norm()))
        << "trial " << trial;
  }
}

}  // namespace
}  // namespace etsdre
