// Tests of synthesis/control/hold_analysis.h: the held-interval transitions against closed forms
// and integration, the ROV trim, the pattern search against brute force and closed forms, and
// the ROV scenario's bound (numbers printed for the record).
#include "etsdre/synthesis/control/hold_analysis.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <unsupported/Eigen/MatrixFunctions>

#include "etsdre/models/registry.h"
#include "etsdre/synthesis/control/tracking_form.h"
#include "etsdre/synthesis/riccati/game_riccati.h"
#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/synthesis/simulation/loop_hold_analysis.h"
#include "test_utilities.h"

namespace etsdre {
namespace {

using etsdre::testing::RandomMatrix;
using etsdre::testing::SourcePath;

constexpr double kT = 0.2;

Eigen::MatrixXd Mat(int r, int c, std::initializer_list<double> v) {
  Eigen::MatrixXd M(r, c);
  auto it = v.begin();
  for (int i = 0; i < r; ++i)
    for (int j = 0; j < c; ++j) M(i, j) = *it++;
  return M;
}

TEST(hold_analysis, ScalarTransitionMatchesClosedForm) {
  const double a = 0.7, b = 1.3, K = 0.9;
  for (int k = 1; k <= 10; ++k) {
    const double E = std::exp(a * k * kT);
    const double expected = E - (E - 1) / a * b * K;
    const Eigen::MatrixXd Phi =
        HeldTransition(Mat(1, 1, {a}), Mat(1, 1, {b}), Mat(1, 1, {K}), k * kT);
    EXPECT_NEAR(Phi(0, 0), expected, 1e-13 * std::max(1.0, std::abs(expected))) << "k = " << k;
  }
}

/// xi' = A xi + B u with u = -K xi(0) held, by classical Runge-Kutta with `steps` steps.
Eigen::VectorXd IntegrateHeld(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                              const Eigen::MatrixXd& K, const Eigen::VectorXd& x0, double t,
                              int steps) {
  const Eigen::VectorXd u = -K * x0;
  auto f = [&](const Eigen::VectorXd& x) -> Eigen::VectorXd { return A * x + B * u; };
  Eigen::VectorXd x = x0;
  const double h = t / steps;
  for (int i = 0; i < steps; ++i) {
    const Eigen::VectorXd k1 = f(x), k2 = f(x + h / 2 * k1), k3 = f(x + h / 2 * k2),
                          k4 = f(x + h * k3);
    x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  return x;
}

// Gamma = (int_0^t e^{A s} ds) B by HeldInputResponse: the scalar closed form (e^{a t} - 1) b / a,
// and the Van Loan exponential (Eigen's Pade) for random A with ||A t||_1 from 0.05 to 8 (no to
// three squarings), to a few unit roundoffs of ||Gamma||_1; non-finite input is declined.
TEST(hold_analysis, HeldInputResponseMatchesVanLoan) {
  Eigen::MatrixXd G;
  HeldResponseWork work;
  for (double a : {-30.0, -5.0, -0.3, 0.0, 2.0, 4.9, 20.0}) {
    ASSERT_TRUE(HeldInputResponse(Mat(1, 1, {a}), Mat(1, 1, {1.3}), kT, G, work));
    const double exact = a == 0 ? 1.3 * kT : std::expm1(a * kT) * 1.3 / a;
    EXPECT_NEAR(G(0, 0), exact, 8 * 0x1p-53 * std::abs(exact)) << a;
  }
  for (int trial = 0; trial < 48; ++trial) {
    const int n = 2 + trial % 5, m = 1 + trial % 3;
    Eigen::MatrixXd A = RandomMatrix(n, n, 100 + trial), B = RandomMatrix(n, m, 200 + trial);
    const double target = 0.05 * std::pow(160.0, (trial % 8) / 7.0);  // 0.05 .. 8
    A *= target / (kT * A.cwiseAbs().colwise().sum().maxCoeff());
    ASSERT_TRUE(HeldInputResponse(A, B, kT, G, work)) << trial;
    Eigen::MatrixXd ref;
    HeldExponentials(A, B, kT, nullptr, &ref);
    EXPECT_LT((G - ref).cwiseAbs().colwise().sum().maxCoeff(),
              64 * n * 0x1p-53 * ref.cwiseAbs().colwise().sum().maxCoeff())
        << trial << " ||A t||_1 = " << target;
  }
  G = Mat(1, 1, {7.0});
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(HeldInputResponse(Mat(1, 1, {nan}), Mat(1, 1, {1.0}), kT, G, work));
  EXPECT_FALSE(HeldInputResponse(Mat(1, 1, {1.0}), Mat(1, 1, {nan}), kT, G, work));
  EXPECT_EQ(G(0, 0), 7.0);
}

TEST(hold_analysis, TwoStateTransitionMatchesRungeKutta) {
  const Eigen::MatrixXd A = Mat(2, 2, {0.0, 1.0, 2.0, -0.5});
  const Eigen::MatrixXd B = Mat(2, 1, {0.3, 1.0});
  const Eigen::MatrixXd K = Mat(1, 2, {3.0, 1.5});
  for (int k : {1, 3, 7}) {
    const Eigen::MatrixXd Phi = HeldTransition(A, B, K, k * kT);
    for (int j = 0; j < 2; ++j) {
      const Eigen::VectorXd x = IntegrateHeld(A, B, K, Eigen::VectorXd::Unit(2, j), k * kT, 4000);
      EXPECT_LT((Phi.col(j) - x).norm(), 1e-11 * std::max(1.0, x.norm())) << "k = " << k;
    }
  }
}

TEST(hold_analysis, RovTrimSatisfiesTheDynamics) {
  const auto rov = CreateModel("rov");
  for (double z : {-1.5, -2.5, -3.5}) {
    const TrimResult t = FindTrim(*rov, {2}, Eigen::VectorXd::Constant(1, z),
                                  Eigen::VectorXd::Zero(4), Eigen::VectorXd::Zero(1));
    ASSERT_TRUE(t.ok()) << t.message;
    Eigen::VectorXd f(4);
    Eigen::MatrixXd b1(4, 1), b2(4, 2);
    rov->Dynamics(t.x, t.u, Eigen::VectorXd(), f, b1, b2);
    EXPECT_LT(f.lpNorm<Eigen::Infinity>(), 1e-12);
    EXPECT_EQ(t.x(2), z);
    EXPECT_NEAR(t.x(1), 0, 1e-12);  // q = 0 (thetadot = q)
    EXPECT_EQ(t.free_states, (std::vector<int>{0, 1, 3}));
    // The depth does not enter the dynamics: a zero column of J, a zero eigenvalue.
    EXPECT_LT(t.J.col(2).norm(), 1e-12);
    EXPECT_LT(t.open_loop_eigenvalues.cwiseAbs().minCoeff(), 1e-10);
  }
}

TEST(hold_analysis, TrimReportsBadInputAndNonConvergence) {
  const auto rov = CreateModel("rov");
  const TrimResult bad = FindTrim(*rov, {7}, Eigen::VectorXd::Constant(1, 0.0),
                                  Eigen::VectorXd::Zero(4), Eigen::VectorXd::Zero(1));
  EXPECT_EQ(bad.status, HoldStatus::kInvalidInput);
  TrimOptions o;
  o.max_iterations = 1;
  const TrimResult one =
      FindTrim(*rov, {2}, Eigen::VectorXd::Constant(1, -1.0), Eigen::VectorXd::Zero(4),
               Eigen::VectorXd::Zero(1), Eigen::VectorXd(), o);
  EXPECT_EQ(one.status, HoldStatus::kNoConvergence);
  EXPECT_FALSE(one.message.empty());
}

TEST(hold_analysis, StableOpenLoopBoundIsOneOverMaxSpacing) {
  const Eigen::MatrixXd A = Mat(3, 3, {-1.0, 0.5, 0.0, -0.3, -0.8, 0.2, 0.1, 0.0, -0.5});
  const Eigen::MatrixXd B = Mat(3, 1, {0.0, 0.2, 1.0});
  const Eigen::MatrixXd K = Mat(1, 3, {0.1, 0.05, 0.2});
  HoldBoundOptions o;
  o.max_spacing = 9;
  o.max_period = 14;
  const HoldBoundResult r = FindHoldBound(A, B, K, o);
  ASSERT_TRUE(r.ok()) << r.message;
  for (double rho : r.rho_single) EXPECT_LT(rho, 1);
  ASSERT_TRUE(r.found);
  EXPECT_TRUE(r.proven);
  EXPECT_EQ(r.best.spacings, std::vector<int>{9});
  EXPECT_DOUBLE_EQ(r.best.rate, 1.0 / 9);
  EXPECT_TRUE(r.closest_below.spacings.empty());  // no rate below 1/k_max exists
}

/// Scalar x' = a x + b u, a > 0, c = b K / a > 1: phi_k = c - (c - 1) e^{a k T}. A pattern
/// contracts iff sum_i log|phi_{k_i}| < 0 (scalars commute), so
///   * a single spacing contracts iff e^{a k T} < (c + 1) / (c - 1), i.e. k <= k*;
///   * the bound is the least m / L (L <= L_max) for which the smallest sum of log|phi_k| over
///     the compositions of L into m parts is negative (a dynamic program, exact for scalars);
///   * it lies in [1 / s*, 1 / k*], s* the zero of the lower convex hull of k -> log|phi_k| (the
///     rate a pattern of unbounded period could approach).
TEST(hold_analysis, ScalarUnstableBoundMatchesClosedForm) {
  const double a = 1.0, b = 2.0, c = 1.6, K = c * a / b;
  HoldBoundOptions o;
  o.max_spacing = 20;
  o.max_period = 24;
  const HoldBoundResult r = FindHoldBound(Mat(1, 1, {a}), Mat(1, 1, {b}), Mat(1, 1, {K}), o);
  ASSERT_TRUE(r.ok()) << r.message;
  const int k_star = static_cast<int>(std::ceil(std::log((c + 1) / (c - 1)) / (a * kT))) - 1;
  std::vector<double> g(o.max_spacing + 1);
  for (int k = 1; k <= o.max_spacing; ++k) {
    const double phi = c - (c - 1) * std::exp(a * k * kT);
    g[k] = std::log(std::abs(phi));
    EXPECT_NEAR(r.rho_single[k - 1], std::abs(phi), 1e-12);
    EXPECT_EQ(r.rho_single[k - 1] < 1, k <= k_star) << "k = " << k;
  }
  // D[m][L] = min over compositions of L into m parts of sum g.
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<std::vector<double>> D(o.max_period + 1, std::vector<double>(o.max_period + 1, inf));
  D[0][0] = 0;
  double best = inf;
  for (int m = 1; m <= o.max_period; ++m)
    for (int L = m; L <= o.max_period; ++L) {
      for (int k = 1; k <= std::min(o.max_spacing, L - m + 1); ++k)
        D[m][L] = std::min(D[m][L], D[m - 1][L - k] + g[k]);
      if (D[m][L] < 0) best = std::min(best, static_cast<double>(m) / L);
    }
  double s_star = 0;  // largest p k_a + (1 - p) k_b with p g(k_a) + (1 - p) g(k_b) = 0
  for (int ka = 1; ka <= k_star; ++ka)
    for (int kb = k_star + 1; kb <= o.max_spacing; ++kb) {
      const double p = g[kb] / (g[kb] - g[ka]);
      s_star = std::max(s_star, p * ka + (1 - p) * kb);
    }
  ASSERT_TRUE(r.found);
  EXPECT_TRUE(r.proven);
  EXPECT_DOUBLE_EQ(r.best.rate, best);
  EXPECT_LE(r.best.rate, 1.0 / k_star);
  EXPECT_GE(r.best.rate, 1.0 / s_star);
  EXPECT_LT(r.best.rate, 1.0 / k_star);  // this c is chosen so that mixing spacings pays
  std::printf("scalar: k* = %d, s* = %.4f, bound %.4f (1/k* = %.4f)\n", k_star, s_star, r.best.rate,
              1.0 / k_star);
}

/// Every composition of every L <= L_max (parts <= k_max): the least rate m / L with
/// rho(Phi_{k_m} ... Phi_{k_1}) < 1, and the smallest rho at that rate.
std::pair<double, double> BruteForceBound(const std::vector<Eigen::MatrixXd>& Phi, int L_max) {
  const int k_max = static_cast<int>(Phi.size());
  double best_rate = 2, best_rho = 0;
  for (int L = 1; L <= L_max; ++L)
    for (unsigned mask = 0; mask < (1u << (L - 1)); ++mask) {
      std::vector<int> parts{1};
      for (int i = 0; i < L - 1; ++i) {
        if (mask >> i & 1u)
          parts.push_back(1);
        else
          ++parts.back();
      }
      if (*std::max_element(parts.begin(), parts.end()) > k_max) continue;
      Eigen::MatrixXd P = Eigen::MatrixXd::Identity(Phi[0].rows(), Phi[0].cols());
      for (int k : parts) P = Phi[k - 1] * P;
      const double rho = SpectralRadius(P), rate = static_cast<double>(parts.size()) / L;
      if (rho >= 1) continue;
      if (rate < best_rate - 1e-15)
        best_rate = rate, best_rho = rho;
      else if (std::abs(rate - best_rate) <= 1e-15)
        best_rho = std::min(best_rho, rho);
    }
  return {best_rate, best_rho};
}

TEST(hold_analysis, PatternSearchAgreesWithBruteForce) {
  int nontrivial = 0;
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    // An unstable A, a continuous LQR gain: short holds contract, long ones do not.
    const Eigen::MatrixXd A = RandomMatrix(3, 3, seed) + 0.4 * Eigen::MatrixXd::Identity(3, 3);
    const Eigen::MatrixXd B = RandomMatrix(3, 1, seed + 100);
    GameRiccatiProblem p{A,
                         B,
                         Eigen::MatrixXd::Zero(3, 0),
                         Eigen::MatrixXd::Identity(3, 3),
                         Eigen::MatrixXd::Identity(1, 1),
                         std::numeric_limits<double>::infinity()};
    Eigen::MatrixXd P;
    if (!SolveGameRiccati(p, {}, &P).ok()) continue;
    const Eigen::MatrixXd K = B.transpose() * P;
    HoldBoundOptions o;
    o.sampling_time = 0.25;
    o.max_spacing = 12;
    o.max_period = 12;
    std::vector<Eigen::MatrixXd> Phi;
    for (int k = 1; k <= o.max_spacing; ++k) Phi.push_back(HeldTransition(A, B, K, k * 0.25));
    const HoldBoundResult r = FindHoldBound(Phi, o);
    ASSERT_TRUE(r.ok()) << r.message;
    const auto [rate, rho] = BruteForceBound(Phi, o.max_period);
    if (rate > 1) {
      EXPECT_FALSE(r.found) << "seed " << seed;
      continue;
    }
    ASSERT_TRUE(r.found) << "seed " << seed;
    EXPECT_DOUBLE_EQ(r.best.rate, rate) << "seed " << seed;
    // The search multiplies the canonical rotation, brute force every rotation: the same
    // eigenvalues up to rounding, which grows with the norms of the products (~1e4 here).
    EXPECT_NEAR(r.best.spectral_radius, rho, 1e-7) << "seed " << seed;
    if (rate > 1.0 / o.max_spacing + 1e-12) ++nontrivial;
  }
  EXPECT_GE(nontrivial, 3);  // the examples exercise mixed patterns, not only 1 / k_max
}

TEST(hold_analysis, SearchReportsTruncationAndBadOptions) {
  std::vector<Eigen::MatrixXd> Phi(4, Mat(1, 1, {2.0}));
  HoldBoundOptions o;
  o.max_spacing = 4;
  o.max_period = 10;
  o.max_leaves = 3;
  const HoldBoundResult t = FindHoldBound(Phi, o);
  EXPECT_EQ(t.status, HoldStatus::kTruncated);
  EXPECT_FALSE(t.proven);
  o.max_leaves = 1'000'000;
  const HoldBoundResult none = FindHoldBound(Phi, o);
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none.found);
  EXPECT_TRUE(none.proven);   // nothing contracts, and every pattern was excluded
  EXPECT_GT(none.pruned, 0);  // |det| = 2^m >= 1 prunes every branch
  o.max_spacing = 3;          // Phi has 4 entries
  EXPECT_EQ(FindHoldBound(Phi, o).status, HoldStatus::kInvalidInput);
  o.contraction_margin = 1;
  std::string error;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_FALSE(error.empty());
}

std::string Pattern(const HoldPattern& p) {
  std::string s = "(";
  for (size_t i = 0; i < p.spacings.size(); ++i) {
    if (i > 0) s += ',';
    s += std::to_string(p.spacings[i]);
  }
  return s + ")";
}

/// The ROV scenario's loop at the set-point z* (AnalyzeLoopHold: trim, frozen SDRE gain, the SDRE
/// loop's own equilibrium and the law's linearization there, and both bounds over periods up to
/// max_period).
LoopHoldAnalysis AnalyzeRov(double z_star, int max_period = 30) {
  const Scenario s = LoadScenario(SourcePath("scenarios/rov-paper.yaml"));
  const BuiltLoop loop = BuildLoop(s);
  LoopHoldOptions o;
  o.bound.max_spacing = o.bound.max_period = max_period;
  return AnalyzeLoopHold(loop.spec, z_star, o);
}

void PrintBound(const char* what, const HoldBoundResult& b) {
  std::printf("  %s rho(Phi_k):", what);
  for (size_t k = 0; k < b.rho_single.size(); ++k)
    std::printf("%s %2zu:%.4f", k % 6 == 0 ? "\n   " : "", k + 1, b.rho_single[k]);
  std::printf("\n  %s bound: found %d proven %d rate %.4f pattern %s rho %.6f\n", what, b.found,
              b.proven, b.best.rate, Pattern(b.best).c_str(), b.best.spectral_radius);
  std::printf("  %s closest below: rate %.4f pattern %s rho %.6f; leaves %lld pruned %lld\n", what,
              b.closest_below.rate, Pattern(b.closest_below).c_str(),
              b.closest_below.spectral_radius, b.leaves, b.pruned);
}

void PrintAnalysis(double z, const LoopHoldAnalysis& r) {
  const double deg = 180 / M_PI;
  std::printf("z* = %.1f: trim w = %.6f m/s, q = %.2g, theta = %.4f deg, u = %.4f deg\n", z,
              r.trim.x(0), r.trim.x(1), r.trim.x(3) * deg, r.trim.u(0) * deg);
  std::printf("  open-loop eigenvalues:");
  for (const auto& e : r.trim.open_loop_eigenvalues) std::printf(" %.4f%+.4fi", e.real(), e.imag());
  std::printf("\n  gamma scenario %.6g, used %.6g (raised %d), u~_c at trim = %.4g\n",
              r.gamma_scenario, r.gain.gamma, r.gain.raised_gamma, r.gain.candidate(0));
  std::printf("  frozen K =");
  for (int j = 0; j < r.gain.K.cols(); ++j) std::printf(" %.17g", r.gain.K(0, j));
  std::printf("\n  SDRE equilibrium: z = %.6f (offset %.4g m), theta = %.4f deg, u = %.4f deg\n",
              r.equilibrium.x(2), r.equilibrium.x(2) - z, r.equilibrium.x(3) * deg,
              r.equilibrium.u(0) * deg);
  std::printf("  law K =");
  for (int j = 0; j < r.law.K.cols(); ++j) std::printf(" %.6g", r.law.K(0, j));
  std::printf("\n");
}

TEST(hold_analysis, RovScenarioBound) {
  const double deg = 180 / M_PI;
  const LoopHoldAnalysis ref = AnalyzeRov(-2.5);
  ASSERT_TRUE(ref.ok()) << ref.message;
  ASSERT_TRUE(ref.trim.ok()) << ref.trim.message;
  ASSERT_TRUE(ref.gain.ok()) << ref.gain.message;
  ASSERT_TRUE(ref.equilibrium.ok()) << ref.equilibrium.message;
  ASSERT_TRUE(ref.law.ok()) << ref.law.message;
  PrintAnalysis(-2.5, ref);
  // Claim (a): open-loop unstable at the trim, +0.81 and +0.32 1/s at a fin angle of -6.7 deg.
  EXPECT_NEAR(ref.trim.u(0) * deg, -6.661, 1e-3);
  EXPECT_NEAR(ref.trim.open_loop_eigenvalues(0).real(), 0.8086, 1e-4);
  EXPECT_NEAR(ref.trim.open_loop_eigenvalues(1).real(), 0.3248, 1e-4);
  EXPECT_FALSE(ref.gain.raised_gamma);  // the scenario's gamma is admissible at the trim
  // The SDRE law does not rest at the trim: u~_c != 0 there; its equilibrium is 6.7 cm shallower.
  EXPECT_GT(std::abs(ref.gain.candidate(0)), 0.05);
  EXPECT_NEAR(ref.equilibrium.x(2) + 2.5, 0.0672, 1e-4);
  // The depth enters neither the dynamics nor the SDC: every set-point gives the same loop.
  for (double z : {-1.5, -3.5}) {
    const LoopHoldAnalysis r = AnalyzeRov(z, /*max_period=*/8);
    ASSERT_TRUE(r.ok()) << r.message;
    EXPECT_LT((r.A - ref.A).norm(), 1e-12) << "z* = " << z;
    EXPECT_LT((r.gain.K - ref.gain.K).norm(), 1e-9) << "z* = " << z;
    EXPECT_NEAR(r.equilibrium.x(2) - z, ref.equilibrium.x(2) + 2.5, 1e-9) << "z* = " << z;
    EXPECT_LT((r.law.K - ref.law.K).norm(), 1e-5) << "z* = " << z;
  }
  const HoldBoundResult& frozen = ref.frozen;  // T = 0.2 s, k_max = L_max = 30
  const HoldBoundResult& law = ref.law_bound;
  HoldBoundOptions o;
  o.max_spacing = o.max_period = 25;
  const HoldBoundResult frozen25 = FindHoldBound(ref.A, ref.B, ref.gain.K, o);
  PrintBound("frozen", frozen);
  PrintBound("law", law);
  PrintBound("frozen L_max=25", frozen25);
  for (const HoldBoundResult* b : {&frozen, &law, &frozen25}) {
    ASSERT_TRUE(b->ok() && b->found) << b->message;
    EXPECT_TRUE(b->proven);
    EXPECT_LT(b->rho_single[0], 1);  // periodic transmission contracts
    EXPECT_GT(b->rho_single[1], 1);  // a hold of two samples alone does not
  }
  // Claim (b): 28 % is the bound of the periods <= 25 only; periods <= 30 go lower.
  EXPECT_DOUBLE_EQ(frozen25.best.rate, 7.0 / 25);
  EXPECT_DOUBLE_EQ(frozen.best.rate, 7.0 / 29);
  EXPECT_EQ(frozen.best.spacings, (std::vector<int>{13, 1, 1, 10, 1, 1, 2}));
  EXPECT_DOUBLE_EQ(law.best.rate, 3.0 / 13);
}

}  // namespace
}  // namespace etsdre
