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

TEST(certificate, CubicLevelBelowOneIsCertifiedAndAboveIsRefused) {
  Cubic s;
  ASSERT_TRUE(s.g);
  const BallProof ball = ProveBall(*s.g, s.Vi, 0.5);
  ASSERT_TRUE(ball.proven) << ball.reason;
  const auto o = TestOptions();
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

TEST(certificate, ReversedVanDerPolOnePercentAboveCStarIsRefused) {
  VdpReversed s;
  LevelSetOptions lo;
  lo.domain_lower = {-4, -4};
  lo.domain_upper = {4, 4};
  const LevelSetResult l = FindLevelSet(s.field, *s.V, lo);
  ASSERT_EQ(l.status, LevelSetStatus::kOk);
  const BallProof ball = ProveBall(*s.g, s.Vi, 0.25);
  ASSERT_TRUE(ball.proven) << ball.reason;
  const auto o = TestOptions();
  const LevelAttempt below = CertifyLevel(*s.g, s.Vi, 0.99 * l.c_star, s.domain, 0.25, o);
  EXPECT_EQ(below.verdict, CertificateVerdict::kCertified) << below.reason;
  const LevelAttempt above = CertifyLevel(*s.g, s.Vi, 1.01 * l.c_star, s.domain, 0.25, o);
  EXPECT_EQ(above.verdict, CertificateVerdict::kRefuted) << above.reason;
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
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  Interval ge[2], He[4];
  Eigen::Vector2d x, grad;
  Eigen::Matrix2d H;
  for (int trial = 0; trial < 200; ++trial) {
    const double w = trial % 2 ? 1e-6 : 1.5 * u(rng);
    const double a = -4 + (8 - w) * u(rng), b = -4 + (8 - w) * u(rng);
    const Box X = MakeBox({{a, a + w}, {b, b + w}});
    const Interval ve = Vi.Value(X);
    Vi.Gradient(X, ge);
    Vi.Hessian(X, He);
    for (int k = 0; k < 20; ++k) {
      x << std::min(a + w * u(rng), X[0].upper()), std::min(b + w * u(rng), X[1].upper());
      V->Gradient(x, grad);
      V->Hessian(x, H);
      ASSERT_TRUE(Contains(ve, V->Value(x))) << x.transpose();
      for (int i = 0; i < 2; ++i) {
        ASSERT_TRUE(Contains(ge[i], grad[i])) << x.transpose();
        for (int j = 0; j < 2; ++j) ASSERT_TRUE(Contains(He[2 * i + j], H(i, j)));
      }
    }
  }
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

}  // namespace
}  // namespace etsdre
