// The n-dimensional volumes of the ROA analysis (roa_analysis.h): the grid count of a sublevel
// set's component against the closed-form volume of an ellipsoid and of a 4-ball, and the
// sampled volume of a region known in closed form (the unit ball, the region of attraction of
// x' = -x + |x|^2 x) within its binomial standard error, independent of the thread count.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>

#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/verify/roa/roa_analysis.h"

namespace etsdre {
namespace {

// x' = -x + |x|^2 x in 3-D: V = |x|^2 decreases exactly inside the unit ball, whose boundary is
// a sphere of equilibria; the region of attraction of the origin is the open unit ball.
const char* kBall = R"(
name: ball3
model:
  name: ball3
  states: [x1, x2, x3]
  f:
    - -x1 + x1*(x1^2 + x2^2 + x3^2)
    - -x2 + x2*(x1^2 + x2^2 + x3^2)
    - -x3 + x3*(x1^2 + x2^2 + x3^2)
roa:
  candidate: lyapunov_equation
  level_set: {domain: {lower: [-1.5, -1.5, -1.5], upper: [1.5, 1.5, 1.5]}}
  validation: {enabled: false, horizon: 30}
  slices: [[x1, x2]]
)";

TEST(roa_volume, GridCountOfAnEllipsoidAndABallMatchesTheClosedForm) {
  // {x^T P x < c}: volume (4 pi / 3) c^{3/2} / sqrt(det P).
  Eigen::Matrix3d P;
  P << 2, 0.5, 0, 0.5, 1, 0.2, 0, 0.2, 3;
  const auto V = PolynomialLyapunov::Quadratic(P);
  const double c = 1.5;
  const double exact = 4 * M_PI / 3 * std::pow(c, 1.5) / std::sqrt(P.determinant());
  const std::vector<double> lo(3, -2), hi(3, 2);
  EXPECT_EQ(VolumeGridCells(3), 128);
  const double grid = SublevelComponentVolume(*V, c, lo, hi, VolumeGridCells(3));
  EXPECT_NEAR(grid / exact, 1, 3e-3) << grid << " vs " << exact;
  // A thin set in a large box (the Hachicho system's Lyapunov-equation V at its certified
  // level: semi-axes 0.116 to 1.17 in [-3, 3]^3): the recount on its bounding box resolves it.
  Eigen::Matrix3d H;
  H << 16.736006910961112, -17.193506910961112, 0.5464480874316939, -17.193506910961112,
      35.34056573449053, -17.693506910961112, 0.5464480874316939, -17.693506910961112,
      18.193506910961112;
  const double ch = 0.712262;
  const double thin =
      SublevelComponentVolume(*PolynomialLyapunov::Quadratic(H), ch, std::vector<double>(3, -3),
                              std::vector<double>(3, 3), VolumeGridCells(3));
  const double thin_exact = 4 * M_PI / 3 * std::pow(ch, 1.5) / std::sqrt(H.determinant());
  EXPECT_NEAR(thin / thin_exact, 1, 3e-3) << thin << " vs " << thin_exact;
  // The box clips the set: {|x|^2 < 4} in [-1, 1]^3 is the whole box.
  const auto B = PolynomialLyapunov::Quadratic(Eigen::Matrix3d::Identity());
  EXPECT_DOUBLE_EQ(SublevelComponentVolume(*B, 4, {-1, -1, -1}, {1, 1, 1}, 40), 8.0);
  // 4-D: the unit ball's volume pi^2 / 2.
  const auto B4 = PolynomialLyapunov::Quadratic(Eigen::Matrix4d::Identity());
  const int N4 = VolumeGridCells(4);
  EXPECT_EQ(N4, 38);
  const double v4 = SublevelComponentVolume(*B4, 1, std::vector<double>(4, -1.2),
                                            std::vector<double>(4, 1.2), N4);
  EXPECT_NEAR(v4 / (M_PI * M_PI / 2), 1, 2e-2) << v4;
  // Outside the origin's cell: nothing.
  EXPECT_EQ(SublevelComponentVolume(*B, 1e-9, lo, hi, 128), 0.0);
}

TEST(roa_volume, SampledVolumeOfTheUnitBallIsWithinItsStandardError) {
  RoaProblem p = BuildRoaProblem(LoadScenarioText(kBall, "ball3.yaml"));
  const std::vector<double> lo(3, -1.5), hi(3, 1.5);
  const int N = 600;
  const SampledVolume s = SampleRegionVolume(*p.oracle, lo, hi, N, 7, 2);
  const double exact = 4 * M_PI / 3, box = 27;
  ASSERT_EQ(s.samples, N);
  const double f = static_cast<double>(s.converged) / N;
  EXPECT_DOUBLE_EQ(s.volume, box * f);
  EXPECT_DOUBLE_EQ(s.standard_error, box * std::sqrt(f * (1 - f) / N));
  // sigma = 27 sqrt(0.155 * 0.845 / 600) = 0.40: a wrong box, a biased draw or a wrong
  // convergence verdict moves the estimate by more than 4 sigma.
  EXPECT_NEAR(s.volume, exact, 4 * s.standard_error) << s.volume << " +- " << s.standard_error;
  EXPECT_GT(s.standard_error, 0.3);
  EXPECT_LT(s.standard_error, 0.5);
  // The same draws on one thread: identical (a prefix of them, to keep the test short).
  EXPECT_EQ(SampleRegionVolume(*p.oracle, lo, hi, 100, 7, 1).converged,
            SampleRegionVolume(*p.oracle, lo, hi, 100, 7, 2).converged);
  // Another seed (sample i uses SplitMix64(seed + i): seeds far apart share no draw): another
  // estimate, also within the error.
  const SampledVolume other = SampleRegionVolume(*p.oracle, lo, hi, N, 1000003, 2);
  EXPECT_NE(other.converged, s.converged);
  EXPECT_NEAR(other.volume, exact, 4 * other.standard_error);
}

TEST(roa_volume, RunRoaReportsCertifiedAndSampledVolumesInThreeDimensions) {
  RoaProblem p = BuildRoaProblem(
      LoadScenarioText(kBall, "ball3.yaml",
                       // A 5 % gap: the level c* = 1/2 touches a sphere of
                       // equilibria, where Vdot's margin vanishes and the
                       // boxes needed grow without bound.
                       {"roa.true_region_samples=400", "roa.certificate.relative_gap=0.05",
                        "roa.certificate.max_boxes=20000"}));
  const RoaReport r = RunRoa(p);
  ASSERT_EQ(r.level.status, LevelSetStatus::kOk) << r.level.message;
  // P = I / 2 from A^T P + P A = -I (A = -I), c* = 1/2: {V < c*} is the unit ball.
  EXPECT_NEAR(r.level.c_star, 0.5, 1e-6);
  EXPECT_NEAR(r.optimized_area / (4 * M_PI / 3), 1, 3e-3);
  ASSERT_TRUE(r.certificate.ran) << r.certificate.reason;
  const double c = r.certificate.certified_c;
  EXPECT_GE(c, r.level.c_star * (1 - 0.05 * (1 + 1e-9)));
  EXPECT_LE(c, 0.5);
  EXPECT_NEAR(r.certified_area / (4 * M_PI / 3 * std::pow(c / 0.5, 1.5)), 1, 3e-3);
  EXPECT_EQ(r.true_region_sampled.samples, 400);
  EXPECT_EQ(r.boundary_area, r.true_region_sampled.volume);
  EXPECT_NEAR(r.boundary_area, 4 * M_PI / 3, 4 * r.true_region_sampled.standard_error);
}

}  // namespace
}  // namespace etsdre
