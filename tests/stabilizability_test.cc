// Tests of the PBH stabilizability test behind the "not_stabilizable" diagnosis
// (internal::PbhAtUnstableEigenvalues, FindUnstabilizableMode): modes of known controllability
// hidden by a random orthogonal similarity (an uncontrollable unstable mode, an uncontrollable
// mode on the imaginary axis, an uncontrollable stable mode: stabilizable), a closed form of
// sigma_min, and every sigma_min against an SVD of [A - lambda I, B] written out here.
#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <complex>

#include "etsdre/synthesis/riccati/game_riccati.h"
#include "etsdre/synthesis/riccati/internal/riccati_internal.h"
#include "riccati_test_problems.h"

namespace etsdre {
namespace {

using internal::PbhAtUnstableEigenvalues;
using internal::PbhMode;
using testing::HiddenModeProblem;

constexpr double kTol = 1e-9;  // SchurRiccatiOptions::stabilizability_tolerance

/// sigma_min([A - lambda I, B]) by a full SVD of the n x (n + m) complex matrix.
double ReferenceSigmaMin(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                         std::complex<double> lambda) {
  const Eigen::Index n = A.rows();
  Eigen::MatrixXcd M(n, n + B.cols());
  M << A.cast<std::complex<double>>(), B.cast<std::complex<double>>();
  M.leftCols(n).diagonal().array() -= lambda;
  return Eigen::JacobiSVD<Eigen::MatrixXcd>(M).singularValues()(n - 1);
}

double Threshold(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
  Eigen::MatrixXd AB(A.rows(), A.cols() + B.cols());
  AB << A, B;
  return kTol * std::max(1.0, AB.norm());
}

/// Every tested eigenvalue is one of A with Re >= -tol max(1, ||A||) and Im >= 0, each such
/// eigenvalue is tested, sigma_min is an upper bound of the reference within a factor 10 (exact
/// near the threshold), and the verdict is the reference's.
void ExpectAgreesWithReference(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
  const std::vector<PbhMode> modes = PbhAtUnstableEigenvalues(A, B, kTol, false);
  const Eigen::VectorXcd eig = Eigen::EigenSolver<Eigen::MatrixXd>(A, false).eigenvalues();
  const double re_min = -kTol * std::max(1.0, A.norm());
  int expected = 0;
  for (Eigen::Index i = 0; i < eig.size(); ++i)
    if (eig(i).real() >= re_min && eig(i).imag() >= 0) ++expected;
  EXPECT_EQ(static_cast<int>(modes.size()), expected);
  const double threshold = Threshold(A, B);
  for (const PbhMode& m : modes) {
    SCOPED_TRACE(::testing::Message() << "lambda = " << m.lambda);
    EXPECT_GE(m.lambda.imag(), 0.0);
    double distance = INFINITY;
    for (Eigen::Index i = 0; i < eig.size(); ++i)
      distance = std::min(distance, std::abs(eig(i) - m.lambda));
    EXPECT_LE(distance, 1e-8 * (1 + A.norm()));
    const double ref = ReferenceSigmaMin(A, B, m.lambda);
    EXPECT_GE(m.sigma_min, ref * (1 - 1e-8) - 1e-14 * A.norm());
    EXPECT_LE(m.sigma_min, 10 * ref + threshold);
    EXPECT_EQ(m.uncontrollable, ref <= threshold) << m.sigma_min << " vs " << ref;
  }
}

TEST(stabilizability, UncontrollableUnstableModeIsFound) {
  for (const int n : {3, 12, 40}) {
    SCOPED_TRACE(n);
    const GameRiccatiProblem p =
        HiddenModeProblem(n, 1 + n / 4, Eigen::MatrixXd::Constant(1, 1, 0.7), 100 + n);
    std::complex<double> mode;
    ASSERT_TRUE(internal::FindUnstabilizableMode(p.A, p.B1, kTol, &mode));
    EXPECT_NEAR(mode.real(), 0.7, 1e-10);
    EXPECT_EQ(mode.imag(), 0.0);
    ExpectAgreesWithReference(p.A, p.B1);
    Eigen::MatrixXd P;
    const GameRiccatiSummary s = SolveGameRiccati(p, {}, &P);
    EXPECT_EQ(s.status, RiccatiStatus::kNotStabilizable) << s.BriefReport();
    EXPECT_NE(s.message.find("lambda = 0.7"), std::string::npos) << s.message;
  }
}

TEST(stabilizability, UncontrollableModeOnTheImaginaryAxisIsFound) {
  Eigen::Matrix2d rotation;
  rotation << 0, 2, -2, 0;  // eigenvalues +-2i
  for (const int n : {2, 9, 30}) {
    SCOPED_TRACE(n);
    const GameRiccatiProblem p = HiddenModeProblem(n, 1 + n / 4, rotation, 200 + n);
    std::complex<double> mode;
    ASSERT_TRUE(internal::FindUnstabilizableMode(p.A, p.B1, kTol, &mode));
    EXPECT_NEAR(mode.real(), 0.0, 1e-10);
    EXPECT_NEAR(mode.imag(), 2.0, 1e-10);  // the pair is reported by its Im > 0 member
    ExpectAgreesWithReference(p.A, p.B1);
    Eigen::MatrixXd P;
    const GameRiccatiSummary s = SolveGameRiccati(p, {}, &P);
    EXPECT_EQ(s.status, RiccatiStatus::kNotStabilizable) << s.BriefReport();
  }
}

TEST(stabilizability, UncontrollableStableModeIsStabilizable) {
  Eigen::Matrix2d stable;
  stable << -0.5, 3, -3, -0.5;  // eigenvalues -0.5 +- 3i, not reached by B1
  for (const int n : {2, 10, 40}) {
    SCOPED_TRACE(n);
    const GameRiccatiProblem p = HiddenModeProblem(n, 1 + n / 4, stable, 300 + n);
    std::complex<double> mode;
    EXPECT_FALSE(internal::FindUnstabilizableMode(p.A, p.B1, kTol, &mode)) << mode;
    for (const PbhMode& m : PbhAtUnstableEigenvalues(p.A, p.B1, kTol, false))
      EXPECT_GT(m.lambda.real(), -0.4) << "the stable uncontrollable mode is not tested";
    ExpectAgreesWithReference(p.A, p.B1);
    Eigen::MatrixXd P;
    const GameRiccatiSummary s = SolveGameRiccati(p, {}, &P);
    EXPECT_TRUE(s.ok()) << s.BriefReport();
  }
}

// A = diag(lambda, mu), B = [eps; 1]: at lambda, M M^* = [eps^2 eps; eps d^2 + 1] (d = mu -
// lambda), sigma_min^2 its smaller eigenvalue: a closed form across the threshold.
TEST(stabilizability, SigmaMinClosedForm) {
  const double lambda = 0.5, mu = 2.0, d = mu - lambda;
  for (const double eps : {1e-14, 1e-11, 1e-9, 1e-6, 1e-2, 1.0}) {
    SCOPED_TRACE(eps);
    Eigen::MatrixXd A = Eigen::Vector2d(lambda, mu).asDiagonal();
    Eigen::MatrixXd B = Eigen::Vector2d(eps, 1);
    const double tr = eps * eps + d * d + 1, det = eps * eps * d * d;
    // Smaller root of x^2 - tr x + det, written without cancellation.
    const double sigma = std::sqrt(2 * det / (tr + std::sqrt(tr * tr - 4 * det)));
    const std::vector<PbhMode> modes = PbhAtUnstableEigenvalues(A, B, kTol, false);
    ASSERT_EQ(modes.size(), 2u);
    const PbhMode& at_lambda = modes[0].lambda.real() == lambda ? modes[0] : modes[1];
    EXPECT_EQ(at_lambda.lambda, std::complex<double>(lambda, 0));
    EXPECT_GE(at_lambda.sigma_min, sigma * (1 - 1e-10));
    EXPECT_LE(at_lambda.sigma_min, 1.01 * sigma);
    EXPECT_EQ(at_lambda.uncontrollable, sigma <= Threshold(A, B));
  }
}

TEST(stabilizability, RandomPairsAgreeWithTheSvdReference) {
  for (int n = 1; n <= 24; ++n) {
    SCOPED_TRACE(n);
    const GameRiccatiProblem p = testing::RandomProblem(n, 1 + n % 3, 0, 400 + n);
    ExpectAgreesWithReference(p.A, p.B1);
    // A shifted right: every eigenvalue unstable, none uncontrollable.
    const Eigen::MatrixXd shifted = p.A + Eigen::MatrixXd::Identity(n, n);
    ExpectAgreesWithReference(shifted, p.B1);
    std::complex<double> mode;
    EXPECT_FALSE(internal::FindUnstabilizableMode(shifted, p.B1, kTol, &mode)) << mode;
  }
}

// A repeated uncontrollable eigenvalue next to a controllable copy of it: A = I (n x n), one
// input: the eigenvalue 1 has n - 1 uncontrollable directions.
TEST(stabilizability, RepeatedEigenvalue) {
  for (const int n : {2, 5}) {
    const Eigen::MatrixXd A = Eigen::MatrixXd::Identity(n, n);
    const Eigen::MatrixXd B = Eigen::MatrixXd::Ones(n, 1);
    std::complex<double> mode;
    ASSERT_TRUE(internal::FindUnstabilizableMode(A, B, kTol, &mode));
    EXPECT_EQ(mode, std::complex<double>(1, 0));
    ExpectAgreesWithReference(A, B);
  }
}

}  // namespace
}  // namespace etsdre
