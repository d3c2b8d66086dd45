// SdreHinfController (synthesis/control/sdre_controller.h): the on_infeasible policies at a sample
// where the game Riccati equation (8) has no admissible solution (gamma below gamma*(X)): kFail
// stops, kHold keeps the last admissible gain (and fails when there is none yet), kRaiseGamma
// solves at (1 + gamma_margin) gamma*(X); and the InfeasibleSample records of a closed-loop run
// (synthesis/simulation/simulation.h) say which.
#include "etsdre/synthesis/control/sdre_controller.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <memory>
#include <random>
#include <utility>
#include <vector>

#include "etsdre/models/registry.h"
#include "etsdre/synthesis/simulation/simulation.h"

namespace etsdre {
namespace {

constexpr double kAlpha = 1e-4;

/// The Van der Pol oscillator tracking a constant on x1, with its disturbance channel (q = 1):
/// an H-infinity problem whose gamma* depends on the state through F(x).
struct Fixture {
  std::unique_ptr<Model> model = CreateModel("vanderpol");
  ReferenceExosystem reference = [] {
    ReferenceExosystem r;
    r.AddSteps(0, 0.5, {});
    return r;
  }();
  std::vector<double> weights = [this] {
    std::vector<double> w(model->num_factorizations(), 0.0);
    w[0] = 1.0;  // "standard"
    return w;
  }();
  TrackingForm form{*model, reference, weights, false, kAlpha};
  Eigen::MatrixXd Qa = Eigen::MatrixXd::Identity(2, 2);
  Eigen::MatrixXd R = Eigen::MatrixXd::Identity(1, 1);
  Eigen::VectorXd zd = Eigen::VectorXd::Constant(1, 0.5);
  Eigen::VectorXd no_input = Eigen::VectorXd::Zero(1);

  SdreHinfController Controller(double gamma, InfeasiblePolicy policy) {
    ControllerOptions o;
    o.gamma = gamma;
    o.on_infeasible = policy;
    return SdreHinfController(form, Qa, R, o);
  }
  /// gamma*(X) at state x.
  double GammaStar(const Eigen::Vector2d& x) {
    SdreHinfController c = Controller(1e3, InfeasiblePolicy::kFail);
    c.Sample(0, x, no_input, zd, no_input, true);
    return c.GammaStarHere(0);
  }
  SampleDecision Sample(SdreHinfController& c, const Eigen::Vector2d& x, bool first) {
    return c.Sample(0, x, no_input, zd, no_input, first);
  }
};

bool IsNoSaddlePoint(RiccatiStatus s) {
  return s == RiccatiStatus::kIndefinite || s == RiccatiStatus::kImaginaryAxis;
}

/// The fixture's problem at x0 = (0.2, -0.1), with gamma*(x0) known.
class sdre_controller : public ::testing::Test {
 protected:
  void SetUp() override {
    gs_ = f_.GammaStar(x0_);
    ASSERT_TRUE(std::isfinite(gs_));
  }
  Fixture f_;
  const Eigen::Vector2d x0_{0.2, -0.1};
  double gs_ = 0;
};

TEST_F(sdre_controller, FeasibleSampleSolves) {
  const double gs = gs_;
  SdreHinfController c = f_.Controller(2 * gs, InfeasiblePolicy::kFail);
  const SampleDecision d = f_.Sample(c, x0_, true);
  EXPECT_TRUE(d.admissible);
  EXPECT_FALSE(d.infeasible);
  EXPECT_EQ(d.action, SampleAction::kSolved);
  EXPECT_EQ(d.status, RiccatiStatus::kOk);
  EXPECT_TRUE(d.transmit);  // the first sample always transmits
  EXPECT_DOUBLE_EQ(d.gamma, 2 * gs);
  EXPECT_TRUE(c.candidate().allFinite());
}

TEST_F(sdre_controller, FailPolicyStopsBelowGammaStar) {
  SdreHinfController c = f_.Controller(0.5 * gs_, InfeasiblePolicy::kFail);
  const SampleDecision d = f_.Sample(c, x0_, true);
  EXPECT_FALSE(d.admissible);
  EXPECT_TRUE(d.infeasible);
  EXPECT_EQ(d.action, SampleAction::kFailed);
  EXPECT_TRUE(IsNoSaddlePoint(d.status)) << ToString(d.status);
  EXPECT_STREQ(ToString(d.action), "failed");
}

TEST_F(sdre_controller, RaiseGammaPolicySolvesAboveGammaStar) {
  const double gs = gs_;
  SdreHinfController c = f_.Controller(0.5 * gs, InfeasiblePolicy::kRaiseGamma);
  const SampleDecision d = f_.Sample(c, x0_, true);
  EXPECT_TRUE(d.admissible);
  EXPECT_TRUE(d.infeasible);  // at the nominal gamma
  EXPECT_EQ(d.action, SampleAction::kRaisedGamma);
  EXPECT_TRUE(IsNoSaddlePoint(d.status)) << ToString(d.status);
  const double margin = c.options().gamma_margin;
  // gamma* to a relative tolerance of margin / 10 here, the margin on top of it.
  EXPECT_NEAR(d.gamma_star, gs, 0.02 * gs);
  EXPECT_DOUBLE_EQ(d.gamma, (1 + margin) * d.gamma_star);
  EXPECT_GT(d.gamma, gs);
  EXPECT_TRUE(c.last_summary().ok());
  EXPECT_TRUE(c.candidate().allFinite());
  EXPECT_STREQ(ToString(d.action), "raised_gamma");
}

TEST_F(sdre_controller, HoldPolicyKeepsTheLastAdmissibleGain) {
  Fixture& f = f_;
  // gamma* depends on x1 through F(x): two states with a gamma between their gamma*.
  Eigen::Vector2d easy(0.05, 0.0), hard(1.5, 2.0);
  double gs_easy = f.GammaStar(easy), gs_hard = f.GammaStar(hard);
  ASSERT_TRUE(std::isfinite(gs_easy));
  ASSERT_TRUE(std::isfinite(gs_hard));
  if (gs_hard < gs_easy) {
    std::swap(easy, hard);
    std::swap(gs_easy, gs_hard);
  }
  ASSERT_GT(gs_hard, 1.2 * gs_easy) << "the states do not separate gamma*";
  const double gamma = std::sqrt(gs_easy * gs_hard);

  // No admissible gain yet: hold cannot hold.
  SdreHinfController first = f.Controller(gamma, InfeasiblePolicy::kHold);
  const SampleDecision d0 = f.Sample(first, hard, true);
  EXPECT_FALSE(d0.admissible);
  EXPECT_EQ(d0.action, SampleAction::kFailed);

  SdreHinfController c = f.Controller(gamma, InfeasiblePolicy::kHold);
  const SampleDecision d1 = f.Sample(c, easy, true);
  ASSERT_TRUE(d1.admissible);
  ASSERT_EQ(d1.action, SampleAction::kSolved);
  const Eigen::MatrixXd P11 = c.P11(), P12 = c.P12();
  const SampleDecision d2 = f.Sample(c, hard, false);
  EXPECT_TRUE(d2.admissible);
  EXPECT_TRUE(d2.infeasible);
  EXPECT_EQ(d2.action, SampleAction::kHeld);
  EXPECT_TRUE(IsNoSaddlePoint(d2.status)) << ToString(d2.status);
  EXPECT_EQ(c.P11(), P11);  // the P (and so the gain) of the last admissible sample
  EXPECT_EQ(c.P12(), P12);
  EXPECT_DOUBLE_EQ(d2.gamma, gamma);
  EXPECT_STREQ(ToString(d2.action), "held");
}

/// A short closed loop of the fixture's problem.
LoopSpec Loop(const Fixture& f, double gamma, InfeasiblePolicy policy) {
  LoopSpec s;
  s.plant = s.design = f.model.get();
  s.reference = f.reference;
  s.sdc_weights = f.weights;
  s.augment_input = false;
  s.alpha = kAlpha;
  s.Qa = f.Qa;
  s.R = f.R;
  s.controller.gamma = gamma;
  s.controller.on_infeasible = policy;
  s.simulation.t_final = 1.0;
  s.simulation.output_dt = 0;
  s.simulation.record_trajectory = false;
  s.x0 = Eigen::Vector2d(0.2, -0.1);
  return s;
}

TEST_F(sdre_controller, InfeasibleSampleRecordsOfARun) {
  const Fixture& f = f_;
  const double gs = gs_;

  const RunResult fail = RunClosedLoop(Loop(f, 0.5 * gs, InfeasiblePolicy::kFail));
  EXPECT_EQ(fail.status, RunStatus::kInfeasible);
  EXPECT_STREQ(ToString(fail.status), "infeasible");
  ASSERT_EQ(fail.infeasible.size(), 1u);
  EXPECT_EQ(fail.infeasible[0].t, 0.0);
  EXPECT_EQ(fail.infeasible[0].action, SampleAction::kFailed);
  EXPECT_TRUE(IsNoSaddlePoint(fail.infeasible[0].status));
  EXPECT_DOUBLE_EQ(fail.infeasible[0].gamma, 0.5 * gs);

  // hold at the first sample has nothing to hold.
  const RunResult hold = RunClosedLoop(Loop(f, 0.5 * gs, InfeasiblePolicy::kHold));
  EXPECT_EQ(hold.status, RunStatus::kInfeasible);
  ASSERT_EQ(hold.infeasible.size(), 1u);
  EXPECT_EQ(hold.infeasible[0].action, SampleAction::kFailed);

  const RunResult raise = RunClosedLoop(Loop(f, 0.5 * gs, InfeasiblePolicy::kRaiseGamma));
  ASSERT_EQ(raise.status, RunStatus::kOk) << raise.message;
  EXPECT_STREQ(ToString(raise.status), "ok");
  ASSERT_EQ(static_cast<int>(raise.infeasible.size()), raise.samples);
  for (const InfeasibleSample& s : raise.infeasible) {
    EXPECT_EQ(s.action, SampleAction::kRaisedGamma);
    EXPECT_TRUE(IsNoSaddlePoint(s.status)) << ToString(s.status);
    EXPECT_GT(s.gamma, 0.5 * gs);
  }
  EXPECT_GT(raise.gamma_max_used, 0.5 * gs);
}

// ClipRateToStops (rate_limit: stops): from a position u inside the bounds, the clamped rate
// keeps u + s c inside for every s in [0, T] (the end points decide: u + s c is affine in s); a
// rate that already does is unchanged; from a position outside, one interval brings u back to
// the nearer bound's side; unbounded channels pass through.
TEST_F(sdre_controller, ClampedRateKeepsThePositionBetweenTheStops) {
  const std::vector<InputBound> bounds = {{-0.785, 0.785}, {-1.0, 2.0}, {-INFINITY, INFINITY}};
  const double T = 0.2;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> pos(-1.5, 2.5), rate(-40.0, 40.0);
  for (int trial = 0; trial < 1000; ++trial) {
    Eigen::Vector3d u(pos(rng), pos(rng), pos(rng)), c(rate(rng), rate(rng), rate(rng));
    Eigen::VectorXd clipped = c;
    ClipRateToStops(u, bounds, T, clipped);
    for (int j = 0; j < 3; ++j) {
      const double lo = bounds[j].lower, hi = bounds[j].upper, end = u(j) + T * clipped(j);
      const double tol = 1e-12 * (1 + std::abs(u(j)));
      // Inside or outside, the end point is inside (from outside, the clamp interval lies on
      // the bounds' side); from inside, a rate whose end point is inside is unchanged.
      EXPECT_GE(end, lo - tol) << trial << " " << j;
      EXPECT_LE(end, hi + tol) << trial << " " << j;
      const bool inside = u(j) >= lo && u(j) <= hi;
      if (inside && u(j) + T * c(j) >= lo && u(j) + T * c(j) <= hi) {
        EXPECT_EQ(clipped(j), c(j));
      }
      if (!bounds[j].bounded()) {
        EXPECT_EQ(clipped(j), c(j));
      }
    }
  }
}

}  // namespace
}  // namespace etsdre
