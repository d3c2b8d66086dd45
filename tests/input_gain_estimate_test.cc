// The estimate of the input effectiveness theta beside d_hat (controller.input_gain_estimate:
// scalar; synthesis/control/disturbance_estimator.h, input_gain_model.h). On the ROV with the fin
// rate held between samples: a plant whose fins are scaled by theta (an InputGainModel of the
// design) and that carries another constant disturbance is estimated to theta and w0 + w under a
// varied fin; with the fin position constant (no excitation) theta_hat keeps its value exactly
// while d_hat absorbs the error; theta_hat is projected onto its bounds; the nominal closed loop
// keeps theta_hat at 1 (the fixed point); the scenario validates the keys; and on draw 179 of the
// independent Monte Carlo the estimate settles near the draw's fin-effectiveness ratio.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "etsdre/models/registry.h"
#include "etsdre/synthesis/control/disturbance_estimator.h"
#include "etsdre/synthesis/control/input_gain_model.h"
#include "etsdre/synthesis/control/tracking_form.h"
#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/synthesis/simulation/integrator.h"
#include "rov_test_plants.h"
#include "test_utilities.h"

namespace etsdre {
namespace {

using etsdre::testing::SourcePath;

constexpr double kT = 0.2;

Eigen::VectorXd W0(const Model& m) {
  Eigen::VectorXd w0(m.num_disturbances());
  m.ConstantDisturbance(w0);
  return w0;
}

struct Trace {
  std::vector<double> theta;
  Eigen::VectorXd d_hat;
};

/// `samples` samples of the fin-rate sequence rate(i) on a plant with fins scaled by
/// `true_theta` and the extra disturbance w; the estimator's theta_hat after each sample.
template <class Rate>
Trace Estimate(double true_theta, const Eigen::VectorXd& w, double gain, int samples, Rate&& rate,
               double lower = 0.5, double upper = 2.0, double forgetting = 0.98) {
  const std::unique_ptr<Model> rov = CreateModel("rov");
  InputGainModel plant_model(*rov);
  plant_model.set_gain(true_theta);
  InputGainModel design(*rov);
  Eigen::VectorXd y0(5);
  y0 << 0.1, 0, -1, 0, -0.1;
  HeldPlant plant(plant_model, w, y0, kT, {.rtol = 1e-12, .atol = 1e-14});
  DisturbanceEstimatorOptions o{.gain = gain};
  o.input_gain.enabled = true;
  o.input_gain.lower = lower;
  o.input_gain.upper = upper;
  o.input_gain.forgetting = forgetting;
  DisturbanceEstimator est(design, /*augmented=*/true, kT, o, &design);
  Trace t;
  for (int i = 0; i < samples; ++i) {
    est.Update(plant.x(), plant.u());
    EXPECT_TRUE(est.ok());
    EXPECT_EQ(design.gain(), est.input_gain());  // the design model sees theta_hat
    t.theta.push_back(est.input_gain());
    Eigen::VectorXd cmd(1);
    cmd << rate(i);
    est.Hold(cmd);
    plant.Step(cmd(0));
  }
  t.d_hat = est.estimate();
  return t;
}

TEST(input_gain_estimate, ConvergesToScaledFinsUnderExcitation) {
  const std::unique_ptr<Model> rov = CreateModel("rov");
  const Eigen::VectorXd w = 0.3 * W0(*rov);
  const auto rate = [](int i) { return 0.3 * std::sin(0.9 * i); };
  for (double gain : {1.0, 0.5}) {
    for (double theta : {0.7, 1.4}) {
      // lambda = 0.8: the first regressions (the initial d error, linearized at a large theta
      // error) are forgotten within the 25 samples (0.8^25 = 0.004).
      const Trace t = Estimate(theta, w, gain, 25, rate, 0.5, 2.0, 0.8);
      EXPECT_EQ(t.theta[0], 1.0);  // no prediction yet
      EXPECT_EQ(t.theta[1], 1.0);  // psi_1 = 0: the first interval goes to d_hat
      // L = 0.5: the d error's own part a_i decays as 0.5^i, a little more left in 25 samples.
      const double tol = gain == 1.0 ? 1e-3 : 3e-3;
      EXPECT_NEAR(t.theta.back(), theta, tol * theta) << "L = " << gain;
      EXPECT_LT((t.d_hat - (W0(*rov) + w)).cwiseAbs().maxCoeff(),
                tol * W0(*rov).cwiseAbs().maxCoeff())
          << "L = " << gain;
    }
  }
  // lambda = 0.98 (the default) keeps the early, biased regressions longer: closer than before
  // the excitation, not yet at 1e-3.
  const Trace slow = Estimate(0.7, w, 1.0, 25, rate);
  EXPECT_LT(std::abs(slow.theta.back() - 0.7), 0.05);
}

// The fin position constant (rate 0): sat(u) does not move, psi = 0 with L = 1, theta_hat stays;
// d_hat alone absorbs the error (a disturbance, or the scaled fins at that fin angle).
TEST(input_gain_estimate, KeepsThetaWithoutExcitation) {
  const std::unique_ptr<Model> rov = CreateModel("rov");
  const Eigen::VectorXd w = 0.3 * W0(*rov);
  for (double theta : {1.0, 0.7}) {
    const Trace t = Estimate(theta, w, 1.0, 15, [](int) { return 0.0; });
    for (double th : t.theta) EXPECT_NEAR(th, 1.0, 1e-9) << "plant theta " << theta;
  }
}

TEST(input_gain_estimate, ProjectsOntoItsBounds) {
  const std::unique_ptr<Model> rov = CreateModel("rov");
  const Eigen::VectorXd w = Eigen::VectorXd::Zero(2);
  const auto rate = [](int i) { return 0.3 * std::sin(0.9 * i); };
  const Trace low = Estimate(0.3, w, 1.0, 25, rate, 0.5, 2.0);
  const Trace high = Estimate(3.0, w, 1.0, 25, rate, 0.5, 2.0);
  for (double th : low.theta) EXPECT_GE(th, 0.5);
  for (double th : high.theta) EXPECT_LE(th, 2.0);
  EXPECT_EQ(low.theta.back(), 0.5);
  EXPECT_EQ(high.theta.back(), 2.0);
}

TEST(input_gain_estimate, InputGainModelScalesOnlyTheInputMatrix) {
  const std::unique_ptr<Model> rov = CreateModel("rov");
  InputGainModel m(*rov);
  m.set_gain(0.6);
  Eigen::VectorXd x(4), u(1), w(2), f(4), fs(4), out(4);
  x << 0.3, -0.1, -2, 0.05;
  u << 0.4;
  w << 0.2, -0.1;
  Eigen::MatrixXd b1(4, 1), b1s(4, 1), b2(4, 2);
  rov->InputMatrix(x, b1);
  m.InputMatrix(x, b1s);
  EXPECT_EQ((b1s - 0.6 * b1).cwiseAbs().maxCoeff(), 0.0);
  rov->Drift(x, f);
  m.Drift(x, fs);
  EXPECT_EQ((f - fs).cwiseAbs().maxCoeff(), 0.0);
  rov->DisturbanceMatrix(x, b2);
  m.EvaluateDynamics(x.data(), u.data(), w.data(), out.data());
  EXPECT_LT((out - (f + 0.6 * b1 * u + b2 * w)).cwiseAbs().maxCoeff(), 1e-14);
  const std::unique_ptr<Model> other = m.WithParameters(rov->parameters());
  other->InputMatrix(x, b1s);
  EXPECT_EQ((b1s - 0.6 * b1).cwiseAbs().maxCoeff(), 0.0);
  // A base without the fused form (the ROV as formulas): the three calls, the same sum.
  const Scenario expr = LoadScenario(SourcePath("scenarios/rov-expr.yaml"));
  ASSERT_EQ(dynamic_cast<const FusedDynamics*>(expr.design.get()), nullptr);
  InputGainModel me(*expr.design);
  me.set_gain(0.6);
  expr.design->Drift(x, f);
  expr.design->InputMatrix(x, b1);
  expr.design->DisturbanceMatrix(x, b2);
  me.EvaluateDynamics(x.data(), u.data(), w.data(), out.data());
  EXPECT_LT((out - (f + 0.6 * b1 * u + b2 * w)).cwiseAbs().maxCoeff(), 1e-14);
  me.EvaluateDynamics(x.data(), u.data(), nullptr, out.data());
  EXPECT_LT((out - (f + 0.6 * b1 * u)).cwiseAbs().maxCoeff(), 1e-14);
}

RunResult RunRobust(std::vector<std::string> sets) {
  sets.push_back("simulation.output_dt=0");
  return RunClosedLoop(
      BuildLoop(LoadScenario(SourcePath("scenarios/rov-robust-packet.yaml"), sets)).spec);
}

// The nominal plant is the design: theta_hat = 1 is the fixed point (prediction errors at the
// integration tolerances), and the loop is the default's up to that.
TEST(input_gain_estimate, NominalLoopKeepsThetaAtOne) {
  const RunResult off = RunRobust({});
  const RunResult on = RunRobust({"controller.input_gain_estimate=scalar"});
  ASSERT_EQ(on.status, RunStatus::kOk) << on.message;
  EXPECT_TRUE(off.input_gain_estimates.empty());
  ASSERT_EQ(on.input_gain_estimates.size(), on.sample_time.size());
  for (double th : on.input_gain_estimates) EXPECT_NEAR(th, 1.0, 1e-7);
  EXPECT_TRUE(on.tracked_at_end);
  EXPECT_NEAR(on.cost, off.cost, 1e-4 * off.cost);
}

TEST(input_gain_estimate, ScenarioValidatesTheKeys) {
  const auto message = [](const std::string& file, const std::vector<std::string>& sets) {
    try {
      LoadScenario(SourcePath("scenarios/" + file), sets);
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string key = "controller.input_gain_estimate";
  EXPECT_NE(message("rov-paper.yaml", {key + "=scalar"}).find(key), std::string::npos);
  EXPECT_NE(message("rov-generator.yaml", {key + "=scalar"}).find(key), std::string::npos);
  EXPECT_NE(message("rov-robust.yaml", {key + "=vector"}).find(key), std::string::npos);
  for (const char* bad :
       {"controller.input_gain_lower=1.5", "controller.input_gain_upper=0.9",
        "controller.input_gain_forgetting=0", "controller.input_gain_covariance=-1"}) {
    const std::string m = message("rov-robust.yaml", {key + "=scalar", bad});
    const std::string k = std::string(bad).substr(0, std::string(bad).find('='));
    EXPECT_NE(m.find(k), std::string::npos) << bad << ": " << m;
  }
  EXPECT_EQ(message("rov-robust.yaml", {key + "=scalar"}), "");
}

// Draw 179 of the independent seed-1 Monte Carlo (tests/stops_plan_test.cc): fins 26-28 % weaker,
// mass +47 %, pitch inertia -35 %; its b1 is 0.665 (heave) and 0.642 (pitch) times the design's.
// The estimate settles there; the draw still misses (docs/simulation.md: the drift's inertia
// error, not b1 alone, decides it).
TEST(input_gain_estimate, Draw179EstimatesItsFinEffectiveness) {
  std::vector<std::string> sets = Draw179("plant");
  sets.push_back("controller.input_gain_estimate=scalar");
  const RunResult r = RunRobust(sets);
  ASSERT_EQ(r.status, RunStatus::kOk) << r.message;
  ASSERT_FALSE(r.input_gain_estimates.empty());
  for (size_t i = r.input_gain_estimates.size() / 2; i < r.input_gain_estimates.size(); ++i)
    EXPECT_NEAR(r.input_gain_estimates[i], 0.65, 0.04) << "sample " << i;
}

}  // namespace
}  // namespace etsdre
