// Sampled validation: uniform sampling of sublevel sets, the zero-failure bound, rejection of a
// deliberately too large level set, agreement with the true region, and the ROV loop oracle.
#include "etsdre/verify/roa/roa_validation.h"

#include <gtest/gtest.h>

#include "etsdre/models/registry.h"
#include "etsdre/verify/roa/level_set.h"
#include "etsdre/verify/roa/roa_analysis.h"
#include "test_utilities.h"

namespace etsdre {
namespace {

TEST(roa_validation, ZeroFailureBoundIsBelowThreeOverN) {
  for (int n : {100, 1000, 10000}) {
    const double b = ZeroFailureBound(n, 0.95);
    EXPECT_LT(b, 3.0 / n);
    EXPECT_NEAR(std::pow(1 - b, n), 0.05, 1e-12);
  }
}

TEST(roa_validation, SamplesAreUniformInTheSublevelSet) {
  // Quadratic (exact sampler) and quartic (rejection sampler): the fraction of samples in
  // {V <= c/2} equals the area ratio, computed independently on a grid.
  Eigen::Matrix2d P;
  P << 1.5, -0.5, -0.5, 1.0;
  auto Vq = PolynomialLyapunov::Quadratic(P);
  PolynomialLyapunov Vp(2,
                        {{1.5, {2, 0}}, {-1, {1, 1}}, {1, {0, 2}}, {0.3, {4, 0}}, {0.2, {2, 2}}});
  for (const LyapunovCandidate* V : {static_cast<const LyapunovCandidate*>(Vq.get()),
                                     static_cast<const LyapunovCandidate*>(&Vp)}) {
    const double c = 2.0;
    const auto xs = SampleSublevelSet(*V, c, 20000, 11);
    int half = 0;
    for (const auto& x : xs) {
      ASSERT_LE(V->Value(x), c);
      half += V->Value(x) <= c / 2;
    }
    long in_c = 0, in_half = 0;
    const int N = 1000;
    for (int i = 0; i < N; ++i)
      for (int j = 0; j < N; ++j) {
        const Eigen::Vector2d x(-3 + 6.0 * (i + 0.5) / N, -3 + 6.0 * (j + 0.5) / N);
        const double v = V->Value(x);
        in_c += v <= c;
        in_half += v <= c / 2;
      }
    const double ratio = static_cast<double>(in_half) / in_c;
    EXPECT_NEAR(static_cast<double>(half) / xs.size(), ratio, 0.015) << V->kind();
  }
}

struct Vdp {
  std::unique_ptr<Model> model = CreateModel("vanderpol_reversed");
  ModelVectorField field{*model};
  std::unique_ptr<PolynomialLyapunov> V = LyapunovEquationCandidate(field);
  AutonomousOracle oracle{*model, {.horizon = 40}};
  double c_star = FindLevelSet(field, *V, {}).c_star;
  // min V on the true boundary (the limit cycle): the largest level inside the true region.
  double c_true() const {
    const RegionBoundary b = ComputeRegionBoundary(field, 100);
    EXPECT_TRUE(b.computed);
    double m = 1e300;
    for (const auto& x : b.points) m = std::min(m, V->Value(x));
    return m;
  }
};

TEST(roa_validation, RejectsADeliberatelyTooLargeLevelSet) {
  Vdp s;
  RoaValidationOptions o;
  const double c_true = s.c_true();
  ASSERT_GT(c_true, s.c_star);  // the proven level is inside the true region
  const LevelTrial big = TestLevel(s.oracle, *s.V, 3 * s.c_star, 300, 1, o);
  EXPECT_GT(big.failures, 0) << "{V <= 3 c*} reaches past the limit cycle";
  const LevelTrial ok = TestLevel(s.oracle, *s.V, s.c_star, 300, 2, o);
  EXPECT_EQ(ok.failures, 0);
}

TEST(roa_validation, BisectionBracketsTheTrueLevel) {
  Vdp s;
  RoaValidationOptions o;
  o.samples_at_c_star = 300;
  o.samples_per_level = 300;
  o.final_samples = 1000;
  const RoaValidationResult r = ValidateRegion(s.oracle, *s.V, s.c_star, o);
  const double c_true = s.c_true();
  EXPECT_TRUE(r.c_star_checked && r.c_star_passed);
  EXPECT_TRUE(r.final.passed());
  EXPECT_EQ(r.final.samples, 1000);
  EXPECT_GE(r.c_validated, s.c_star);
  // Sampling can only miss failures, so the validated level may exceed the true one slightly,
  // but every failure seen lies outside the true region's largest level.
  EXPECT_LT(r.c_validated, 1.05 * c_true);
  EXPECT_GT(r.c_validated, 0.9 * c_true);
  for (const auto& x : r.failures) EXPECT_GT(s.V->Value(x), c_true * (1 - 1e-9));
  EXPECT_NEAR(r.failure_probability_bound, ZeroFailureBound(1000, 0.95), 1e-15);
  std::printf(
      "reversed Van der Pol: c* = %.6f, sampled c = %.6f, true largest level %.6f, %ld runs\n",
      s.c_star, r.c_validated, c_true, r.runs);
}

TEST(roa_validation, RovLoopOracleConvergesNearTheEquilibrium) {
  const Scenario sc =
      LoadScenario(testing::SourcePath("scenarios/rov-roa.yaml"), {"roa.validation.enabled=false"});
  RoaProblem p = BuildRoaProblem(sc);
  ASSERT_TRUE(p.loop);
  // Net buoyancy leaves a steady depth offset of ~0.07 m (docs/roa.md).
  EXPECT_NEAR(p.equilibrium[2], 0.067, 0.01);
  Eigen::VectorXd g(5);
  ASSERT_TRUE(p.field->Eval(Eigen::VectorXd::Zero(5), g));
  EXPECT_LT(g.norm(), 1e-9);
  RoaValidationOptions o;
  o.threads = 2;
  const LevelTrial t = TestLevel(*p.oracle, *p.V, 0.5, 16, 3, o);
  EXPECT_EQ(t.failures, 0);
  EXPECT_THROW(ValidateRegion(*p.oracle, *p.V, NAN, RoaValidationOptions()), std::invalid_argument);
}

}  // namespace
}  // namespace etsdre
