// The event trigger (11)-(12): the block formula used per sample equals the paper's full
// quadratic form [X; E]^T Psi [X; E] on the (na + nd)-state X, and behaves as derived.
#include "etsdre/synthesis/control/event_trigger.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>

#include "test_utilities.h"

namespace etsdre {
namespace {

using etsdre::testing::RandomMatrix;
using etsdre::testing::RandomSpd;

struct Case {
  int na = 5, nd = 2, m = 1, q = 2;
  Eigen::MatrixXd P, P11, P12, B1a, B2a, Qa, R, B1, B2, Qt, K;
  Eigen::VectorXd e, zd;
};

Case MakeCase(std::uint64_t seed, int m = 1) {
  Case c;
  c.m = m;
  const int N = c.na + c.nd;
  c.P = RandomSpd(N, seed);
  c.P11 = c.P.topLeftCorner(c.na, c.na);
  c.P12 = c.P.topRightCorner(c.na, c.nd);
  c.B1a = RandomMatrix(c.na, m, seed + 1);
  c.B2a = RandomMatrix(c.na, c.q, seed + 2);
  c.Qa = RandomSpd(c.na, seed + 3);
  c.R = RandomSpd(m, seed + 4);
  c.B1 = Eigen::MatrixXd::Zero(N, m);
  c.B1.topRows(c.na) = c.B1a;
  c.B2 = Eigen::MatrixXd::Zero(N, c.q);
  c.B2.topRows(c.na) = c.B2a;
  c.Qt = Eigen::MatrixXd::Zero(N, N);
  c.Qt.topLeftCorner(c.na, c.na) = c.Qa;
  c.K = c.R.llt().solve(c.B1.transpose() * c.P);
  c.e = RandomMatrix(c.na, 1, seed + 5);
  c.zd = RandomMatrix(c.nd, 1, seed + 6);
  return c;
}

double FullEta(const Case& c, double sigma, double gamma, double alpha, double t,
               const Eigen::VectorXd& u_held) {
  const int N = c.na + c.nd;
  Eigen::VectorXd Xu(N);
  Xu << c.e, c.zd;
  const Eigen::VectorXd X = std::exp(-alpha * t) * Xu;
  const Eigen::VectorXd Uh = std::exp(-alpha * t) * u_held;
  // E = B1 K X - B1 K(t_k) X(t_k), with -K(t_k) X(t_k) = U applied = Uh.
  const Eigen::VectorXd E = c.B1 * (c.K * X) + c.B1 * Uh;
  Eigen::MatrixXd Psi = Eigen::MatrixXd::Zero(2 * N, 2 * N);
  Psi.topLeftCorner(N, N) = (sigma - 1) * (c.Qt + c.K.transpose() * c.R * c.K -
                                           c.P * c.B2 * c.B2.transpose() * c.P / (gamma * gamma));
  Psi.topRightCorner(N, N) = c.P;
  Psi.bottomLeftCorner(N, N) = c.P.transpose();
  Eigen::VectorXd XE(2 * N);
  XE << X, E;
  return XE.dot(Psi * XE);
}

double BlockEta(const Case& c, double sigma, double gamma, double alpha, double t,
                const Eigen::VectorXd& u_held, EventTrigger* trig) {
  Eigen::VectorXd zvec = c.zd;
  Eigen::VectorXd xu(c.na + c.nd);
  xu << c.e, c.zd;
  const Eigen::VectorXd ucand = -c.K * xu;
  TriggerInputs in;
  in.sigma = sigma;
  in.gamma = gamma;
  in.discount = std::exp(-2 * alpha * t);
  in.e = &c.e;
  in.zd = &zvec;
  in.P11 = &c.P11;
  in.P12 = &c.P12;
  in.B1a = &c.B1a;
  in.B2a = &c.B2a;
  in.Qa = &c.Qa;
  in.R = &c.R;
  in.u_candidate = &ucand;
  in.u_held = &u_held;
  return trig->Eta(in);
}

TEST(event_trigger, BlockFormulaEqualsPaperQuadraticForm) {
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    for (int m : {1, 2}) {
      const Case c = MakeCase(seed * 31, m);
      EventTrigger trig(c.na, c.m, c.q);
      const Eigen::VectorXd held = RandomMatrix(m, 1, seed + 99);
      for (double sigma : {1.0, 0.9, 0.35}) {
        for (double t : {0.0, 17.3}) {
          const double full = FullEta(c, sigma, 2.5, 1e-2, t, held);
          const double block = BlockEta(c, sigma, 2.5, 1e-2, t, held, &trig);
          EXPECT_NEAR(block, full, 1e-11 * (1 + std::abs(full))) << "seed " << seed;
        }
      }
    }
  }
}

// Holding exactly the candidate gives E = 0, so eta = (sigma - 1) X^T M X <= 0 when
// M = Qt + K^T R K - gamma^-2 P B2 B2^T P >= 0 (large gamma): no transmission.
TEST(event_trigger, NoTransmissionWhenHeldEqualsCandidate) {
  const Case c = MakeCase(7);
  EventTrigger trig(c.na, c.m, c.q);
  Eigen::VectorXd xu(c.na + c.nd);
  xu << c.e, c.zd;
  const Eigen::VectorXd ucand = -c.K * xu;
  const double eta = BlockEta(c, 0.35, 1e6, 0.0, 0.0, ucand, &trig);
  EXPECT_LT(eta, 0.0);
  EXPECT_GT(trig.last_decrease(), 0.0);
  EXPECT_NEAR(eta, (0.35 - 1) * trig.last_decrease(), 1e-12 * trig.last_decrease());
}

// sigma = 1: eta = 2 X^T P E = 2 u_c R (u_c - u_h) for one input (B1^T P X = R K X).
// So sigma = 1 does NOT transmit at every sample: only when u_c (u_c - u_h) >= 0.
TEST(event_trigger, SigmaOneIsNotPeriodic) {
  const Case c = MakeCase(11);
  EventTrigger trig(c.na, c.m, c.q);
  Eigen::VectorXd xu(c.na + c.nd);
  xu << c.e, c.zd;
  const double uc = (-c.K * xu)(0);
  Eigen::VectorXd held(1);
  held(0) = 0.5 * uc;  // |held| < |uc|, same sign: transmit
  EXPECT_GT(BlockEta(c, 1.0, 3.0, 0.0, 0.0, held, &trig), 0.0);
  held(0) = 2.0 * uc;  // overshooting hold: no transmission although held != candidate
  const double eta = BlockEta(c, 1.0, 3.0, 0.0, 0.0, held, &trig);
  EXPECT_LT(eta, 0.0);
  EXPECT_NEAR(eta, 2 * uc * c.R(0, 0) * (uc - held(0)), 1e-10 * std::abs(eta));
}

}  // namespace
}  // namespace etsdre
