// Tests of the small dense kernels behind the per-sample Riccati solve
// (synthesis/riccati/lyapunov.h, synthesis/riccati/internal/riccati_internal.h): LU factor/solve
// halves, factored Lyapunov and Sylvester solves, SmallGemm against Eigen's products,
// CholeskySucceeds against Eigen's LLT, and the warm (chord/Newton) Riccati iteration with its
// Lyapunov certificate.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <limits>
#include <random>

#include "etsdre/synthesis/riccati/game_riccati.h"
#include "etsdre/synthesis/riccati/internal/riccati_internal.h"
#include "etsdre/synthesis/riccati/lyapunov.h"
#include "riccati_test_problems.h"

namespace etsdre {
namespace {

using testing::SpdMatrix;
using testing::Uniform;

Eigen::MatrixXd Stable(int n, std::mt19937_64& rng) {
  return Uniform(n, n, rng) - 2.0 * Eigen::MatrixXd::Identity(n, n);
}

TEST(small_dense, LuHalvesAgreeWithEigenAndTheOneShotSolve) {
  std::mt19937_64 rng(1);
  for (int n : {1, 2, 5, 15, 40}) {
    const Eigen::MatrixXd M = Uniform(n, n, rng);
    const Eigen::VectorXd b = Uniform(n, 1, rng);
    Eigen::MatrixXd LU = M;
    std::vector<int> piv(n);
    ASSERT_TRUE(internal::LuFactorInPlace(LU, piv.data(), 1e-14));
    Eigen::VectorXd x = b;
    ASSERT_TRUE(internal::LuSolveFactored(LU, piv.data(), x));
    const Eigen::VectorXd ref = M.partialPivLu().solve(b);
    EXPECT_LE((x - ref).norm(), 1e-10 * ref.norm()) << n;
    Eigen::MatrixXd M2 = M;
    Eigen::VectorXd y = b;
    ASSERT_TRUE(internal::LuSolveInPlace(M2, y, 1e-14));
    EXPECT_EQ(x, y) << "the halves must give the one-shot result bit for bit, n = " << n;
  }
  Eigen::MatrixXd singular = Eigen::MatrixXd::Ones(3, 3);
  int piv[3];
  EXPECT_FALSE(internal::LuFactorInPlace(singular, piv, 1e-14));
}

TEST(small_dense, FactoredLyapunovSolvesManyRightHandSides) {
  std::mt19937_64 rng(2);
  for (int n : {1, 3, 5, 9, 14}) {  // 14: 105 unknowns, Bartels-Stewart
    const Eigen::MatrixXd A = Stable(n, rng);
    LyapunovSolver lyap(n);
    for (bool many : {false, true}) {
      ASSERT_TRUE(lyap.Factor(A, many)) << n;
      for (int r = 0; r < 3; ++r) {
        const Eigen::MatrixXd C = SpdMatrix(n, rng);
        Eigen::MatrixXd X(n, n), Y(n, n);
        ASSERT_TRUE(lyap.SolveFactored(C, X));
        const double res = (A.transpose() * X + X * A + C).norm() / C.norm();
        EXPECT_LE(res, 1e-12) << n << " many " << many;
        EXPECT_LE((X - X.transpose()).norm(), 0.0);
        LyapunovSolver fresh(n);
        ASSERT_TRUE(fresh.Solve(A, C, Y));
        EXPECT_LE((X - Y).norm(), 1e-12 * Y.norm());
      }
    }
  }
  LyapunovSolver unfactored(3);
  Eigen::MatrixXd X(3, 3);
  EXPECT_FALSE(unfactored.SolveFactored(Eigen::MatrixXd::Identity(3, 3), X));
}

TEST(small_dense, SylvesterTriangularPathSharesFactorizationsCorrectly) {
  std::mt19937_64 rng(3);
  const int n = 5, m = 4;
  const Eigen::MatrixXd A = Stable(n, rng);
  // Upper triangular B with repeated and distinct diagonal entries.
  Eigen::MatrixXd B = -1e-4 * Eigen::MatrixXd::Identity(m, m);
  B(1, 1) = B(2, 2) = -0.5;
  B(0, 2) = 0.3;
  B(1, 3) = -0.2;
  const Eigen::MatrixXd C = Uniform(n, m, rng);
  Eigen::MatrixXd X(n, m);
  SylvesterSolver syl(n, m);
  ASSERT_TRUE(syl.Solve(A, B, C, X));
  EXPECT_LE((A.transpose() * X + X * B + C).norm(), 1e-12 * C.norm());
  // Diagonal A (the P22 equation with Ad = -alpha I): the elementwise path.
  const Eigen::MatrixXd D = Eigen::VectorXd::LinSpaced(n, -0.3, -2.0).asDiagonal();
  ASSERT_TRUE(syl.Solve(D, B, C, X));
  EXPECT_LE((D.transpose() * X + X * B + C).norm(), 1e-12 * C.norm());
  // A singular one (A_ii + B_jj = 0) is reported.
  Eigen::MatrixXd Dsing = D;
  Dsing(0, 0) = 0.5;  // + B(1, 1) = -0.5
  EXPECT_FALSE(syl.Solve(Dsing, B, C, X));
}

TEST(small_dense, SmallGemmMatchesEigenForEveryTransposeAndBeta) {
  std::mt19937_64 rng(4);
  const int m = 5, n = 4, k = 3;
  for (bool ta : {false, true})
    for (bool tb : {false, true})
      for (double beta : {0.0, 1.0, -0.5}) {
        const Eigen::MatrixXd A = ta ? Uniform(k, m, rng) : Uniform(m, k, rng);
        const Eigen::MatrixXd B = tb ? Uniform(n, k, rng) : Uniform(k, n, rng);
        const Eigen::MatrixXd C0 = Uniform(m, n, rng);
        Eigen::MatrixXd C = C0;
        if (beta == 0.0) C.setConstant(std::numeric_limits<double>::quiet_NaN());
        internal::SmallGemm(ta, tb, 2.0, A, B, beta, C);
        const Eigen::MatrixXd opA = ta ? Eigen::MatrixXd(A.transpose()) : A;
        const Eigen::MatrixXd opB = tb ? Eigen::MatrixXd(B.transpose()) : B;
        const Eigen::MatrixXd ref = 2.0 * opA * opB + (beta == 0.0 ? 0.0 * C0 : beta * C0);
        EXPECT_LE((C - ref).norm(), 1e-14 * ref.norm()) << ta << tb << beta;
      }
  // Blocks with an outer stride (what the tracking solver passes).
  Eigen::MatrixXd big = Uniform(9, 9, rng), out = Eigen::MatrixXd::Zero(9, 9);
  internal::SmallGemm(true, false, 1.0, big.topLeftCorner(5, 5), big.topRightCorner(5, 4), 0.0,
                      out.topRightCorner(5, 4));
  const Eigen::MatrixXd ref = big.topLeftCorner(5, 5).transpose() * big.topRightCorner(5, 4);
  EXPECT_LE((out.topRightCorner(5, 4) - ref).norm(), 1e-14 * ref.norm());
}

TEST(small_dense, CholeskySucceedsExactlyOnPositiveDefiniteMatrices) {
  std::mt19937_64 rng(5);
  Eigen::MatrixXd work(9, 9);
  for (int n : {1, 4, 9}) {
    const Eigen::MatrixXd S = SpdMatrix(n, rng);
    EXPECT_TRUE(internal::CholeskySucceeds(S, work));
    // Shift below lambda_min: indefinite by a margin; just above: definite.
    const double lmin = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(S).eigenvalues()(0);
    const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
    EXPECT_FALSE(internal::CholeskySucceeds(S - 1.01 * lmin * I, work)) << n;
    EXPECT_TRUE(internal::CholeskySucceeds(S - 0.99 * lmin * I, work)) << n;
    EXPECT_EQ(internal::CholeskySucceeds(S, work), S.llt().info() == Eigen::Success);
  }
  Eigen::MatrixXd nan = Eigen::MatrixXd::Identity(3, 3);
  nan(1, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(internal::CholeskySucceeds(nan, work));
  EXPECT_FALSE(internal::CholeskySucceeds(Eigen::MatrixXd::Zero(2, 2), work));
}

// F(P) = A^T P + P A - P G P + Q and its parts, for the fixed-size (2..8) and loop (1, > 8) paths.
TEST(small_dense, WarmIterationEvaluatesTheRiccatiResidual) {
  std::mt19937_64 rng(6);
  for (int n : {1, 2, 5, 8, 9, 12}) {
    const Eigen::MatrixXd A = Uniform(n, n, rng), G = SpdMatrix(n, rng), Q = SpdMatrix(n, rng);
    const Eigen::MatrixXd P = SpdMatrix(n, rng);
    internal::WarmRiccatiIteration it(n);
    it.Evaluate(A, G, Q, P);
    const Eigen::MatrixXd S = A.transpose() * P + P * A, PGP = P * G * P;
    const Eigen::MatrixXd F = S - PGP + Q;
    const double scale = F.norm() + S.norm() + PGP.norm();
    EXPECT_LE((it.residual() - F).norm(), 1e-13 * scale) << n;
    EXPECT_LE((it.closed_loop() - (A - G * P)).norm(), 1e-13 * scale) << n;
    EXPECT_LE((it.lyapunov_term() - S).norm(), 1e-13 * scale) << n;
    EXPECT_LE((it.PGP() - PGP).norm(), 1e-13 * scale) << n;
    EXPECT_NEAR(it.residual_rel(), F.norm() / (Q.norm() + S.norm() + PGP.norm()), 1e-12) << n;
  }
}

// A diagonal G (inputs and disturbances entering distinct states, as in the ROV: G is then
// evaluated by row scaling and rank-one terms) gives the same F(P), closed loop and norms as the
// dense formulas, for the fixed and dynamic sizes, with zero, positive and negative entries, and
// a G that is not diagonal by one entry takes the dense path with the same result.
TEST(small_dense, WarmIterationEvaluatesADiagonalGLikeADenseOne) {
  std::mt19937_64 rng(16);
  using M5 = Eigen::Matrix<double, 5, 5>;
  for (int n : {1, 3, 5, 9}) {
    for (int variant = 0; variant < 4; ++variant) {
      SCOPED_TRACE(::testing::Message() << "n = " << n << ", variant " << variant);
      const Eigen::MatrixXd A = Uniform(n, n, rng), Q = SpdMatrix(n, rng);
      const Eigen::MatrixXd P = SpdMatrix(n, rng);
      Eigen::MatrixXd G = Eigen::MatrixXd::Zero(n, n);
      if (variant >= 1)  // one positive entry (an input), one negative (a disturbance)
        G(n - 1, n - 1) = 0.7;
      if (variant >= 2 && n > 1) G(0, 0) = -0.02;
      if (variant == 3 && n > 2) G(1, 2) = G(2, 1) = 1e-3;  // not diagonal: the dense path
      const Eigen::MatrixXd S = A.transpose() * P + P * A, PGP = P * G * P;
      const Eigen::MatrixXd F = S - PGP + Q;
      const double scale = F.norm() + S.norm() + PGP.norm();
      internal::WarmRiccatiIteration it(n);
      it.Evaluate(A, G, Q, P);
      EXPECT_LE((it.residual() - F).norm(), 1e-14 * scale);
      EXPECT_LE((it.closed_loop() - (A - G * P)).norm(), 1e-14 * scale);
      EXPECT_LE((it.GP() - G * P).norm(), 1e-14 * scale);
      EXPECT_LE((it.PGP() - PGP).norm(), 1e-14 * scale);
      EXPECT_NEAR(it.residual_rel(), F.norm() / (Q.norm() + S.norm() + PGP.norm()), 1e-13);
      if (n == 5) {
        internal::WarmRiccatiIterationT<5> fix(5);
        fix.Evaluate(M5(A), M5(G), M5(Q), M5(P));
        EXPECT_LE((Eigen::MatrixXd(fix.residual()) - F).norm(), 1e-14 * scale);
        EXPECT_LE((Eigen::MatrixXd(fix.closed_loop()) - (A - G * P)).norm(), 1e-14 * scale);
        EXPECT_LE((Eigen::MatrixXd(fix.PGP()) - PGP).norm(), 1e-14 * scale);
        EXPECT_NEAR(fix.residual_rel(), it.residual_rel(), 1e-14);
      }
    }
  }
}

/// A random 5-state game (gamma = 50), its Schur solution and G.
struct ReferenceGame {
  GameRiccatiProblem q;
  Eigen::MatrixXd P, G;
  bool ok = false;
};
ReferenceGame MakeReferenceGame(std::uint64_t seed) {
  ReferenceGame r;
  r.q = testing::RandomProblem(5, 1, 2, seed);
  r.q.gamma = 50;
  r.ok = SolveGameRiccati(r.q, {}, &r.P).ok();
  r.G = GameRiccatiG(r.q);
  return r;
}

// The compile-time-size iteration (what TrackingRiccatiSolver runs for na <= 8) evaluates the same
// F(P) and converges to the same P as the dynamic one, step for step.
TEST(small_dense, FixedSizeWarmIterationMatchesTheDynamicOne) {
  const ReferenceGame ref = MakeReferenceGame(9);
  ASSERT_TRUE(ref.ok);
  const GameRiccatiProblem& q = ref.q;
  const Eigen::MatrixXd &Pref = ref.P, &G = ref.G;
  using M5 = Eigen::Matrix<double, 5, 5>;
  const M5 A = q.A, G5 = G, Q5 = q.Q;
  // With the inverse in double the two are the same algorithm step for step; in single precision
  // (the default) the chord steps contract differently but converge to the same P.
  for (const bool single : {false, true}) {
    SCOPED_TRACE(single ? "single-precision inverse" : "double inverse");
    LinearMatrixEquationOptions lo;
    lo.single_precision_inverse = single;
    internal::WarmRiccatiIteration dyn(5, lo);
    internal::WarmRiccatiIterationT<5> fix(5, lo);
    Eigen::MatrixXd Pd = Pref + 1e-3 * Pref.norm() * Eigen::MatrixXd::Identity(5, 5);
    M5 Pf = Pd;
    dyn.Evaluate(q.A, G, q.Q, Pd);
    fix.Evaluate(A, G5, Q5, Pf);
    EXPECT_LE((fix.residual() - dyn.residual()).norm(), 1e-13 * dyn.residual().norm());
    EXPECT_LE((fix.closed_loop() - dyn.closed_loop()).norm(), 1e-13 * dyn.closed_loop().norm());
    int it_d = 0, it_f = 0;
    ASSERT_EQ(dyn.Run(q.A, G, q.Q, 25, 1e-13, 0.05, Pd, &it_d),
              internal::WarmRiccatiIteration::Outcome::kConverged);
    ASSERT_EQ(fix.Run(A, G5, Q5, 25, 1e-13, 0.05, Pf, &it_f),
              internal::WarmRiccatiIteration::Outcome::kConverged);
    EXPECT_LE(fix.residual_rel(), 1e-13);
    EXPECT_LE((Eigen::MatrixXd(Pf) - Pd).norm(), 1e-12 * Pref.norm());
    EXPECT_LE((Pd - Pref).norm(), 1e-10 * Pref.norm());
    ASSERT_NE(fix.LyapunovCertificate(), nullptr);
    const double cert =
        (Eigen::MatrixXd(*fix.LyapunovCertificate()) - *dyn.LyapunovCertificate()).norm() /
        dyn.LyapunovCertificate()->norm();
    if (single) {
      EXPECT_LE(it_f, it_d + 2);
      EXPECT_LE(cert, 1e-4);
    } else {
      EXPECT_EQ(it_d, it_f);
      EXPECT_EQ(dyn.refactorizations(), fix.refactorizations());
      EXPECT_LE(cert, 1e-10);
    }
  }
}

// LuFactor / LuSolveColumns with several right-hand sides, fixed and dynamic sizes.
TEST(small_dense, LuSolvesManyColumnsAtOnce) {
  std::mt19937_64 rng(8);
  const Eigen::MatrixXd M = Uniform(6, 6, rng) + 3 * Eigen::MatrixXd::Identity(6, 6);
  const Eigen::MatrixXd B = Uniform(6, 4, rng);
  Eigen::Matrix<double, 6, 6> LU = M;
  Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, 8> X = B;
  int piv[6];
  ASSERT_TRUE(internal::LuFactor(LU, piv, 1e-14));
  ASSERT_TRUE(internal::LuSolveColumns(LU, piv, X));
  EXPECT_LE((M * Eigen::MatrixXd(X) - B).norm(), 1e-13 * B.norm());
  Eigen::MatrixXd LUd = M, Xd = B;
  ASSERT_TRUE(internal::LuFactor(LUd, piv, 1e-14));
  ASSERT_TRUE(internal::LuSolveColumns(LUd, piv, Xd));
  EXPECT_LE((Xd - Eigen::MatrixXd(X)).norm(), 1e-15 * Xd.norm());
  Eigen::MatrixXd nan = M;
  nan(2, 3) = NAN;
  EXPECT_FALSE(internal::LuFactor(nan, piv, 1e-14));
  EXPECT_TRUE(internal::AllFinite(M));
  EXPECT_FALSE(internal::AllFinite(nan));
  Eigen::MatrixXd inf = M;
  inf(5, 5) = -INFINITY;
  EXPECT_FALSE(internal::AllFinite(inf));
  EXPECT_FALSE(internal::AllFinite(inf.block(4, 4, 2, 2)));
  EXPECT_TRUE(internal::AllFinite(inf.block(0, 0, 5, 6)));
  Eigen::MatrixXd huge = Eigen::MatrixXd::Constant(3, 3, std::numeric_limits<double>::max());
  EXPECT_TRUE(internal::AllFinite(huge));
  huge(1, 1) = std::numeric_limits<double>::denorm_min();
  EXPECT_TRUE(internal::AllFinite(huge));
}

TEST(small_dense, GaussJordanInverseMatchesLuAndJudgesSingularityTheSameWay) {
  std::mt19937_64 rng(9);
  // A zero leading diagonal forces row interchanges from the first step on.
  Eigen::Matrix<double, 7, 7> M = Uniform(7, 7, rng);
  M(0, 0) = 0.0;
  M(1, 1) = 1e-12;
  alignas(16) double a[7 * 8];
  const auto load = [&](const Eigen::Matrix<double, 7, 7>& A) {
    Eigen::Map<Eigen::Matrix<double, 8, 7>> map(a);
    map.setZero();
    map.topRows<7>() = A;
  };
  load(M);
  int gj_pivots[7];
  ASSERT_TRUE((internal::GaussJordanInverse<double, 7, 8>(a, 1e-14, gj_pivots)));
  const Eigen::Map<const Eigen::Matrix<double, 8, 7>> inv(a);
  EXPECT_TRUE(inv.bottomRows<1>().isZero(0.0));  // the padding stays zero
  Eigen::MatrixXd LU = M, ref = Eigen::MatrixXd::Identity(7, 7);
  int piv[7];
  ASSERT_TRUE(internal::LuFactor(LU, piv, 1e-14));
  ASSERT_TRUE(internal::LuSolveColumns(LU, piv, ref));
  for (int k = 0; k < 7; ++k) EXPECT_EQ(gj_pivots[k], piv[k]) << k;  // the pivots of LU
  EXPECT_NE(gj_pivots[0], 0);
  EXPECT_LE((Eigen::MatrixXd(inv.topRows<7>()) - ref).norm(), 1e-13 * ref.norm());
  EXPECT_LE((inv.topRows<7>() * M - Eigen::Matrix<double, 7, 7>::Identity()).norm(), 1e-13);
  // Unpadded storage gives the same numbers.
  double b[49];
  Eigen::Map<Eigen::Matrix<double, 7, 7>> unpadded(b);
  unpadded = M;
  ASSERT_TRUE((internal::GaussJordanInverse<double, 7, 7>(b, 1e-14)));
  EXPECT_LE((Eigen::Map<Eigen::Matrix<double, 7, 7>>(b) - inv.topRows<7>()).norm(),
            1e-14 * ref.norm());
  // Singular: a column that is a combination of two others (exactly, in binary), so the last
  // pivot is at rounding level; LU says singular too.
  Eigen::Matrix<double, 7, 7> S = M;
  S.col(4) = 0.5 * S.col(1) + 0.25 * S.col(2);
  load(S);
  Eigen::MatrixXd LUs = S;
  EXPECT_EQ((internal::GaussJordanInverse<double, 7, 8>(a, 1e-14)),
            internal::LuFactor(LUs, piv, 1e-14));
  load(S);
  EXPECT_FALSE((internal::GaussJordanInverse<double, 7, 8>(a, 1e-14)));
  load(Eigen::Matrix<double, 7, 7>::Zero());
  EXPECT_FALSE((internal::GaussJordanInverse<double, 7, 8>(a, 1e-14)));
  for (const double bad : {double(NAN), double(INFINITY)}) {
    Eigen::Matrix<double, 7, 7> B = M;
    B(3, 5) = bad;
    load(B);
    EXPECT_FALSE((internal::GaussJordanInverse<double, 7, 8>(a, 1e-14))) << bad;
  }
  // In single precision: the same inverse to single-precision rounding.
  float f[7 * 8];
  Eigen::Map<Eigen::Matrix<float, 8, 7>> fmap(f);
  fmap.setZero();
  fmap.topRows<7>() = M.cast<float>();
  ASSERT_TRUE((internal::GaussJordanInverse<float, 7, 8>(f, 1e-14)));
  EXPECT_LE((fmap.topRows<7>().cast<double>() - ref).norm(), 1e-5 * ref.norm());
  EXPECT_TRUE(fmap.bottomRows<1>().isZero(0.0f));
  fmap.setZero();
  EXPECT_FALSE((internal::GaussJordanInverse<float, 7, 8>(f, 1e-14)));
}

// PackedLyapunov (the warm iteration's kept operator on compile-time sizes): its inverse in double
// and, by default, in single precision when the probe check passes; an operator whose condition
// number defeats single precision falls back to double.
TEST(small_dense, PackedLyapunovKeepsASinglePrecisionInverseOnlyWhenAccurate) {
  std::mt19937_64 rng(10);
  using M5 = Eigen::Matrix<double, 5, 5>;
  const M5 A = M5(Uniform(5, 5, rng)) - 2.0 * M5::Identity();
  M5 C = Uniform(5, 5, rng), X;
  C = (C + C.transpose()).eval();
  const auto residual = [&](const M5& Acl) { return (Acl.transpose() * X + X * Acl + C).norm(); };
  LinearMatrixEquationOptions dbl;
  dbl.single_precision_inverse = false;
  internal::PackedLyapunov<5> op_d(5, dbl), op_s;
  ASSERT_TRUE(op_d.Factor(A));
  EXPECT_FALSE(op_d.single_precision());
  ASSERT_TRUE(op_d.SolveFactored(C, X));
  EXPECT_LE(residual(A), 1e-13 * C.norm());
  const M5 Xd = X;
  ASSERT_TRUE(op_s.Factor(A));
  EXPECT_TRUE(op_s.single_precision());
  ASSERT_TRUE(op_s.SolveFactored(C, X));
  EXPECT_LE((X - Xd).norm(), 1e-5 * Xd.norm());
  // Right sides far outside the single-precision range are scaled exactly.
  for (const double scale : {1e-200, 1e200}) {
    const M5 Cs = scale * C;
    ASSERT_TRUE(op_s.SolveFactored(Cs, X));
    EXPECT_LE((X / scale - Xd).norm(), 1e-5 * Xd.norm()) << scale;
  }
  ASSERT_TRUE(op_s.SolveFactored(M5::Zero(), X));
  EXPECT_TRUE(X.isZero(0.0));
  // Nearly singular (eigenvalues -1e-9 and -1 mixed by a non-orthogonal V): the single-precision
  // inverse fails its check, the double one is kept and solves to the accuracy the condition
  // number allows.
  M5 V = M5(Uniform(5, 5, rng)) + 2.0 * M5::Identity();
  const Eigen::Matrix<double, 5, 1> lambda(-1e-9, -1.0, -2.0, -0.5, -3.0);
  const M5 Abad = V * lambda.asDiagonal() * V.inverse();
  ASSERT_TRUE(op_s.Factor(Abad));
  EXPECT_FALSE(op_s.single_precision());
  ASSERT_TRUE(op_s.SolveFactored(C, X));
  EXPECT_LE(residual(Abad), 1e-6 * C.norm());
  EXPECT_FALSE(op_s.Factor(M5::Zero()));
  EXPECT_FALSE(op_s.SolveFactored(C, X));
  // The single-precision operator is laid out in the previous elimination's pivot order: along a
  // sequence of closed loops whose pivot orders differ (structured ones, rows scaled so that the
  // largest entries move), each factorization solves as accurately as a fresh operator's (whose
  // rows are in natural order), and a build in the build's row order (BuildPackedLyapunov's
  // row_slot) holds the rows of the natural one, permuted.
  internal::PackedLyapunov<5> kept;
  for (int step = 0; step < 12; ++step) {
    SCOPED_TRACE(::testing::Message() << "closed loop " << step);
    M5 Acl = M5(Uniform(5, 5, rng)) - 2.0 * M5::Identity();
    Acl.row(step % 5) *= 8.0;
    Acl.col((step * 3) % 5) *= 0.125;
    internal::PackedLyapunov<5> fresh;
    ASSERT_TRUE(kept.Factor(Acl));
    ASSERT_TRUE(fresh.Factor(Acl));
    ASSERT_TRUE(kept.single_precision());
    ASSERT_TRUE(op_d.Factor(Acl));
    M5 Xk, Xf, Xe;
    ASSERT_TRUE(kept.SolveFactored(C, Xk));
    ASSERT_TRUE(fresh.SolveFactored(C, Xf));
    ASSERT_TRUE(op_d.SolveFactored(C, Xe));
    EXPECT_LE((Xk - Xe).norm(), 1e-5 * Xe.norm());
    EXPECT_LE((Xk - Xf).norm(), 1e-5 * Xe.norm());
  }
  Eigen::Matrix<double, 15, 15> natural, permuted;
  int slot[15];
  for (int r = 0; r < 15; ++r) slot[r] = (7 * r + 3) % 15;
  internal::BuildPackedLyapunov(A, natural);
  internal::BuildPackedLyapunov(A, permuted, slot);
  for (int r = 0; r < 15; ++r) EXPECT_EQ(permuted.row(slot[r]), natural.row(r)) << r;
  M5 nan = A;
  nan(1, 2) = NAN;
  EXPECT_FALSE(op_s.Factor(nan));
}

TEST(small_dense, WarmIterationConvergesToTheSchurSolutionAndCertifies) {
  const ReferenceGame ref = MakeReferenceGame(7);
  ASSERT_TRUE(ref.ok);
  const GameRiccatiProblem& q = ref.q;
  const Eigen::MatrixXd &Pref = ref.P, &G = ref.G;
  internal::WarmRiccatiIteration it(5);
  EXPECT_EQ(it.LyapunovCertificate(), nullptr);  // nothing factored yet
  Eigen::MatrixXd P = Pref + 1e-3 * Pref.norm() * Eigen::MatrixXd::Identity(5, 5);
  int iterations = 0;
  ASSERT_EQ(it.Run(q.A, G, q.Q, 25, 1e-13, 0.05, P, &iterations),
            internal::WarmRiccatiIteration::Outcome::kConverged);
  EXPECT_GE(it.refactorizations(), 1);
  EXPECT_LE(it.residual_rel(), 1e-13);
  EXPECT_LE((P - Pref).norm(), 1e-10 * Pref.norm());
  // The certificate solves Acl0^T X0 + X0 Acl0 + I = 0 at some iterate's closed loop and is > 0;
  // it certifies the final closed loop (Acl^T X0 + X0 Acl < 0).
  const Eigen::MatrixXd* X0 = it.LyapunovCertificate();
  ASSERT_NE(X0, nullptr);
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(*X0).eigenvalues()(0), 0);
  const Eigen::MatrixXd Acl = q.A - G * P;
  EXPECT_LT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(Acl.transpose() * *X0 + *X0 * Acl)
                .eigenvalues()
                .maxCoeff(),
            0);
  // A nearby equation reuses the kept factorization (no refactorization).
  GameRiccatiProblem r = q;
  r.A(0, 1) += 1e-6;
  ASSERT_EQ(it.Run(r.A, G, r.Q, 25, 1e-13, 0.05, P, &iterations),
            internal::WarmRiccatiIteration::Outcome::kConverged);
  EXPECT_EQ(it.refactorizations(), 0);
  EXPECT_GE(iterations, 1);
  // A closed loop the kept certificate no longer certifies (the smallest of growing
  // perturbations of Acl for which Acl1^T X0 + X0 Acl1 is not negative definite, Acl1 still
  // Hurwitz): each refinement of the certificate with the kept operator is a chord step on
  // Acl1^T X + X Acl1 + I = 0 (its residual shrinks), the refined certificate is the one kept,
  // and a few refinements certify Acl1.
  {
    const auto max_eig = [](const Eigen::MatrixXd& S) {
      return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(S).eigenvalues().maxCoeff();
    };
    const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(5, 5);
    std::mt19937_64 rng(21);
    const Eigen::MatrixXd E = Uniform(5, 5, rng);
    bool tested = false;
    for (double delta = 1e-4; delta < 1 && !tested; delta *= 1.25) {
      const Eigen::MatrixXd Acl1 = Acl + delta * Acl.norm() / E.norm() * E;
      const Eigen::MatrixXd& X0 = *it.LyapunovCertificate();
      if (max_eig(Acl1.transpose() * X0 + X0 * Acl1) < 0) continue;  // X0 still certifies
      if (Eigen::EigenSolver<Eigen::MatrixXd>(Acl1).eigenvalues().real().maxCoeff() >= 0) break;
      tested = true;
      double residual = (Acl1.transpose() * X0 + X0 * Acl1 + I).norm();
      bool certified = false;
      for (int refinement = 0; refinement < 6 && !certified; ++refinement) {
        const Eigen::MatrixXd* X = it.RefineCertificate(Acl1);
        ASSERT_NE(X, nullptr) << "delta = " << delta << ", refinement " << refinement;
        EXPECT_EQ(it.LyapunovCertificate(), X);
        EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(*X).eigenvalues()(0), 0);
        const Eigen::MatrixXd L = Acl1.transpose() * *X + *X * Acl1;
        EXPECT_LT((L + I).norm(), 0.7 * residual) << "refinement " << refinement;
        residual = (L + I).norm();
        certified = max_eig(L) < 0;
      }
      EXPECT_TRUE(certified) << "delta = " << delta;
    }
    EXPECT_TRUE(tested) << "no perturbation defeated the certificate before Acl1 lost stability";
  }
  // From far away (a non-stabilizing start) and with no iterations allowed it does not claim
  // convergence.
  Eigen::MatrixXd bad = -10 * Pref;
  it.Invalidate();
  EXPECT_NE(it.Run(q.A, G, q.Q, 1, 1e-13, 0.05, bad, &iterations),
            internal::WarmRiccatiIteration::Outcome::kConverged);
}

}  // namespace
}  // namespace etsdre
