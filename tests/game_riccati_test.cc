// Tests of synthesis/riccati/game_riccati.h: random LQR and game problems (residual, symmetry,
// Hurwitz, P >= 0, checked independently of the library), closed forms, every failure status,
// Newton.
#include "etsdre/synthesis/riccati/game_riccati.h"

#include <gtest/gtest.h>

#include <cmath>

#include "etsdre/synthesis/riccati/gamma_star.h"
#include "riccati_test_problems.h"

namespace etsdre {
namespace {

using testing::ClosedLoop;
using testing::IndependentResidual;
using testing::MaxRealEig;
using testing::RandomProblem;

void ExpectAdmissible(const GameRiccatiProblem& p, const Eigen::MatrixXd& P,
                      const GameRiccatiSummary& s) {
  ASSERT_TRUE(s.ok()) << s.BriefReport();
  EXPECT_LE(IndependentResidual(p, P), 1e-10);
  EXPECT_LE(s.residual_rel, 1e-10);
  EXPECT_EQ((P - P.transpose()).norm(), 0.0);
  EXPECT_LT(MaxRealEig(ClosedLoop(p, P)), 0.0);
  EXPECT_NEAR(s.max_real_closed_loop, MaxRealEig(ClosedLoop(p, P)), 1e-8 * (1 + P.norm()));
  const double lmin = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(P).eigenvalues()(0);
  EXPECT_GE(lmin, -1e-10 * P.norm());
  EXPECT_NEAR(s.min_eig_P, lmin, 1e-9 * P.norm());
}

TEST(game_riccati, RandomLqrUpTo30States) {
  for (int n = 1; n <= 30; ++n) {
    SCOPED_TRACE(n);
    GameRiccatiProblem p = RandomProblem(n, 1 + n / 4, 0, 1000 + n);
    Eigen::MatrixXd P;
    const GameRiccatiSummary s = SolveGameRiccati(p, {}, &P);
    ExpectAdmissible(p, P, s);
    EXPECT_EQ(s.method, RiccatiMethod::kSchur);
  }
}

TEST(game_riccati, RandomGameUpTo30StatesAboveGammaStar) {
  for (int n = 1; n <= 30; ++n) {
    SCOPED_TRACE(n);
    GameRiccatiProblem p = RandomProblem(n, 1 + n / 4, 1 + n % 2, 2000 + n);
    GammaStarOptions go;
    go.relative_tolerance = 1e-2;
    const GammaStarResult g = FindGammaStar(p, go, {});
    ASSERT_TRUE(g.found) << g.message;
    p.gamma = 2.0 * g.gamma_star;  // comfortably above gamma*
    Eigen::MatrixXd P;
    ExpectAdmissible(p, P, SolveGameRiccati(p, {}, &P));
  }
}

/// Scalar: g = b1^2 / r - b2^2 / gamma^2, g p^2 - 2 a p - q = 0, stabilizing p = (a + s) / g with
/// s = sqrt(a^2 + g q) (closed loop a - g p = -s); g = 0: p = -q / (2 a).
double ScalarStabilizingP(double a, double b1, double b2, double q, double r, double gamma) {
  const double g = b1 * b1 / r - b2 * b2 / (gamma * gamma);
  if (g == 0) return -q / (2 * a);
  return (a + std::sqrt(a * a + g * q)) / g;
}

TEST(game_riccati, ScalarClosedForm) {
  struct Case {
    double a, b1, b2, q, r, gamma;
  };
  const Case cases[] = {{1, 1, 0, 1, 1, INFINITY},
                        {-2, 0.5, 0, 3, 2, INFINITY},
                        {1, 1, 1, 1, 1, 3},
                        {0.3, 2, 1, 5, 0.5, 1.5},
                        {-1, 1, 2, 1, 1, 1.5},  // g < 0 but a < 0: admissible (see
                                                // gamma_star)
                        {0, 1, 1, 2, 1, 2}};
  for (const Case& c : cases) {
    const GameRiccatiProblem p = testing::ScalarProblem(c.a, c.b1, c.b2, c.q, c.r, c.gamma);
    Eigen::MatrixXd P;
    const GameRiccatiSummary s = SolveGameRiccati(p, {}, &P);
    ASSERT_TRUE(s.ok()) << s.BriefReport();
    const double expected = ScalarStabilizingP(c.a, c.b1, c.b2, c.q, c.r, c.gamma);
    EXPECT_NEAR(P(0, 0), expected, 1e-13 * std::abs(expected)) << c.a << " " << c.gamma;
  }
}

TEST(game_riccati, DiagonalClosedForm) {
  // Decoupled scalar equations: A = diag(a), B1 = I, R = diag(r), Q = diag(q), no B2.
  const Eigen::Vector4d a(1, -1, 0.5, 3), r(1, 2, 0.1, 4), q(2, 1, 1, 0.5);
  GameRiccatiProblem p;
  p.A = a.asDiagonal();
  p.B1 = Eigen::MatrixXd::Identity(4, 4);
  p.R = r.asDiagonal();
  p.Q = q.asDiagonal();
  Eigen::MatrixXd P;
  const GameRiccatiSummary s = SolveGameRiccati(p, {}, &P);
  ASSERT_TRUE(s.ok()) << s.BriefReport();
  for (int i = 0; i < 4; ++i) {
    const double expected = ScalarStabilizingP(a(i), 1, 0, q(i), r(i), INFINITY);
    EXPECT_NEAR(P(i, i), expected, 1e-13 * expected);
    for (int j = 0; j < 4; ++j) {
      if (j != i) {
        EXPECT_NEAR(P(i, j), 0.0, 1e-14);
      }
    }
  }
}

// a = b1 = b2 = q = r = 1 (unstable plant). g = 1 - 1/gamma^2 and s^2 = a^2 + g q = 2 - 1/gamma^2.
//   gamma = 0.8: g = -0.5625 < 0, s^2 = 0.4375 > 0: real Hamiltonian eigenvalues +-0.661, the
//     stabilizing root p = (a + s) / g = (1 + 0.661) / (-0.5625) = -2.953 < 0: "indefinite".
//   gamma = 0.5: g = -3, s^2 = -2 < 0: Hamiltonian eigenvalues +-i sqrt(2): "imaginary_axis".
TEST(game_riccati, GammaTooSmallIsIndefiniteOrImaginaryAxis) {
  Eigen::MatrixXd P;
  const GameRiccatiSummary s1 =
      SolveGameRiccati(testing::ScalarProblem(1, 1, 1, 1, 1, 0.8), {}, &P);
  EXPECT_EQ(s1.status, RiccatiStatus::kIndefinite) << s1.BriefReport();
  ASSERT_EQ(P.size(), 1);  // the rejected candidate, for diagnosis
  EXPECT_NEAR(P(0, 0), ScalarStabilizingP(1, 1, 1, 1, 1, 0.8), 1e-12);
  EXPECT_NEAR(s1.min_eig_P, -2.953, 1e-3);
  const GameRiccatiSummary s2 =
      SolveGameRiccati(testing::ScalarProblem(1, 1, 1, 1, 1, 0.5), {}, &P);
  EXPECT_EQ(s2.status, RiccatiStatus::kImaginaryAxis) << s2.BriefReport();
  EXPECT_FALSE(s2.ok());
}

TEST(game_riccati, NotStabilizable) {
  GameRiccatiProblem p;
  p.A = Eigen::Vector2d(1, -1).asDiagonal();  // mode +1 not reached by B1
  p.B1 = Eigen::Vector2d(0, 1);
  p.Q = Eigen::MatrixXd::Identity(2, 2);
  p.R = Eigen::MatrixXd::Identity(1, 1);
  Eigen::MatrixXd P;
  GameRiccatiSummary s = SolveGameRiccati(p, {}, &P);
  EXPECT_EQ(s.status, RiccatiStatus::kNotStabilizable) << s.BriefReport();
  EXPECT_NE(s.message.find("lambda = 1"), std::string::npos) << s.message;
  // The uncontrollable mode on the axis (A = diag(0, -1)): Hamiltonian eigenvalue 0.
  p.A(0, 0) = 0;
  s = SolveGameRiccati(p, {}, &P);
  EXPECT_TRUE(s.status == RiccatiStatus::kNotStabilizable ||
              s.status == RiccatiStatus::kImaginaryAxis)
      << s.BriefReport();
  // Unobserved unstable uncontrollable mode (Q = 0 on it): still not stabilizable.
  p.A(0, 0) = 2;
  p.Q(0, 0) = 0;
  s = SolveGameRiccati(p, {}, &P);
  EXPECT_EQ(s.status, RiccatiStatus::kNotStabilizable) << s.BriefReport();
}

TEST(game_riccati, InvalidInputNamesTheKey) {
  const GameRiccatiProblem good = RandomProblem(3, 1, 1, 7);
  struct Case {
    const char* expect;
    void (*spoil)(GameRiccatiProblem&);
  };
  const Case cases[] = {
      {"key 'Q': expected a symmetric matrix", [](GameRiccatiProblem& p) { p.Q(0, 1) += 1; }},
      {"key 'R': expected a positive definite", [](GameRiccatiProblem& p) { p.R(0, 0) = -1; }},
      {"key 'B1': expected a 3 x m", [](GameRiccatiProblem& p) { p.B1.resize(2, 1); }},
      {"key 'A': expected a non-empty square", [](GameRiccatiProblem& p) { p.A.resize(3, 2); }},
      {"key 'Q': expected a 3 x 3", [](GameRiccatiProblem& p) { p.Q.resize(2, 2); }},
      {"key 'B2': expected a 3 x 1", [](GameRiccatiProblem& p) { p.B2.resize(2, 1); }},
      {"key 'A': expected finite numbers", [](GameRiccatiProblem& p) { p.A(1, 1) = NAN; }},
      {"key 'gamma': expected a number > 0", [](GameRiccatiProblem& p) { p.gamma = -1; }},
  };
  for (const Case& c : cases) {
    GameRiccatiProblem p = good;
    c.spoil(p);
    Eigen::MatrixXd P;
    const GameRiccatiSummary s = SolveGameRiccati(p, {}, &P);
    EXPECT_EQ(s.status, RiccatiStatus::kInvalidInput);
    EXPECT_NE(s.message.find(c.expect), std::string::npos) << s.message;
    EXPECT_EQ(P.size(), 0);
  }
  GameRiccatiOptions bad;
  bad.max_residual_rel = 0;
  std::string error;
  EXPECT_FALSE(bad.IsValid(&error));
  EXPECT_NE(error.find("max_residual_rel"), std::string::npos);
  Eigen::MatrixXd P;
  EXPECT_EQ(SolveGameRiccati(good, bad, &P).status, RiccatiStatus::kInvalidInput);
  EXPECT_TRUE(GameRiccatiOptions{}.IsValid(&error));
  for (const double tol : {0.0, 1.0, double(NAN)}) {
    GameRiccatiOptions o;
    o.linear_equation.single_precision_tolerance = tol;
    EXPECT_FALSE(o.IsValid(&error)) << tol;
    EXPECT_NE(error.find("single_precision_tolerance"), std::string::npos) << error;
  }
}

TEST(game_riccati, StatusWords) {
  EXPECT_STREQ(ToString(RiccatiStatus::kOk), "ok");
  EXPECT_STREQ(ToString(RiccatiStatus::kImaginaryAxis), "imaginary_axis");
  EXPECT_STREQ(ToString(RiccatiStatus::kResidualTooLarge), "residual_too_large");
  EXPECT_STREQ(ToString(RiccatiMethod::kStructured), "structured");
}

TEST(game_riccati, NewtonFromNearbyP0ConvergesInFewIterations) {
  for (int n : {2, 5, 9, 15}) {
    SCOPED_TRACE(n);
    GameRiccatiProblem p = RandomProblem(n, 2, 1, 3000 + n);
    p.gamma = 2.0 * FindGammaStar(p, {}, {}).gamma_star;
    Eigen::MatrixXd P0, P, Pref;
    ASSERT_TRUE(SolveGameRiccati(p, {}, &P0).ok());
    std::mt19937_64 rng(n);
    p.A += testing::Uniform(n, n, rng, 1e-3);  // the next sample
    const GameRiccatiSummary s = SolveGameRiccatiNewton(p, P0, {}, &P);
    ExpectAdmissible(p, P, s);
    EXPECT_EQ(s.method, RiccatiMethod::kNewton);
    EXPECT_FALSE(s.fell_back);
    EXPECT_LE(s.iterations, 4);
    ASSERT_TRUE(SolveGameRiccati(p, {}, &Pref).ok());
    EXPECT_LE((P - Pref).norm(), 1e-9 * Pref.norm());
  }
}

TEST(game_riccati, NewtonFromBadP0FallsBackToSchur) {
  GameRiccatiProblem p = RandomProblem(6, 2, 0, 77);
  Eigen::MatrixXd Pstab, Panti, P;
  ASSERT_TRUE(SolveGameRiccati(p, {}, &Pstab).ok());
  // The anti-stabilizing solution: P = -X with X stabilizing for -A (then A - G P = -(-A - G X)
  // is anti-Hurwitz). It is a fixed point of Newton, so Newton "converges" to it.
  GameRiccatiProblem minus = p;
  minus.A = -p.A;
  Eigen::MatrixXd X;
  ASSERT_TRUE(SolveGameRiccati(minus, {}, &X).ok());
  Panti = -X;
  const GameRiccatiSummary s = SolveGameRiccatiNewton(p, Panti, {}, &P);
  ExpectAdmissible(p, P, s);
  EXPECT_TRUE(s.fell_back);
  EXPECT_EQ(s.method, RiccatiMethod::kSchur);
  EXPECT_NE(s.message.find("Newton from P0 failed"), std::string::npos) << s.message;
  EXPECT_NE(s.message.find("not stabilizing"), std::string::npos) << s.message;
  EXPECT_LE((P - Pstab).norm(), 1e-10 * Pstab.norm());
  // Without fallback the failure is reported, not hidden.
  GameRiccatiOptions o;
  o.newton_fallback_to_schur = false;
  const GameRiccatiSummary s2 = SolveGameRiccatiNewton(p, Panti, o, &P);
  EXPECT_FALSE(s2.ok());
  EXPECT_NE(s2.message.find("fallback to Schur disabled"), std::string::npos) << s2.message;
  // A non-finite P0 and an empty one also end on the Schur path.
  Eigen::MatrixXd Pnan = Pstab;
  Pnan(0, 0) = NAN;
  EXPECT_TRUE(SolveGameRiccatiNewton(p, Pnan, {}, &P).fell_back);
  const GameRiccatiSummary s3 = SolveGameRiccatiNewton(p, Eigen::MatrixXd(), {}, &P);
  EXPECT_TRUE(s3.ok());
  EXPECT_FALSE(s3.fell_back);
  EXPECT_EQ(SolveGameRiccatiNewton(p, Eigen::MatrixXd::Zero(2, 2), {}, &P).status,
            RiccatiStatus::kInvalidInput);
}

TEST(game_riccati, ResidualTooLargeIsReported) {
  GameRiccatiProblem p = RandomProblem(5, 1, 0, 5);
  GameRiccatiOptions o;
  o.max_residual_rel = 1e-300;
  Eigen::MatrixXd P;
  const GameRiccatiSummary s = SolveGameRiccati(p, o, &P);
  EXPECT_EQ(s.status, RiccatiStatus::kResidualTooLarge);
  EXPECT_NE(s.message.find("exceeds max_residual_rel"), std::string::npos);
}

TEST(game_riccati, BriefReportMentionsStatusAndMethod) {
  GameRiccatiProblem p = RandomProblem(3, 1, 0, 9);
  Eigen::MatrixXd P;
  const std::string r = SolveGameRiccati(p, {}, &P).BriefReport();
  EXPECT_NE(r.find("ok (schur)"), std::string::npos) << r;
}

}  // namespace
}  // namespace etsdre
