// Tests of synthesis/riccati/gamma_star.h against closed forms and the structured/full agreement.
#include "etsdre/synthesis/riccati/gamma_star.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "riccati_test_problems.h"

namespace etsdre {
namespace {

// Scalar xdot = a x + b1 u + b2 d, q > 0: with g = b1^2 / r - b2^2 / gamma^2 the ARE is
// g p^2 - 2 a p - q = 0 with roots p = (a +- s) / g, s = sqrt(a^2 + g q), and the closed loop of
// the root (a + s) / g is a - g p = -s. Hence:
//   g > 0: s > |a|, p = (a + s) / g > 0 stabilizing: admissible.
//   g = 0: p = -q / (2a), closed loop a: admissible iff a < 0.
//   g < 0: stabilizing needs s real and > 0, i.e. |g| < a^2 / q; then p = -(a + s) / |g| > 0
//          iff a + s < 0 iff a < 0 (s < |a|). For a >= 0 the stabilizing root is < 0 (indefinite).
// So gamma* = |b2| sqrt(r) / |b1| for a >= 0, but gamma* = |b2| / sqrt(b1^2 / r + a^2 / q) for
// a < 0 (a stable plant attenuates even without control: b1 = 0 gives the H-inf norm
// sqrt(q) |b2| / |a| of sqrt(q) b2 / (s - a)). "gamma* = |b2| sqrt(r) / |b1| for any a" is wrong
// for a < 0.
double ScalarGammaStar(double a, double b1, double b2, double q, double r) {
  const double am = std::min(a, 0.0);
  return std::abs(b2) / std::sqrt(b1 * b1 / r + am * am / q);
}

TEST(gamma_star, ScalarClosedForm) {
  struct Case {
    double a, b1, b2, q, r;
  };
  const Case cases[] = {
      {1, 1, 1, 1, 1}, {0.5, 2, 1, 3, 0.5}, {0, 1, 3, 1, 2}, {-1, 1, 2, 1, 1}, {-3, 0.5, 1, 2, 4}};
  GammaStarOptions go;
  go.relative_tolerance = 1e-7;
  for (const Case& c : cases) {
    const double expected = ScalarGammaStar(c.a, c.b1, c.b2, c.q, c.r);
    const GammaStarResult g =
        FindGammaStar(testing::ScalarProblem(c.a, c.b1, c.b2, c.q, c.r), go, {});
    ASSERT_TRUE(g.found) << g.message;
    EXPECT_NEAR(g.gamma_star, expected, 2e-7 * expected) << "a = " << c.a;
    EXPECT_GE(g.gamma_star, expected * (1 - 1e-12));  // the admissible end of the bracket
  }
  // For a < 0 the formula |b2| sqrt(r) / |b1| would be too large: check an admissible gamma
  // below it directly.
  GameRiccatiProblem p = testing::ScalarProblem(-1, 1, 2, 1, 1);
  p.gamma = 1.5;  // |b2| sqrt(r) / |b1| = 2 > 1.5 > gamma* = 2 / sqrt(2) = 1.414
  Eigen::MatrixXd P;
  EXPECT_TRUE(SolveGameRiccati(p, {}, &P).ok());
}

// The bracket (gamma_lower, gamma_star] holds the closed-form gamma* and is as narrow as the
// tolerance; the progress callback sees every solve once, in order, and its "remaining" count
// reaches 0 at the last one and never undercounts: solves + remaining never exceeds the total.
TEST(gamma_star, BracketAndProgress) {
  GammaStarOptions go;
  go.relative_tolerance = 1e-6;
  for (const double hint : {0.0, 3.0}) {
    SCOPED_TRACE(hint);
    const double expected = ScalarGammaStar(1, 1, 2, 1, 1);  // 2
    std::vector<int> solves, remaining;
    const GammaStarResult g = FindGammaStar(testing::ScalarProblem(1, 1, 2, 1, 1), go, {}, hint,
                                            [&](int s, double lo, double hi, int left) {
                                              EXPECT_LT(lo, hi);
                                              solves.push_back(s);
                                              remaining.push_back(left);
                                            });
    ASSERT_TRUE(g.found) << g.message;
    EXPECT_LT(g.gamma_lower, expected);
    EXPECT_GE(g.gamma_star, expected * (1 - 1e-12));
    EXPECT_LE(g.gamma_star / g.gamma_lower, 1 + go.relative_tolerance);
    ASSERT_FALSE(solves.empty());
    EXPECT_EQ(solves.back(), g.solves);
    EXPECT_EQ(remaining.back(), 0);
    for (size_t i = 1; i < solves.size(); ++i) EXPECT_GE(solves[i], solves[i - 1]);
    for (size_t i = 0; i < solves.size(); ++i)
      if (remaining[i] > 0) EXPECT_GE(g.solves, solves[i] + remaining[i] - 1);
  }
}

TEST(gamma_star, HintGivesTheSameValueWithFewerSolves) {
  GammaStarOptions go;
  go.relative_tolerance = 1e-4;
  for (int n : {3, 6, 10}) {
    SCOPED_TRACE(n);
    const GameRiccatiProblem p = testing::RandomProblem(n, 2, 2, 500 + n);
    const GammaStarResult cold = FindGammaStar(p, go, {});
    ASSERT_TRUE(cold.found) << cold.message;
    for (double factor : {1.0, 1.01, 0.97, 3.0, 0.2}) {
      const GammaStarResult warm = FindGammaStar(p, go, {}, factor * cold.gamma_star);
      ASSERT_TRUE(warm.found) << warm.message;
      EXPECT_NEAR(warm.gamma_star, cold.gamma_star, 2 * go.relative_tolerance * cold.gamma_star);
      if (factor == 1.01) {
        EXPECT_LT(warm.solves, cold.solves) << warm.solves << " " << cold.solves;
      }
    }
  }
}

TEST(gamma_star, StructuredAgreesWithFull) {
  const testing::TrackingProblem t = testing::RovLikeProblem(3);
  GammaStarOptions go;
  go.relative_tolerance = 1e-5;
  const GammaStarResult s = FindGammaStar(t.Aa, t.Aad, t.Ad, t.B1a, t.B2a, t.Qa, t.R, go, {});
  const GammaStarResult f = FindGammaStar(t.Full(), go, {});
  ASSERT_TRUE(s.found) << s.message;
  ASSERT_TRUE(f.found) << f.message;
  EXPECT_NEAR(s.gamma_star, f.gamma_star, 3e-5 * f.gamma_star);
  const GammaStarResult h =
      FindGammaStar(t.Aa, t.Aad, t.Ad, t.B1a, t.B2a, t.Qa, t.R, go, {}, 1.02 * s.gamma_star);
  EXPECT_NEAR(h.gamma_star, s.gamma_star, 3e-5 * s.gamma_star);
  EXPECT_LT(h.solves, s.solves);
}

TEST(gamma_star, EdgeCases) {
  // No B2: every gamma works.
  GameRiccatiProblem p = testing::RandomProblem(4, 1, 0, 1);
  GammaStarResult g = FindGammaStar(p, {}, {});
  EXPECT_TRUE(g.found);
  EXPECT_EQ(g.gamma_star, 0.0);
  // Not stabilizable: no gamma works.
  p = testing::ScalarProblem(1, 0, 1, 1, 1);
  g = FindGammaStar(p, {}, {});
  EXPECT_FALSE(g.found);
  EXPECT_NE(g.message.find("no admissible gamma"), std::string::npos) << g.message;
  // Invalid options.
  GammaStarOptions bad;
  bad.gamma_min = 10;
  bad.gamma_max = 1;
  g = FindGammaStar(testing::ScalarProblem(1, 1, 1, 1, 1), bad, {});
  EXPECT_FALSE(g.found);
  EXPECT_NE(g.message.find("gamma_min"), std::string::npos);
  // Admissible down to gamma_min: a tiny disturbance gain.
  g = FindGammaStar(testing::ScalarProblem(1, 1, 1e-9, 1, 1), {}, {});
  EXPECT_TRUE(g.found);
  EXPECT_EQ(g.gamma_star, GammaStarOptions{}.gamma_min);
}

}  // namespace
}  // namespace etsdre
