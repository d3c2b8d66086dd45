// The CAREX collection (Abels and Benner 1999, SLICOT working note 1999-14) as SLICOT BB01AD
// generates it: every example that needs no data file of the collection, with its verdict
// asserted, its solution compared with SLICOT SB02MD and with the collection's exact X where
// there is one. Examples 1.3-1.6, 2.9 and 4.4 read the collection's data files, which are not
// shipped here. Example 2.8 (Arnold and Laub 1984, Ex. 2) has Hamiltonian eigenvalues eps^2 / 2
// from the imaginary axis: solved by the rounding test of SchurRiccatiOptions::near_axis_margin.
#include <gtest/gtest.h>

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

double Rel(const Eigen::MatrixXd& P, const Eigen::MatrixXd& X) { return (P - X).norm() / X.norm(); }

/// The collection's verdicts. An ok P agrees with SB02MD's X (which solves every ok example,
/// and none of the others, with INFO = 0 and a stabilizing X: SB02MD sorts eigenvalues at the
/// axis arbitrarily) and with the exact X where the collection has one.
TEST(carex_test, EveryVerdictAndSolution) {
  for (const Example& e : Collection()) {
    SCOPED_TRACE(e.id);
    const testing::CarexData d = testing::Carex(e.group, e.number, e.defaults, e.parameter);
    ASSERT_EQ(d.info, 0);
    const GameRiccatiProblem p = Problem(d);
    Eigen::MatrixXd P, X;
    const GameRiccatiSummary s = SolveGameRiccati(p, {}, &P);
    std::printf("CAREX %-11s n = %3ld  %-16s residual_rel %.2e  axis_margin %.3g\n", e.id,
                long(p.A.rows()), ToString(s.status), s.residual_rel, s.axis_margin);
    EXPECT_STREQ(ToString(s.status), e.verdict) << s.message;
    if (!s.ok()) continue;
    testing::SlicotCare slicot(static_cast<int>(p.A.rows()));
    ASSERT_EQ(slicot.Solve(p.A, GameRiccatiG(p), p.Q, &X), 0);
    EXPECT_LE(Rel(P, X), 1e-6);
    if (d.X.size()) EXPECT_LE(Rel(P, d.X), 1e-6);
  }
}

TEST(carex_test, Explore) {
  for (const Example& e : Collection()) {
    const testing::CarexData d = testing::Carex(e.group, e.number, e.defaults, e.parameter);
    ASSERT_EQ(d.info, 0) << e.id;
    const GameRiccatiProblem p = Problem(d);
    Eigen::MatrixXd P, X;
    const GameRiccatiSummary s = SolveGameRiccati(p, {}, &P);
    testing::SlicotCare slicot(static_cast<int>(p.A.rows()));
    double rcond = 0;
    const int info = slicot.Solve(p.A, GameRiccatiG(p), p.Q, &X, &rcond);
    std::printf(
        "%-11s n=%3ld %-16s res=%.2e margin=%.3g slicot=%d rel_slicot=%.2e rel_exact=%.2e | %s\n",
        e.id, long(p.A.rows()), ToString(s.status), s.residual_rel, s.axis_margin, info,
        (s.ok() && info == 0) ? Rel(P, X) : NAN, (s.ok() && d.X.size()) ? Rel(P, d.X) : NAN,
        s.message.substr(0, 150).c_str());
  }
}

}  // namespace
}  // namespace etsdre
