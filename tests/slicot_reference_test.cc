// Agreement of SolveGameRiccati with SLICOT SB02MD (an independent Fortran implementation of
// Laub's Schur method) on seeded random LQR and game equations, G given directly.
#include <gtest/gtest.h>

#include "etsdre/synthesis/riccati/game_riccati.h"
#include "etsdre/synthesis/riccati/gamma_star.h"
#include "riccati_test_problems.h"
#include "slicot.h"

namespace etsdre {
namespace {

void ExpectAgreement(const GameRiccatiProblem& p) {
  Eigen::MatrixXd P, X;
  const GameRiccatiSummary s = SolveGameRiccati(p, {}, &P);
  ASSERT_TRUE(s.ok()) << s.BriefReport();
  const int n = static_cast<int>(p.A.rows());
  testing::SlicotCare slicot(n);
  ASSERT_EQ(slicot.Solve(p.A, GameRiccatiG(p), p.Q, &X), 0);
  EXPECT_LE((P - X).norm() / X.norm(), 1e-8);
}

TEST(slicot_reference, RandomLqr) {
  for (int n = 1; n <= 25; ++n) {
    SCOPED_TRACE(n);
    ExpectAgreement(testing::RandomProblem(n, 1 + n / 4, 0, 4000 + n));
  }
}

TEST(slicot_reference, RandomGame) {
  GammaStarOptions go;
  go.relative_tolerance = 1e-2;
  for (int n = 1; n <= 25; ++n) {
    SCOPED_TRACE(n);
    GameRiccatiProblem p = testing::RandomProblem(n, 1 + n / 4, 2, 5000 + n);
    const GammaStarResult g = FindGammaStar(p, go, {});
    ASSERT_TRUE(g.found) << g.message;
    p.gamma = 1.5 * g.gamma_star;
    ExpectAgreement(p);
  }
}

TEST(slicot_reference, RovLikeFullEquation) {
  for (double gamma : {double(INFINITY), 30.0})
    ExpectAgreement(testing::RovLikeProblem(1, gamma).Full());
}

}  // namespace
}  // namespace etsdre
