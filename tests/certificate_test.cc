// The interval certificate (verify/roa/certificate.h): it proves levels below the exact c*,
// refuses levels above it, catches wrong derivative enclosures, and its interval extensions
// enclose the point values of every built-in model.
#include "etsdre/verify/roa/certificate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "etsdre/models/registry.h"
#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/verify/roa/level_set.h"
#include "etsdre/verify/roa/lyapunov_candidate.h"
#include "etsdre/verify/roa/roa_analysis.h"
#include "test_utilities.h"

namespace etsdre {
namespace {

bool Contains(const Interval& i, double x) { return i.lower() <= x && x <= i.upper(); }

Box MakeBox(std::initializer_list<std::pair<double, double>> b) {
  Box X;
  for (auto [lo, hi] : b) X.emplace_back(lo, hi);
  return X;
}

CertificateOptions TestOptions() {
  CertificateOptions o;
  o.max_boxes = 50000;
  return o;
}

struct Cubic {
  std::unique_ptr<Model> model = CreateModel("cubic_1d");
  std::unique_ptr<IntervalField> g = MakeModelIntervalField(*model);
  std::unique_ptr<PolynomialLyapunov> V =
      PolynomialLyapunov::Quadratic(Eigen::MatrixXd::Identity(1, 1));
  PolynomialIntervalCandidate Vi{*V};
  Box domain = MakeBox({{-3, 3}});
};

CertificateOptions ComponentOptions() {
  CertificateOptions o = TestOptions();
  o.region = "component";
  return o;
}

// c = 0.99 certified and c = 1.01 refused with a counterexample on V = x^2 (exact c* = 1).
void CheckCubicAroundOne(const CertificateOptions& o) {
  Cubic s;
  ASSERT_TRUE(s.g);
  const BallProof ball = ProveBall(*s.g, s.Vi, 0.5);
  ASSERT_TRUE(ball.proven) << ball.reason;
  const LevelAttempt below = CertifyLevel(*s.g, s.Vi, 0.99, s.domain, 0.5, o);
  EXPECT_EQ(below.verdict, CertificateVerdict::kCertified) << below.reason;
  // c* = 1 exactly (equilibria at +-1): 1 % above must be refused with a counterexample.
  const LevelAttempt above = CertifyLevel(*s.g, s.Vi, 1.01, s.domain, 0.5, o);
  EXPECT_EQ(above.verdict, CertificateVerdict::kRefuted) << above.reason;
  ASSERT_EQ(above.counterexample.size(), 1u);
  const double x = above.counterexample[0];
  EXPECT_LE(x * x, 1.01);
  EXPECT_GE(2 * x * (-x + x * x * x), 0.0);
}

TEST(certificate, CubicLevelBelowOneIsCertifiedAndAboveIsRefused) {
  CheckCubicAroundOne(TestOptions());
}

TEST(certificate, CubicBisectionReachesTheExactLevel) {
  Cubic s;
  const RoaCertificate r = CertifyRegion(*s.g, s.Vi, 1.0, s.domain, TestOptions());
  ASSERT_TRUE(r.ball.proven) << r.reason;
  EXPECT_LE(r.certified_c, 1.0);
  EXPECT_GE(r.certified_c, 1.0 - 1e-3);
  EXPECT_LE(r.relative_gap, 1e-3 * (1 + 1e-9));
  // Started above the truth (c* = 1.2): the bisection still stays below 1.
  const RoaCertificate high = CertifyRegion(*s.g, s.Vi, 1.2, s.domain, TestOptions());
  EXPECT_LE(high.certified_c, 1.0);
  EXPECT_GE(high.certified_c, 0.99);
  EXPECT_LE(high.c_refuted, 1.2);
}

TEST(certificate, BallProofFailsWhereTheClaimIsFalse) {
  Cubic s;
  // Vdot = -2 x^2 (1 - x^2) > 0 for |x| > 1: no ball of radius 1.5 can be proven.
  EXPECT_FALSE(ProveBall(*s.g, s.Vi, 1.5).proven);
}

struct VdpReversed {
  std::unique_ptr<Model> model = CreateModel("vanderpol_reversed");
  ModelVectorField field{*model};
  std::unique_ptr<IntervalField> g = MakeModelIntervalField(*model);
  std::unique_ptr<PolynomialLyapunov> V = LyapunovEquationCandidate(field);
  PolynomialIntervalCandidate Vi{*V};
  Box domain = MakeBox({{-4, 4}, {-4, 4}});
};

// 0.99 c* certified and 1.01 c* refused on the Lyapunov-equation V of the reversed oscillator.
void CheckVanDerPolAroundCStar(const CertificateOptions& o) {
  VdpReversed s;
  LevelSetOptions lo;
  lo.domain_lower = {-4, -4};
  lo.domain_upper = {4, 4};
  const LevelSetResult l = FindLevelSet(s.field, *s.V, lo);
  ASSERT_EQ(l.status, LevelSetStatus::kOk);
  const BallProof ball = ProveBall(*s.g, s.Vi, 0.25);
  ASSERT_TRUE(ball.proven) << ball.reason;
  const LevelAttempt below = CertifyLevel(*s.g, s.Vi, 0.99 * l.c_star, s.domain, 0.25, o);
  EXPECT_EQ(below.verdict, CertificateVerdict::kCertified) << below.reason;
  const LevelAttempt above = CertifyLevel(*s.g, s.Vi, 1.01 * l.c_star, s.domain, 0.25, o);
  EXPECT_EQ(above.verdict, CertificateVerdict::kRefuted) << above.reason;
}

TEST(certificate, ReversedVanDerPolOnePercentAboveCStarIsRefused) {
  CheckVanDerPolAroundCStar(TestOptions());
}

TEST(certificate, ComponentModeRefusesOnePercentAboveTheExactLevel) {
  // {V <= c} is one convex set here: its component is the whole set.
  CheckCubicAroundOne(ComponentOptions());
  CheckVanDerPolAroundCStar(ComponentOptions());
}

TEST(certificate, ComponentTouchingTheDomainBoundaryIsRefused) {
  Cubic s;
  const Box domain = MakeBox({{-0.8, 0.8}});
  const auto o = ComponentOptions();
  // {x^2 <= 0.5} = [-0.707, 0.707] lies inside the domain; {x^2 <= 0.7} reaches past +-0.8.
  EXPECT_EQ(CertifyLevel(*s.g, s.Vi, 0.5, domain, 0.25, o).verdict, CertificateVerdict::kCertified);
  const LevelAttempt out = CertifyLevel(*s.g, s.Vi, 0.7, domain, 0.25, o);
  EXPECT_EQ(out.verdict, CertificateVerdict::kRefuted) << out.reason;
  ASSERT_EQ(out.counterexample.size(), 1u);
  EXPECT_EQ(std::abs(out.counterexample[0]), 0.8);
  EXPECT_NE(out.reason.find("boundary"), std::string::npos) << out.reason;
}

// x' = -x + x^3 (region of attraction (-1, 1)) with V = x^2 (x - 2)^2: a second basin at
// x = 2, outside the region (Vdot > 0 just right of 2), so every {V <= c} with c > 0 has a
// component there; the origin's component is [1 - sqrt(1 + sqrt c), 1 - sqrt(1 - sqrt c)] for
// c < 1 (where Vdot < 0 but at 0), and it joins the other one at x = 1, V = 1.
struct TwoBasins {
  std::unique_ptr<Model> model = CreateModel("cubic_1d");
  ModelVectorField field{*model};
  std::unique_ptr<IntervalField> g = MakeModelIntervalField(*model);
  PolynomialLyapunov V{1, {{4, {2}}, {-4, {3}}, {1, {4}}}};
  PolynomialIntervalCandidate Vi{V};
  Box domain = MakeBox({{-3, 3}});
  static double Left(double c) { return 1 - std::sqrt(1 + std::sqrt(c)); }
  static double Right(double c) { return 1 - std::sqrt(1 - std::sqrt(c)); }
};

TEST(certificate, SeparateValleyFailsTheWholeSetAndNotTheOriginsComponent) {
  TwoBasins s;
  const double c = 0.9;
  CertificateOptions whole = TestOptions();
  const LevelAttempt w = CertifyLevel(*s.g, s.Vi, c, s.domain, 0.1, whole);
  ASSERT_EQ(w.verdict, CertificateVerdict::kRefuted) << w.reason;
  EXPECT_GT(w.counterexample[0], 1.5);  // in the valley around 2
  const LevelAttempt k = CertifyLevel(*s.g, s.Vi, c, s.domain, 0.1, ComponentOptions());
  ASSERT_EQ(k.verdict, CertificateVerdict::kCertified) << k.reason;
  EXPECT_GT(k.component.bad_outside, 0);
  // The boxes of the component cover the origin's component [a, b] of {V <= c} and nothing of
  // the other one ([1 + sqrt(1 - sqrt c), 1 + sqrt(1 + sqrt c)]), and stay inside (-1, 1).
  const double a = TwoBasins::Left(c), b = TwoBasins::Right(c);
  const BoxIndex K(s.domain, k.component.component);
  for (int i = 0; i <= 1000; ++i) EXPECT_TRUE(K.Contains({a + (b - a) * i / 1000.0}));
  double lo = 0, hi = 0;
  for (const Box& X : k.component.component) {
    lo = std::min(lo, X[0].lower());
    hi = std::max(hi, X[0].upper());
  }
  EXPECT_GT(lo, -1);
  EXPECT_LT(hi, 1);
  EXPECT_LT(hi, 1 + std::sqrt(1 - std::sqrt(c)));
  // The certified length counts that component only: b - a to the grid's resolution.
  const double length = SublevelComponentVolume(s.V, c, {-3}, {3}, 4000, &K);
  EXPECT_NEAR(length, b - a, 2 * 6.0 / 4000);
  // Above the merge at V = 1 the component holds the valley: refused.
  EXPECT_NE(CertifyLevel(*s.g, s.Vi, 1.01, s.domain, 0.1, ComponentOptions()).verdict,
            CertificateVerdict::kCertified);
}

TEST(certificate, ComponentLevelSearchReachesTheMergeLevel) {
  TwoBasins s;
  // The optimizers see the valley (V = 0 at x = 2); the grid flood of the origin's component
  // stops at the merge (V = 1 at x = 1), just past which lies x > 2 with Vdot > 0.
  const ComponentLevel cl = FindComponentLevel(s.V, s.field, {-3}, {3}, 6000, 1e-3);
  ASSERT_TRUE(cl.found);
  EXPECT_EQ(cl.stop, "Vdot >= 0");
  EXPECT_NEAR(cl.c, 1.0, 1e-4);
  EXPECT_GT(cl.point[0], 2.0);
  EXPECT_LT(cl.JoinAt({0.5}), 1.0);
  EXPECT_GE(cl.JoinAt({2.5}), cl.c);
  const JoinLevel join = [&](const std::vector<double>& x) { return cl.JoinAt(x); };
  const RoaCertificate r = CertifyRegion(*s.g, s.Vi, cl.c, s.domain, ComponentOptions(), {}, join);
  ASSERT_TRUE(r.ball.proven) << r.reason;
  EXPECT_LT(r.certified_c, 1.0);
  EXPECT_GE(r.certified_c, 0.99);
  EXPECT_FALSE(r.component.empty());
  const RoaCertificate w = CertifyRegion(*s.g, s.Vi, cl.c, s.domain, TestOptions());
  EXPECT_LT(w.certified_c, 1e-3);
}

// A candidate whose gradient enclosure is wrong (negated: Vdot would look negative everywhere).
class WrongGradient final : public IntervalCandidate {
 public:
  explicit WrongGradient(const IntervalCandidate& v) : v_(v) {}
  int dim() const override { return v_.dim(); }
  Interval Value(const Box& x) const override { return v_.Value(x); }
  void Gradient(const Box& x, Interval* g) const override {
    v_.Gradient(x, g);
    for (int i = 0; i < dim(); ++i) g[i] = -g[i];
  }
  void Hessian(const Box& x, Interval* H) const override { v_.Hessian(x, H); }

 private:
  const IntervalCandidate& v_;
};

// A field whose Jacobian enclosure is scaled by 1/2.
class WrongJacobian final : public IntervalField {
 public:
  explicit WrongJacobian(const IntervalField& g) : g_(g) {}
  int dim() const override { return g_.dim(); }
  void Enclose(const Box& x, Interval* g, Interval* J) const override {
    g_.Enclose(x, g, J);
    for (int i = 0; i < dim() * dim(); ++i) J[i] = J[i] * 0.5;
  }

 private:
  const IntervalField& g_;
};

TEST(certificate, WrongGradientIsCaught) {
  Cubic s;
  const WrongGradient bad(s.Vi);
  const LevelAttempt a = CertifyLevel(*s.g, bad, 1.5, s.domain, 0.5, TestOptions());
  EXPECT_EQ(a.verdict, CertificateVerdict::kInconsistent) << a.reason;
  VdpReversed v;
  const WrongGradient bad2(v.Vi);
  EXPECT_EQ(CertifyLevel(*v.g, bad2, 3.0, v.domain, 0.25, TestOptions()).verdict,
            CertificateVerdict::kInconsistent);
  const WrongJacobian badJ(*v.g);
  const LevelAttempt j = CertifyLevel(badJ, v.Vi, 2.0, v.domain, 0.25, TestOptions());
  EXPECT_EQ(j.verdict, CertificateVerdict::kInconsistent) << j.reason;
}

TEST(certificate, EnclosuresContainPointValuesOfEveryModel) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  for (const auto& name : BuiltinModelNames()) {
    auto model = CreateModel(name);
    auto g = MakeModelIntervalField(*model);
    ASSERT_TRUE(g) << name;
    const int n = model->num_states();
    std::vector<Interval> ge(n), Je(n * n);
    Eigen::VectorXd x(n), f(n);
    Eigen::MatrixXd J(n, n);
    for (int trial = 0; trial < 200; ++trial) {
      Box X;
      Eigen::VectorXd lo(n), w(n);
      for (int i = 0; i < n; ++i) {
        lo[i] = -4 + 8 * u(rng);
        w[i] = trial % 2 ? 1e-6 * u(rng) : 2 * u(rng);
        X.emplace_back(lo[i], lo[i] + w[i]);
      }
      g->Enclose(X, ge.data(), Je.data());
      for (int k = 0; k < 20; ++k) {
        for (int i = 0; i < n; ++i) x[i] = std::min(lo[i] + w[i] * u(rng), X[i].upper());
        model->Drift(x, f);
        model->DriftJacobian(x, J);
        for (int i = 0; i < n; ++i) {
          ASSERT_TRUE(Contains(ge[i], f[i])) << name << " f" << i;
          for (int j = 0; j < n; ++j) ASSERT_TRUE(Contains(Je[i * n + j], J(i, j))) << name;
        }
      }
    }
  }
}

// On 200 boxes in [-4, 4]^2 (half of them of width 1e-6, the others up to `width`), the
// enclosures of V, grad V and Hess V by Vi contain the point values of V at 20 points each.
void ExpectEnclosesPointValues(const LyapunovCandidate& V, const IntervalCandidate& Vi,
                               std::uint64_t seed, double width) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  Interval ge[2], He[4];
  Eigen::Vector2d x, grad;
  Eigen::Matrix2d H;
  for (int trial = 0; trial < 200; ++trial) {
    const double w = trial % 2 ? 1e-6 : width * u(rng);
    const double a = -4 + (8 - w) * u(rng), b = -4 + (8 - w) * u(rng);
    const Box X = MakeBox({{a, a + w}, {b, b + w}});
    const Interval ve = Vi.Value(X);
    Vi.Gradient(X, ge);
    Vi.Hessian(X, He);
    for (int k = 0; k < 20; ++k) {
      x << std::min(a + w * u(rng), X[0].upper()), std::min(b + w * u(rng), X[1].upper());
      V.Gradient(x, grad);
      V.Hessian(x, H);
      ASSERT_TRUE(Contains(ve, V.Value(x))) << x.transpose();
      for (int i = 0; i < 2; ++i) {
        ASSERT_TRUE(Contains(ge[i], grad[i])) << x.transpose();
        for (int j = 0; j < 2; ++j) ASSERT_TRUE(Contains(He[2 * i + j], H(i, j)));
      }
    }
  }
}

// The degree-8 fitted V of scenarios/roa/vanderpol-reversed-fitted-degree4.yaml (m(x) of degree
// 1..4; a smaller fit here): its interval enclosures of V, grad V and Hess V contain the point
// values, the certified level lies below min V on the true boundary (the limit cycle, computed
// independently by the time-reversed flow), a level 1 % above the optimized c* is refused with
// a counterexample, and a wrong gradient is caught.
TEST(certificate, DegreeFourFitIsEnclosedAndItsCertificateCanFail) {
  const Scenario sc =
      LoadScenario(testing::SourcePath("scenarios/roa/vanderpol-reversed-fitted-degree4.yaml"),
                   {"roa.fit.samples=200", "roa.fit.held_out=20", "roa.fit.rounds=0",
                    "roa.level_set.starts=8", "roa.validation.enabled=false"});
  const RoaProblem p = BuildRoaProblem(sc);
  const auto* V = dynamic_cast<const PolynomialLyapunov*>(p.V.get());
  ASSERT_NE(V, nullptr);
  ASSERT_EQ(V->degree(), 8);
  const PolynomialIntervalCandidate Vi(*V);
  ExpectEnclosesPointValues(*V, Vi, 11, 1.5);
  const LevelSetResult l = FindLevelSet(*p.field, *V, p.spec.level_set);
  ASSERT_EQ(l.status, LevelSetStatus::kOk) << l.message;
  const auto g = MakeModelIntervalField(*p.model);
  ASSERT_TRUE(g);
  const Box domain = MakeBox({{-4, 4}, {-4, 4}});
  const RoaCertificate cert = CertifyRegion(*g, Vi, l.c_star, domain, TestOptions());
  ASSERT_TRUE(cert.ball.proven) << cert.reason;
  EXPECT_GE(cert.certified_c, l.c_star * (1 - 1e-3 * (1 + 1e-9)));
  const RegionBoundary boundary = ComputeRegionBoundary(*p.field, 10);
  ASSERT_TRUE(boundary.computed);
  double min_v = std::numeric_limits<double>::infinity();
  for (const Eigen::VectorXd& y : boundary.points) min_v = std::min(min_v, V->Value(y));
  EXPECT_LT(cert.certified_c, min_v);
  const LevelAttempt above =
      CertifyLevel(*g, Vi, 1.01 * l.c_star, domain, cert.ball.radius, TestOptions());
  EXPECT_EQ(above.verdict, CertificateVerdict::kRefuted) << above.reason;
  ASSERT_EQ(above.counterexample.size(), 2u);
  const Eigen::Vector2d xc(above.counterexample[0], above.counterexample[1]);
  EXPECT_LE(V->Value(xc), 1.01 * l.c_star);
  EXPECT_GE(LyapunovDerivative(*V, *p.field, xc), 0.0);
  const WrongGradient bad(Vi);
  EXPECT_EQ(CertifyLevel(*g, bad, 0.5 * l.c_star, domain, cert.ball.radius, TestOptions()).verdict,
            CertificateVerdict::kInconsistent);
}

TEST(certificate, TranscendentalEnclosuresContainLongDoubleValues) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-20, 20);
  for (int k = 0; k < 20000; ++k) {
    const double x = u(rng);
    const Interval X(x);
    EXPECT_LE(IntervalSin(X).lower(), sinl(x));
    EXPECT_GE(IntervalSin(X).upper(), sinl(x));
    EXPECT_LE(IntervalCos(X).lower(), cosl(x));
    EXPECT_GE(IntervalCos(X).upper(), cosl(x));
    const double y = x / 4;
    EXPECT_LE(IntervalExp(Interval(y)).lower(), expl(y));
    EXPECT_GE(IntervalExp(Interval(y)).upper(), expl(y));
    // Sums are exact in long double (64-bit significand) for these magnitudes.
    const double z = u(rng) * 1e-3;
    const Interval s = X + Interval(z);
    EXPECT_LE(s.lower(), static_cast<long double>(x) + z);
    EXPECT_GE(s.upper(), static_cast<long double>(x) + z);
  }
  EXPECT_EQ(IntervalSin(Interval(0.0)).upper(), 0.0);
  const Interval zero = Interval(0.0) * Interval(3.0) + Interval(0.0);
  EXPECT_EQ(zero.lower(), 0.0);
  EXPECT_EQ(zero.upper(), 0.0);
}

// V's Value (and with `gradient` its Gradient) only: the other derivatives are the base
// class's central differences.
class Differenced final : public LyapunovCandidate {
 public:
  Differenced(const LyapunovCandidate& v, bool gradient) : v_(v), gradient_(gradient) {}
  int dim() const override { return v_.dim(); }
  std::string kind() const override { return "differenced"; }
  double Value(const VecRef& x) const override { return v_.Value(x); }
  void Gradient(const VecRef& x, VecOut g) const override {
    if (gradient_)
      v_.Gradient(x, g);
    else
      LyapunovCandidate::Gradient(x, g);
  }

 private:
  const LyapunovCandidate& v_;
  bool gradient_;
};

// V(x) = P(z), z = [x1, x2, sin x1, 2 sin^2(x1 / 2)], P with random coefficients of degree 2..4:
// the chain-rule gradient and Hessian agree with central differences of V, and the interval
// extension (LiftedIntervalCandidate) contains V, grad V and Hess V at points of every box.
TEST(certificate, LiftedCandidateIsEnclosedAndItsDerivativesAreExact) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<PolynomialTerm> terms;
  for (const auto& e : MonomialExponents(4, 2, 4)) terms.push_back({2 * u(rng) - 1, e});
  const LiftedPolynomialLyapunov V(2, {0}, PolynomialLyapunov(4, terms, "fitted"));
  const LiftedIntervalCandidate Vi(V);
  ExpectEnclosesPointValues(V, Vi, 5, 2.0);
  // Derivatives against central differences (an independent check of the chain rule): the
  // base class's Gradient differences Value, its Hessian differences the exact Gradient.
  const Differenced by_value(V, false), by_gradient(V, true);
  Eigen::Vector2d x, grad, grad_fd;
  Eigen::Matrix2d H, H_fd;
  for (int trial = 0; trial < 200; ++trial) {
    x << -4 + 8 * u(rng), -4 + 8 * u(rng);
    V.Gradient(x, grad);
    V.Hessian(x, H);
    by_value.Gradient(x, grad_fd);
    by_gradient.Hessian(x, H_fd);
    const double scale = 1 + std::abs(V.Value(x)) + grad.norm() + H.norm();
    EXPECT_LT((grad - grad_fd).norm(), 1e-6 * scale) << x.transpose();
    EXPECT_LT((H - H_fd).norm(), 1e-5 * scale) << x.transpose();
  }
  Interval ge[2];
  // z(0) = 0 exactly, so V(0) = 0 and grad V(0) = 0 exactly in the interval arithmetic too.
  const Box zero = MakeBox({{0, 0}, {0, 0}});
  Vi.Gradient(zero, ge);
  EXPECT_EQ(Vi.Value(zero).upper(), 0.0);
  EXPECT_EQ(ge[0].upper(), 0.0);
  EXPECT_EQ(ge[0].lower(), 0.0);
}

// V = sin^2 x on x' = -x + x^3 (lifted: P(z) = z_2^2): Vdot = sin(2x) (x^3 - x) < 0 on
// 0 < |x| < 1 and > 0 on 1 < |x| < pi / 2, so c* = sin^2(1) exactly ({V <= c} ∩ [-2, 2] is one
// interval below sin^2 2). The certificate proves 0.99 c* and refuses 1.01 c* with a
// counterexample, and a negated gradient enclosure is caught.
TEST(certificate, LiftedSineSquaredOnTheCubicSystemMeetsTheExactLevel) {
  Cubic s;
  ASSERT_TRUE(s.g);
  const LiftedPolynomialLyapunov V(1, {0}, PolynomialLyapunov(3, {{1.0, {0, 2, 0}}}, "fitted"));
  const LiftedIntervalCandidate Vi(V);
  const Box domain = MakeBox({{-2, 2}});
  const double c_star = std::pow(std::sin(1.0), 2);
  const BallProof ball = ProveBall(*s.g, Vi, 0.5);
  ASSERT_TRUE(ball.proven) << ball.reason;
  const LevelAttempt below = CertifyLevel(*s.g, Vi, 0.99 * c_star, domain, 0.5, TestOptions());
  EXPECT_EQ(below.verdict, CertificateVerdict::kCertified) << below.reason;
  const LevelAttempt above = CertifyLevel(*s.g, Vi, 1.01 * c_star, domain, 0.5, TestOptions());
  EXPECT_EQ(above.verdict, CertificateVerdict::kRefuted) << above.reason;
  ASSERT_EQ(above.counterexample.size(), 1u);
  const double x = above.counterexample[0];
  EXPECT_LE(std::pow(std::sin(x), 2), 1.01 * c_star);
  EXPECT_GE(std::sin(2 * x) * (x * x * x - x), 0.0);
  const RoaCertificate r = CertifyRegion(*s.g, Vi, 1.2 * c_star, domain, TestOptions());
  EXPECT_LE(r.certified_c, c_star);
  EXPECT_GE(r.certified_c, 0.99 * c_star);
  const WrongGradient bad(Vi);
  EXPECT_EQ(CertifyLevel(*s.g, bad, 0.5 * c_star, domain, 0.5, TestOptions()).verdict,
            CertificateVerdict::kInconsistent);
}

}  // namespace
}  // namespace etsdre
