// The CAREX collection (Abels and Benner 1999, SLICOT working note 1999-14) as SLICOT BB01AD
// generates it: every example that needs no data file of the collection, with its verdict
// asserted, its solution compared with SLICOT SB02MD and with the collection's exact X where
// there is one. Examples 1.3-1.6, 2.9 and 4.4 read the collection's data files, which are not
// shipped here. Example 2.8 (Arnold and Laub 1984, Ex. 2) has Hamiltonian eigenvalues eps^2 / 2
// from the imaginary axis: solved by the rounding test of SchurRiccatiOptions::near_axis_margin.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "etsdre/synthesis/riccati/game_riccati.h"
#include "slicot.h"

namespace etsdre {
namespace {

struct Example {
  const char* id;
  int group, number;
  bool defaults;
  double parameter;
  const char* verdict;  ///< the status word SolveGameRiccati must return
};

/// The whole data-free collection with the default parameters, and the 2.8 variants.
const std::vector<Example>& Collection() {
  static const std::vector<Example> examples = {
      {"1.1", 1, 1, true, 0, "ok"},
      {"1.2", 1, 2, true, 0, "ok"},
      {"2.1", 2, 1, true, 0, "ok"},
      {"2.2", 2, 2, true, 0, "ok"},
      {"2.3", 2, 3, true, 0, "ok"},
      {"2.4", 2, 4, true, 0, "ok"},
      {"2.5", 2, 5, true, 0, "ok"},
      {"2.6", 2, 6, true, 0, "ok"},
      {"2.7", 2, 7, true, 0, "ok"},
      {"2.8", 2, 8, true, 0, "ok"},
      {"2.8-p1e-07", 2, 8, false, 1e-7, "ok"},
      {"2.8-p1e-08", 2, 8, false, 1e-8, "imaginary_axis"},
      {"2.8-p0", 2, 8, false, 0, "not_stabilizable"},
      {"3.1", 3, 1, true, 0, "ok"},
      {"3.2", 3, 2, true, 0, "ok"},
      {"4.1", 4, 1, true, 0, "ok"},
      {"4.2", 4, 2, true, 0, "ok"},
      {"4.3", 4, 3, true, 0, "ok"},
  };
  return examples;
}

GameRiccatiProblem Problem(const testing::CarexData& d) {
  GameRiccatiProblem p;
  p.A = d.A;
  p.B1 = d.B;
  p.B2 = Eigen::MatrixXd(d.A.rows(), 0);
  p.Q = d.Q;
  p.R = d.R;
  return p;
}

/// The relative residual of X as GameRiccatiSummary::residual_rel defines it.
double Residual(const GameRiccatiProblem& p, const Eigen::MatrixXd& X) {
  const Eigen::MatrixXd G = GameRiccatiG(p), lin = p.A.transpose() * X + X * p.A, quad = X * G * X;
  return (lin - quad + p.Q).norm() / (p.Q.norm() + lin.norm() + quad.norm());
}

double Rel(const Eigen::MatrixXd& P, const Eigen::MatrixXd& X) { return (P - X).norm() / X.norm(); }

/// The collection's verdicts. An ok P agrees with SB02MD's X (which solves every ok example with
/// INFO = 0; see 2.7 below) and with the exact X where the collection has one, to the accuracy two
/// backward stable solutions share: about u ||A_c||_F / (2 min |Re lambda(A_c)|), A_c = A - G P,
/// the inverse of the closed-loop Lyapunov operator (2.7 and 2.8 have closed loops near the axis).
TEST(carex, EveryVerdictAndSolution) {
  const double u = std::numeric_limits<double>::epsilon() / 2;
  for (const Example& e : Collection()) {
    SCOPED_TRACE(e.id);
    const testing::CarexData d = testing::Carex(e.group, e.number, e.defaults, e.parameter);
    ASSERT_EQ(d.info, 0);
    const GameRiccatiProblem p = Problem(d);
    Eigen::MatrixXd P, X;
    const GameRiccatiSummary s = SolveGameRiccati(p, {}, &P);
    EXPECT_STREQ(ToString(s.status), e.verdict) << s.message;
    if (!s.ok()) {
      std::printf("CAREX %-11s n = %3ld  %-16s axis_margin %.3g\n", e.id, long(p.A.rows()),
                  ToString(s.status), s.axis_margin);
      continue;
    }
    EXPECT_LE(s.residual_rel, 1e-8);
    const Eigen::MatrixXd Ac = p.A - GameRiccatiG(p) * P;
    const Eigen::VectorXcd eig = Eigen::EigenSolver<Eigen::MatrixXd>(Ac, false).eigenvalues();
    const double sep = 2 * eig.real().cwiseAbs().minCoeff();
    const double agree = std::max(1e-6, 100 * u * Ac.norm() / sep);
    testing::SlicotCare slicot(static_cast<int>(p.A.rows()));
    ASSERT_EQ(slicot.Solve(p.A, GameRiccatiG(p), p.Q, &X), 0);
    std::printf(
        "CAREX %-11s n = %3ld  %-16s residual_rel %.2e  axis_margin %.3g  |P - X_SB02MD| / |X| "
        "%.2e (bound %.1e)  |P - X_exact| / |X| %.2e\n",
        e.id, long(p.A.rows()), ToString(s.status), s.residual_rel, s.axis_margin, Rel(P, X), agree,
        d.X.size() ? Rel(P, d.X) : NAN);
    if (d.X.size()) EXPECT_LE(Rel(P, d.X), agree);
    // 2.7 (entries up to 1e6) SB02MD solves less accurately than the balanced Hamiltonian: where
    // P and X disagree, X must be the one with the large residual.
    const double slicot_residual = Residual(p, X);
    std::printf("      SB02MD residual_rel %.2e\n", slicot_residual);
    if (Rel(P, X) > agree) {
      EXPECT_GT(slicot_residual, 1e-12);
      EXPECT_LT(s.residual_rel, 1e-3 * slicot_residual);
    }
  }
}

/// 2.8 and 2.8 with eps = 1e-7: solved to a relative residual <= 1e-12 with a stable closed
/// loop, the margin reported and the warning in the message; with near_axis_margin = +inf (the
/// tolerance alone) both are refused as imaginary_axis.
TEST(carex, Example28SolvedNearTheAxis) {
  for (const double eps : {1e-6, 1e-7}) {
    SCOPED_TRACE(eps);
    const GameRiccatiProblem p = Problem(testing::Carex(2, 8, false, eps));
    Eigen::MatrixXd P;
    const GameRiccatiSummary s = SolveGameRiccati(p, {}, &P);
    ASSERT_TRUE(s.ok()) << s.message;
    EXPECT_LE(s.residual_rel, 1e-12);
    EXPECT_GT(s.axis_margin, 4);
    EXPECT_EQ(s.message.rfind("ok; warning:", 0), 0u) << s.message;
    EXPECT_LT(s.max_real_closed_loop, 0);
    // The closed-loop eigenvalues near +-i are -eps^2 / 2 (to first order) from the axis.
    EXPECT_NEAR(s.max_real_closed_loop, -eps * eps / 2, 0.05 * eps * eps);
    SchurRiccatiOptions tolerance_only;
    tolerance_only.near_axis_margin = std::numeric_limits<double>::infinity();
    const GameRiccatiSummary refused = SolveGameRiccati(p, tolerance_only, &P);
    EXPECT_EQ(refused.status, RiccatiStatus::kImaginaryAxis) << refused.message;
    EXPECT_TRUE(std::isnan(refused.axis_margin));
  }
}

/// A problem with no eigenvalue near the axis never runs the test: axis_margin stays NaN and the
/// solve is bit for bit the one with the test disabled.
TEST(carex, FarFromTheAxisUntouched) {
  const GameRiccatiProblem p = Problem(testing::Carex(3, 1));
  SchurRiccatiOptions off;
  off.near_axis_margin = std::numeric_limits<double>::infinity();
  Eigen::MatrixXd P, P_off;
  const GameRiccatiSummary s = SolveGameRiccati(p, {}, &P);
  SolveGameRiccati(p, off, &P_off);
  ASSERT_TRUE(s.ok());
  EXPECT_TRUE(std::isnan(s.axis_margin));
  EXPECT_EQ(s.message, "ok");
  EXPECT_EQ((P - P_off).cwiseAbs().maxCoeff(), 0.0);
}

TEST(carex, NearAxisMarginBelowOneIsInvalid) {
  SchurRiccatiOptions o;
  o.near_axis_margin = 0.5;
  std::string error;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_EQ(error, "near_axis_margin must be >= 1");
}

}  // namespace
}  // namespace etsdre
