// Tests of synthesis/riccati/tracking_riccati.h on the ROV-like tracking form (reference modes at
// -1e-4): agreement with the full 9-state Schur solve and with SLICOT, residual of the full
// equation, warm-started sequences, every admissibility check.
#include "etsdre/synthesis/riccati/tracking_riccati.h"

#include <gtest/gtest.h>

#include <random>

#include "etsdre/synthesis/riccati/gamma_star.h"
#include "riccati_test_problems.h"
#include "slicot.h"

namespace etsdre {
namespace {

using testing::RovLikeProblem;
using testing::TrackingProblem;

const GameRiccatiSummary& SolveTracking(TrackingRiccatiSolver& s, const TrackingProblem& t) {
  return s.Solve(t.Aa, t.Aad, t.Ad, t.B1a, t.B2a, t.Qa, t.R, t.gamma);
}

double RelDiff(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y) {
  return (X - Y).norm() / Y.norm();
}

TEST(tracking_riccati, AgreesWithFullSchurAndSlicotOnRovLikeProblem) {
  for (double gamma : {double(INFINITY), 40.0, 25.0}) {
    SCOPED_TRACE(gamma);
    const TrackingProblem t = RovLikeProblem(1, gamma);
    TrackingRiccatiSolver solver(5, 4, 1, 2);
    const GameRiccatiSummary& s = SolveTracking(solver, t);
    ASSERT_TRUE(s.ok()) << s.BriefReport();
    EXPECT_EQ(s.method, RiccatiMethod::kStructured);
    const GameRiccatiProblem full = t.Full();
    // The structured P solves the full 9 x 9 equation.
    EXPECT_LE(testing::IndependentResidual(full, solver.P()), 1e-12);
    EXPECT_LE(s.residual_rel, 1e-12);
    EXPECT_LT(testing::MaxRealEig(testing::ClosedLoop(full, solver.P())), 0.0);
    EXPECT_NEAR(s.max_real_closed_loop, -1e-4, 1e-12);  // the reference modes
    // Full Schur solve of the same equation.
    Eigen::MatrixXd P;
    const GameRiccatiSummary sf = SolveGameRiccati(full, {}, &P);
    ASSERT_TRUE(sf.ok()) << sf.BriefReport();
    EXPECT_LE(RelDiff(solver.P(), P), 1e-8);
    EXPECT_LE(RelDiff(solver.P11(), P.topLeftCorner(5, 5)), 1e-9);
    EXPECT_LE(RelDiff(solver.P12(), P.topRightCorner(5, 4)), 1e-8);
    EXPECT_LE(RelDiff(solver.P22(), P.bottomRightCorner(4, 4)), 1e-8);
    // SLICOT SB02MD on the full equation.
    Eigen::MatrixXd X;
    testing::SlicotCare slicot(9);
    ASSERT_EQ(slicot.Solve(full.A, GameRiccatiG(full), full.Q, &X), 0);
    EXPECT_LE(RelDiff(solver.P(), X), 1e-8);
    // P22 is large (reference modes close to the axis): about 1 / (2e-4) times the coupling.
    EXPECT_GT(solver.P22().norm(), 10 * solver.P11().norm());
  }
}

// Aad = 0 (the reference does not drive the plant block, as in the ROV's paper scenario): P12 and
// P22 vanish exactly, and the structured P still solves the full equation (Schur, SLICOT).
TEST(tracking_riccati, UncoupledReferenceGivesZeroOffDiagonalBlocks) {
  for (const bool fixed_size : {true, false}) {
    SCOPED_TRACE(fixed_size ? "fixed-size core" : "dynamic-size core");
    TrackingProblem t = RovLikeProblem(6, 40.0);
    t.Aad.setZero();
    GameRiccatiOptions o;
    o.fixed_size_kernels = fixed_size;
    TrackingRiccatiSolver solver(5, 4, 1, 2, o);
    EXPECT_EQ(solver.fixed_size(), fixed_size);
    std::mt19937_64 rng(6);
    Eigen::MatrixXd P, X;
    testing::SlicotCare slicot(9);
    for (int k = 0; k < 5; ++k) {  // a cold solve, then warm ones
      const GameRiccatiSummary& s = SolveTracking(solver, t);
      ASSERT_TRUE(s.ok()) << s.BriefReport();
      EXPECT_TRUE(solver.P12().isZero(0.0));
      EXPECT_TRUE(solver.P22().isZero(0.0));
      const GameRiccatiProblem full = t.Full();
      EXPECT_LE(testing::IndependentResidual(full, solver.P()), 1e-12);
      ASSERT_TRUE(SolveGameRiccati(full, {}, &P).ok());
      EXPECT_LE(RelDiff(solver.P11(), P.topLeftCorner(5, 5)), 1e-9);
      EXPECT_LE(P.rightCols(4).norm(), 1e-9 * P.norm());
      ASSERT_EQ(slicot.Solve(full.A, GameRiccatiG(full), full.Q, &X), 0);
      EXPECT_LE(RelDiff(solver.P(), X), 1e-8);
      testing::RandomWalkStep(&t, rng, 3e-3);
      t.Aad.setZero();
    }
  }
}

TEST(tracking_riccati, WarmStartedSequenceStaysOnTheNewtonPath) {
  TrackingProblem t = RovLikeProblem(2, 40.0);
  TrackingRiccatiSolver solver(5, 4, 1, 2);
  std::mt19937_64 rng(3);
  int max_iterations = 0, factorizations = 0;
  for (int k = 0; k < 300; ++k) {
    const GameRiccatiSummary& s = SolveTracking(solver, t);
    ASSERT_TRUE(s.ok()) << k << ": " << s.BriefReport();
    EXPECT_FALSE(s.fell_back) << k;
    // The warm path certifies P >= 0 by Cholesky and reports the certified bound.
    EXPECT_LE(s.residual_rel, 1e-11) << k;
    if (k > 0) {
      EXPECT_TRUE(s.min_eig_P_is_bound) << k;
      max_iterations = std::max(max_iterations, s.iterations);
      factorizations += solver.refactorizations();
    }
    if (k % 50 == 0) {
      Eigen::MatrixXd P;
      ASSERT_TRUE(SolveGameRiccati(t.Full(), {}, &P).ok());
      EXPECT_LE(RelDiff(solver.P(), P), 1e-8) << k;
      EXPECT_LE(testing::IndependentResidual(t.Full(), solver.P()), 1e-11) << k;
    }
    testing::RandomWalkStep(&t, rng);
  }
  // Chord steps with a kept factorization, refactored (a Newton step) now and then.
  EXPECT_LE(max_iterations, 10);
  EXPECT_LT(factorizations, 100);
  EXPECT_GT(factorizations, 0);
  EXPECT_TRUE(solver.warm());
}

// The warm path's certificates (Lyapunov for Hurwitz, Cholesky for P >= 0) give the verdicts
// and numbers of the spectral checks: on a sequence that crosses gamma* (so that P >= 0 fails
// and is decided by the eigenvalue solver) statuses agree step by step, P agrees, and wherever P
// >= 0 was certified, lambda_min(P) is indeed above the bound.
TEST(tracking_riccati, CertificatesAgreeWithSpectralChecks) {
  // Coupled, and uncoupled (Aad = 0: P12 = P22 = 0, P >= 0 decided on the (1,1) block).
  for (const bool uncoupled : {false, true}) {
    SCOPED_TRACE(uncoupled ? "Aad = 0" : "coupled");
    TrackingProblem t = RovLikeProblem(6, 40.0);
    if (uncoupled) t.Aad.setZero();
    const GammaStarResult g =
        FindGammaStar(t.Aa, t.Aad, t.Ad, t.B1a, t.B2a, t.Qa, t.R, GammaStarOptions{}, {});
    ASSERT_TRUE(g.found) << g.message;
    GameRiccatiOptions exact;
    exact.exact_min_eigenvalue = true;
    TrackingRiccatiSolver cheap(5, 4, 1, 2), spectral(5, 4, 1, 2, exact);
    std::mt19937_64 rng(11);
    int certified = 0, failed = 0;
    for (int k = 0; k < 120; ++k) {
      // gamma sweeps from 1.3 gamma* down to 0.9 gamma* and back.
      const double phase = std::abs((k % 60) - 30) / 30.0;
      t.gamma = g.gamma_star * (0.9 + 0.4 * phase);
      const GameRiccatiSummary a = SolveTracking(cheap, t);
      const GameRiccatiSummary b = SolveTracking(spectral, t);
      ASSERT_EQ(a.status, b.status) << k << ": " << a.BriefReport() << " | " << b.BriefReport();
      EXPECT_FALSE(b.min_eig_P_is_bound);
      if (a.ok()) {
        EXPECT_LE(RelDiff(cheap.P(), spectral.P()), 1e-9) << k;
        EXPECT_EQ(a.max_real_closed_loop, b.max_real_closed_loop) << k;
        if (a.min_eig_P_is_bound) {
          ++certified;
          EXPECT_GE(b.min_eig_P, a.min_eig_P) << k;
        }
      } else {
        ++failed;
      }
      testing::RandomWalkStep(&t, rng, 1e-4);
      if (uncoupled) t.Aad.setZero();
    }
    EXPECT_GT(certified, 0);
    EXPECT_GT(failed, 0);
  }
}

TEST(tracking_riccati, NewtonFailureFallsBackToSchur) {
  TrackingProblem t = RovLikeProblem(4, 40.0);
  GameRiccatiOptions o;
  o.max_newton_iterations = 1;
  o.warm_residual_target = 1e-300;  // the warm iteration can never "converge": forces the fallback
  TrackingRiccatiSolver solver(5, 4, 1, 2, o);
  ASSERT_TRUE(SolveTracking(solver, t).ok());
  EXPECT_FALSE(solver.summary().fell_back);  // cold: Schur directly
  const GameRiccatiSummary& s = SolveTracking(solver, t);
  ASSERT_TRUE(s.ok()) << s.BriefReport();
  EXPECT_TRUE(s.fell_back);
  o.newton_fallback_to_schur = false;
  TrackingRiccatiSolver strict(5, 4, 1, 2, o);
  ASSERT_TRUE(SolveTracking(strict, t).ok());
  EXPECT_EQ(SolveTracking(strict, t).status, RiccatiStatus::kNoConvergence);
  strict.ResetWarmStart();
  EXPECT_TRUE(SolveTracking(strict, t).ok());
}

TEST(tracking_riccati, InfeasibleGammaIsReportedAndKeepsTheWarmStart) {
  TrackingProblem t = RovLikeProblem(5, 40.0);
  TrackingRiccatiSolver solver(5, 4, 1, 2);
  ASSERT_TRUE(SolveTracking(solver, t).ok());
  const Eigen::MatrixXd P11 = solver.P11();
  t.gamma = 0.05;  // far below gamma*
  const GameRiccatiSummary& s = SolveTracking(solver, t);
  EXPECT_FALSE(s.ok());
  EXPECT_TRUE(s.status == RiccatiStatus::kImaginaryAxis || s.status == RiccatiStatus::kIndefinite)
      << s.BriefReport();
  t.gamma = 40.0;
  const GameRiccatiSummary& s2 = SolveTracking(solver, t);
  ASSERT_TRUE(s2.ok());
  EXPECT_FALSE(s2.fell_back);  // warm start from the last admissible P11
  EXPECT_LE(RelDiff(solver.P11(), P11), 1e-12);
}

TEST(tracking_riccati, FullPMustBePositiveSemidefinite) {
  // Between the gamma* of block (1,1) alone and the gamma* of the full P >= 0 check (if they
  // differ) the structured solve must say "indefinite"; at least, just below the full gamma*
  // it fails and just above it succeeds.
  const TrackingProblem t = RovLikeProblem(6);
  GammaStarOptions go;
  go.relative_tolerance = 1e-6;
  const GammaStarResult g = FindGammaStar(t.Aa, t.Aad, t.Ad, t.B1a, t.B2a, t.Qa, t.R, go, {});
  ASSERT_TRUE(g.found) << g.message;
  TrackingRiccatiSolver solver(5, 4, 1, 2);
  EXPECT_TRUE(solver.Solve(t.Aa, t.Aad, t.Ad, t.B1a, t.B2a, t.Qa, t.R, g.gamma_star * 1.001).ok());
  solver.ResetWarmStart();
  EXPECT_FALSE(solver.Solve(t.Aa, t.Aad, t.Ad, t.B1a, t.B2a, t.Qa, t.R, g.gamma_star * 0.999).ok());
}

TEST(tracking_riccati, ReferenceBlockMustBeHurwitz) {
  TrackingProblem t = RovLikeProblem(7);
  TrackingRiccatiSolver solver(5, 4, 1, 2);
  t.Ad(1, 1) = 1e-6;
  EXPECT_EQ(SolveTracking(solver, t).status, RiccatiStatus::kNotStabilizable);
  t.Ad = Eigen::MatrixXd::Zero(4, 4);
  t.Ad(0, 1) = 1;
  t.Ad(1, 0) = -1;  // a rotation: eigenvalues +-i, not triangular
  t.Ad(2, 2) = t.Ad(3, 3) = -1;
  EXPECT_EQ(SolveTracking(solver, t).status, RiccatiStatus::kNotStabilizable);
  EXPECT_NE(solver.summary().message.find("Ad is not Hurwitz"), std::string::npos);
}

TEST(tracking_riccati, NonTriangularReferenceBlockAndNoDisturbance) {
  TrackingProblem t = RovLikeProblem(8, INFINITY);
  t.Ad << -1e-4, 0.5, 0, 0, -0.5, -1e-4, 0, 0, 0, 0, -0.2, 0, 0, 0, 0.1, -0.3;
  t.B2a.resize(5, 0);
  TrackingRiccatiSolver solver(5, 4, 1, 0);
  ASSERT_TRUE(SolveTracking(solver, t).ok()) << solver.summary().BriefReport();
  Eigen::MatrixXd P;
  ASSERT_TRUE(SolveGameRiccati(t.Full(), {}, &P).ok());
  EXPECT_LE(RelDiff(solver.P(), P), 1e-8);
}

TEST(tracking_riccati, WithoutP22OnlyTheFirstBlockRowIsChecked) {
  const TrackingProblem t = RovLikeProblem(9, 40.0);
  GameRiccatiOptions o;
  o.compute_p22 = false;
  TrackingRiccatiSolver solver(5, 4, 1, 2, o);
  ASSERT_TRUE(SolveTracking(solver, t).ok());
  EXPECT_EQ(solver.P22().norm(), 0.0);
  TrackingRiccatiSolver with(5, 4, 1, 2);
  ASSERT_TRUE(SolveTracking(with, t).ok());
  EXPECT_LE(RelDiff(solver.P12(), with.P12()), 1e-13);
  EXPECT_LE(RelDiff(solver.P11(), with.P11()), 1e-13);
}

TEST(tracking_riccati, InvalidInputs) {
  TrackingProblem t = RovLikeProblem(10);
  TrackingRiccatiSolver solver(5, 4, 1, 2);
  TrackingProblem bad = t;
  bad.Qa(0, 1) += 1;
  EXPECT_EQ(SolveTracking(solver, bad).status, RiccatiStatus::kInvalidInput);
  EXPECT_NE(solver.summary().message.find("Qa: expected a symmetric"), std::string::npos);
  bad = t;
  bad.R(0, 0) = 0;
  EXPECT_EQ(SolveTracking(solver, bad).status, RiccatiStatus::kInvalidInput);
  bad = t;
  bad.Aad.resize(5, 3);
  EXPECT_EQ(SolveTracking(solver, bad).status, RiccatiStatus::kInvalidInput);
  EXPECT_NE(solver.summary().message.find("Aad: expected 5 x 4"), std::string::npos);
  bad = t;
  bad.Aa(0, 0) = INFINITY;
  EXPECT_EQ(SolveTracking(solver, bad).status, RiccatiStatus::kInvalidInput);
  bad = t;
  bad.gamma = 0;
  EXPECT_EQ(SolveTracking(solver, bad).status, RiccatiStatus::kInvalidInput);
  EXPECT_TRUE(SolveTracking(solver, t).ok());
}

// G11 is rebuilt (and B1a, B2a, R checked) only when one of B1a, B2a, R, gamma differs from the
// last solve's: each change shows in G11() and P at once, invalid values are still caught, and
// the same inputs after a failed solve give the same result as before. Both cores.
TEST(tracking_riccati, ControlAndDisturbanceWeightsAreReadAfreshWhenTheyChange) {
  for (const bool fixed : {true, false}) {
    SCOPED_TRACE(fixed ? "fixed-size core" : "dynamic-size core");
    GameRiccatiOptions o;
    o.fixed_size_kernels = fixed;
    const TrackingProblem t = RovLikeProblem(12);
    TrackingRiccatiSolver solver(5, 4, 1, 2, o), fresh(5, 4, 1, 2, o);
    const auto g11 = [](const TrackingProblem& p) {
      return Eigen::MatrixXd(p.B1a * p.R.inverse() * p.B1a.transpose() -
                             p.B2a * p.B2a.transpose() / (p.gamma * p.gamma));
    };
    const auto check = [&](const TrackingProblem& p) {
      ASSERT_TRUE(SolveTracking(solver, p).ok()) << solver.summary().message;
      EXPECT_LE((solver.G11() - g11(p)).norm(), 1e-14 * g11(p).norm());
      fresh.ResetWarmStart();
      ASSERT_TRUE(SolveTracking(fresh, p).ok());
      EXPECT_LE(RelDiff(solver.P(), fresh.P()), 1e-9);
    };
    check(t);
    check(t);  // the same weights again
    TrackingProblem u = t;
    u.gamma = 30;
    check(u);
    u.R(0, 0) *= 2;
    check(u);
    u.B2a(1, 1) *= 0.5;
    check(u);
    u.B1a(4, 0) *= 1.5;
    check(u);
    TrackingProblem bad = u;
    bad.R(0, 0) = NAN;
    EXPECT_EQ(SolveTracking(solver, bad).status, RiccatiStatus::kInvalidInput);
    EXPECT_NE(solver.summary().message.find("R: expected finite"), std::string::npos);
    bad = u;
    bad.B2a(0, 1) = INFINITY;
    EXPECT_EQ(SolveTracking(solver, bad).status, RiccatiStatus::kInvalidInput);
    EXPECT_NE(solver.summary().message.find("B2a: expected finite"), std::string::npos);
    bad = u;
    bad.R(0, 0) = -1;
    EXPECT_EQ(SolveTracking(solver, bad).status, RiccatiStatus::kInvalidInput);
    check(u);
    check(t);
  }
}

TEST(tracking_riccati, BartelsStewartPathAgreesWithKronecker) {
  TrackingProblem t = RovLikeProblem(11, 40.0);
  GameRiccatiOptions o;
  o.linear_equation.kronecker_max_unknowns = 0;  // every Lyapunov/Sylvester by Bartels-Stewart
  TrackingRiccatiSolver bs(5, 4, 1, 2, o), kr(5, 4, 1, 2);
  EXPECT_FALSE(bs.fixed_size());  // the fixed-size core is Kronecker-only
  EXPECT_TRUE(kr.fixed_size());
  std::mt19937_64 rng(1);
  for (int k = 0; k < 5; ++k) {
    ASSERT_TRUE(SolveTracking(bs, t).ok()) << bs.summary().BriefReport();
    ASSERT_TRUE(SolveTracking(kr, t).ok());
    EXPECT_LE(RelDiff(bs.P(), kr.P()), 1e-11);
    testing::RandomWalkStep(&t, rng);
  }
}

// G11 = B1a R^-1 B1a^T - gamma^-2 B2a B2a^T from the L D L^T factors of a coupled R (m = 3), and
// P against the full Schur solve, on both cores.
TEST(tracking_riccati, CoupledControlWeightOnBothCores) {
  TrackingProblem t = RovLikeProblem(3, 40.0);
  std::mt19937_64 rng(4);
  t.B1a = testing::Uniform(5, 3, rng);
  const Eigen::MatrixXd X = testing::Uniform(3, 3, rng);
  t.R = X * X.transpose() + 0.5 * Eigen::MatrixXd::Identity(3, 3);
  const Eigen::MatrixXd G =
      t.B1a * t.R.inverse() * t.B1a.transpose() - t.B2a * t.B2a.transpose() / (40.0 * 40.0);
  Eigen::MatrixXd P;
  ASSERT_TRUE(SolveGameRiccati(t.Full(), {}, &P).ok());
  for (const bool fixed : {true, false}) {
    GameRiccatiOptions o;
    o.fixed_size_kernels = fixed;
    TrackingRiccatiSolver solver(5, 4, 3, 2, o);
    ASSERT_EQ(solver.fixed_size(), fixed);
    const GameRiccatiSummary& s = SolveTracking(solver, t);
    ASSERT_TRUE(s.ok()) << s.BriefReport();
    EXPECT_LE(RelDiff(solver.G11(), G), 1e-13) << fixed;
    EXPECT_LE(RelDiff(solver.P(), P), 1e-9) << fixed;
  }
}

// The compile-time-size core (2 <= na <= 8) and the dynamic one are one template: along warm
// sequences they must give the same P to rounding, the same verdicts and the same iteration
// counts, for Ad = -alpha I (closed-form P22), a triangular and a full Ad (SylvesterSolver),
// without P22 and without a disturbance channel. The copy of a solver continues its sequence.
TEST(tracking_riccati, FixedAndDynamicSizeCoresAgree) {
  struct Case {
    const char* name;
    int seed, q;
    double gamma;
    bool p22;
    int ad;  // 0: -1e-4 I, 1: upper triangular, 2: full
  };
  // The fixed core's kept inverse in double: the same algorithm as the dynamic core step for
  // step. In single precision (its default): the same P by other chord steps.
  for (const bool single : {false, true})
    for (const Case& c :
         {Case{"scalar Ad", 1, 2, 40.0, true, 0}, Case{"triangular Ad", 2, 2, 40.0, true, 1},
          Case{"full Ad", 3, 2, 40.0, true, 2}, Case{"no P22", 4, 2, 30.0, false, 0},
          Case{"LQR", 5, 0, INFINITY, true, 0}}) {
      SCOPED_TRACE(c.name);
      SCOPED_TRACE(single ? "single-precision inverse" : "double inverse");
      TrackingProblem t = RovLikeProblem(c.seed, c.gamma);
      if (c.q == 0) t.B2a.resize(5, 0);
      if (c.ad >= 1) {
        t.Ad.diagonal() << -1e-4, -2e-4, -3e-4, -5e-4;
        t.Ad(0, 2) = 1e-4;
        if (c.ad == 2) t.Ad(3, 1) = -1e-4;
      }
      GameRiccatiOptions fixed_options, dynamic_options;
      fixed_options.compute_p22 = dynamic_options.compute_p22 = c.p22;
      dynamic_options.fixed_size_kernels = false;
      fixed_options.linear_equation.single_precision_inverse = single;
      TrackingRiccatiSolver fixed(5, 4, 1, c.q, fixed_options),
          dynamic(5, 4, 1, c.q, dynamic_options);
      ASSERT_TRUE(fixed.fixed_size());
      ASSERT_FALSE(dynamic.fixed_size());
      std::mt19937_64 rng(c.seed);
      for (int k = 0; k < 40; ++k) {
        const GameRiccatiSummary& a = SolveTracking(fixed, t);
        const GameRiccatiSummary& b = SolveTracking(dynamic, t);
        ASSERT_TRUE(a.ok()) << a.BriefReport();
        ASSERT_TRUE(b.ok()) << b.BriefReport();
        EXPECT_EQ(a.fell_back, b.fell_back) << k;
        if (single)
          EXPECT_LE(a.iterations, b.iterations + 2) << k;
        else
          EXPECT_EQ(a.iterations, b.iterations) << k;
        EXPECT_EQ(a.min_eig_P_is_bound, b.min_eig_P_is_bound) << k;
        EXPECT_LE(RelDiff(fixed.P(), dynamic.P()), single ? 1e-11 : 1e-12) << k;
        EXPECT_LE(RelDiff(fixed.G11(), dynamic.G11()), 1e-14) << k;
        EXPECT_NEAR(a.residual_rel, b.residual_rel, 1e-13) << k;
        EXPECT_EQ(a.max_real_closed_loop, b.max_real_closed_loop) << k;
        if (c.p22) {
          EXPECT_LE(testing::IndependentResidual(t.Full(), fixed.P()), 1e-11) << k;
        }
        testing::RandomWalkStep(&t, rng, 3e-3);
      }
      // A copy carries the warm start (and the kept factorization) with it.
      TrackingRiccatiSolver copy = fixed;
      EXPECT_TRUE(copy.fixed_size());
      const GameRiccatiSummary a = SolveTracking(fixed, t);
      const GameRiccatiSummary b = SolveTracking(copy, t);
      ASSERT_TRUE(b.ok());
      EXPECT_FALSE(b.fell_back);
      EXPECT_EQ(a.iterations, b.iterations);
      EXPECT_EQ(fixed.P(), copy.P());
    }
  // Sizes outside the fixed range take the dynamic core.
  EXPECT_FALSE(TrackingRiccatiSolver(1, 1, 1, 0).fixed_size());
  EXPECT_FALSE(TrackingRiccatiSolver(9, 1, 1, 1).fixed_size());
  EXPECT_FALSE(TrackingRiccatiSolver(5, 9, 1, 1).fixed_size());
  EXPECT_TRUE(TrackingRiccatiSolver(8, 8, 8, 8).fixed_size());
}

}  // namespace
}  // namespace etsdre
