// Integral action (controller.offset_free: integral; synthesis/control/tracking_form.h and
// sdre_controller.h): the enlarged tracking form against hand-built blocks and against the
// plant's error dynamics, the controller's discrete integration of the sampled error and its
// conditional-integration rule, and closed-loop runs: the ROV and the pendulum settle without
// offset under constant disturbances that the paper's law leaves as offsets, and anti-windup
// makes a saturating step overshoot less.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "etsdre/models/registry.h"
#include "etsdre/synthesis/control/sdre_controller.h"
#include "etsdre/synthesis/control/tracking_form.h"
#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/synthesis/simulation/simulation.h"
#include "test_utilities.h"

namespace etsdre {
namespace {

using etsdre::testing::SourcePath;

constexpr double kAlpha = 0.05;

std::vector<double> FirstFactorization(const Model& model) {
  std::vector<double> w(model.num_factorizations(), 0.0);
  w[0] = 1.0;
  return w;
}

// Van der Pol, both states tracked (x1 steps, x2 a damped sine), not augmented: e_I = [e; q1; q2],
//   Aa = [[F, 0], [I2, 0]] - alpha I4,  Aad = [F H_d - H_d F_d; 0],  B1a = [b1; 0],
//   B2a = [b2; 0],  H_d = [H_d; 0],  Ad = F_d - alpha I  (tracking_form.h).
TEST(integral_action, EnlargedBlocksMatchHandBuiltMatrices) {
  const std::unique_ptr<Model> model = CreateModel("vanderpol");
  ReferenceExosystem ref;
  ref.AddSteps(0, 0.5, {{1.0, -0.2}});
  ref.AddDampedSine(1, 0.3, 0.1, 0.8, 0.2, 0.0);
  TrackingForm plain(*model, ref, FirstFactorization(*model), false, kAlpha);
  TrackingForm form(*model, ref, FirstFactorization(*model), false, kAlpha, false, true);
  ASSERT_EQ(form.np(), 2);
  ASSERT_EQ(form.ni(), 2);
  ASSERT_EQ(form.na(), 4);
  ASSERT_EQ(form.nd(), 3);
  EXPECT_TRUE(form.integral_states());
  EXPECT_FALSE(plain.integral_states());
  EXPECT_EQ(form.tracked(), (std::vector<int>{0, 1}));
  const Eigen::Vector2d x(0.7, -1.3);
  plain.Evaluate(x, Eigen::VectorXd::Zero(1));
  // Twice: the blocks are rebuilt, not accumulated, at every Evaluate.
  form.Evaluate(Eigen::Vector2d(-0.4, 2.0), Eigen::VectorXd::Zero(1));
  form.Evaluate(x, Eigen::VectorXd::Zero(1));
  const double mu = 1.0;
  Eigen::Matrix2d F;  // the "standard" factorization (vanderpol.h)
  F << 0, 1, -1, mu * (1 - x(0) * x(0));
  Eigen::MatrixXd Hd = Eigen::MatrixXd::Zero(4, 3);
  Hd(0, 0) = 1;
  Hd(1, 1) = 1;
  Eigen::Matrix3d Fd;
  Fd << 0, 0, 0, 0, -0.1, 0.8, 0, -0.8, -0.1;
  Eigen::Matrix4d Aa = Eigen::Matrix4d::Zero();
  Aa.topLeftCorner(2, 2) = F;
  Aa.bottomLeftCorner(2, 2).setIdentity();
  Aa -= kAlpha * Eigen::Matrix4d::Identity();
  Eigen::MatrixXd Aad = Eigen::MatrixXd::Zero(4, 3);
  Aad.topRows(2) = F * Hd.topRows(2) - Hd.topRows(2) * Fd;
  EXPECT_EQ(form.Hd(), Hd);
  EXPECT_LT((form.Aa() - Aa).norm(), 1e-15);
  EXPECT_LT((form.Aad() - Aad).norm(), 1e-15);
  EXPECT_LT((form.Ad() - (Fd - kAlpha * Eigen::Matrix3d::Identity())).norm(), 1e-15);
  EXPECT_EQ(form.B1a(), Eigen::Vector4d(0, 1, 0, 0));
  EXPECT_EQ(form.B2a(), Eigen::Vector4d(0, 1, 0, 0));
  // The plant part is the plain form's.
  EXPECT_EQ(form.Aa().topLeftCorner(2, 2), plain.Aa());
  EXPECT_EQ(form.Aad().topRows(2), plain.Aad());
}

// The ROV, input-augmented (xi = [w, q, z, theta, u]), depth tracked: e_I = [e; q_z] with
// q_z' = z - beta. The undiscounted form (Aa + alpha I) e_I + Aad z_d + B1a u~ + B2a (w0 + w)
// must be [f(x) + b1 sat(u) + b2 w; u~] - H_d F_d z_d followed by z - beta, at random states
// (F(x) x = f(x) - b2 w0), saturated or not.
TEST(integral_action, EnlargedErrorDynamicsArePlantMinusReferenceAndTheTrackedError) {
  const std::unique_ptr<Model> rov = CreateModel("rov");
  const InputBound bound = rov->input_bounds()[0];
  ReferenceExosystem ref;
  ref.AddSteps(2, -1.5, {{15.0, -1.0}});
  TrackingForm form(*rov, ref, FirstFactorization(*rov), true, kAlpha, false, true);
  ASSERT_EQ(form.np(), 5);
  ASSERT_EQ(form.na(), 6);
  ASSERT_EQ(form.tracked(), std::vector<int>{2});
  Eigen::VectorXd w0(2);
  rov->ConstantDisturbance(w0);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uni(-1, 1);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector4d x(uni(rng), 0.3 * uni(rng), -2 + uni(rng), 0.5 * uni(rng));
    const double u = 2 * bound.upper * uni(rng), rate = uni(rng), q = uni(rng);
    const Eigen::Vector2d w(0.05 * uni(rng), 0.05 * uni(rng));
    const Eigen::VectorXd zd = Eigen::VectorXd::Constant(1, -2 + uni(rng));
    form.Evaluate(x, Eigen::VectorXd::Constant(1, u));
    Eigen::VectorXd f(4);
    Eigen::MatrixXd b1(4, 1), b2(4, 2);
    rov->Drift(x, f);
    rov->InputMatrix(x, b1);
    rov->DisturbanceMatrix(x, b2);
    Eigen::VectorXd expected(6);
    expected << f + b1 * Saturate(u, bound) + b2 * w, rate, x(2) - zd(0);
    expected.head(5) -= form.Hd().topRows(5) * (ref.Fd() * zd);
    Eigen::VectorXd eI(6);
    eI << x, u, q;
    eI -= form.Hd() * zd;
    EXPECT_EQ(eI(5), q);  // the integrator's reference is 0
    const Eigen::VectorXd error_form = (form.Aa() + kAlpha * Eigen::MatrixXd::Identity(6, 6)) * eI +
                                       form.Aad() * zd + form.B1a() * rate + form.B2a() * (w0 + w);
    EXPECT_LT((error_form - expected).norm(), 1e-12 * (1 + expected.norm())) << "trial " << trial;
  }
}

/// The ROV loop of scenarios/rov-integral.yaml with its tracking form and controller by hand.
struct RovIntegral {
  Scenario scenario = LoadScenario(SourcePath("scenarios/rov-integral.yaml"));
  BuiltLoop loop = BuildLoop(scenario);
  TrackingForm form{*loop.spec.design,
                    loop.spec.reference,
                    loop.spec.sdc_weights,
                    true,
                    loop.spec.alpha,
                    false,
                    true};
  SdreHinfController ctrl{form, loop.spec.Qa, loop.spec.R, loop.spec.controller};
  Eigen::VectorXd zd = Eigen::VectorXd::Constant(1, -1.5);
};

// The controller's integrator: Q = blkdiag(Qa, integral_weight), q_0 = 0, then
// q_{i+1} = q_i + (t_{i+1} - t_i)(z_i - beta) unless conditional integration freezes it: with the
// fin beyond its upper bound, exactly when -K_I (z_i - beta) > 0 (the increment raises the fin
// rate), K_I = R^-1 B1a^T P11 in the integrator column.
TEST(integral_action, ControllerIntegratesTheSampledErrorAndFreezesIntoSaturation) {
  RovIntegral f;
  const double wI = f.loop.spec.controller.integral_weight;
  ASSERT_EQ(f.ctrl.Q().rows(), 6);
  EXPECT_EQ(f.ctrl.Q().topLeftCorner(5, 5), f.loop.spec.Qa);
  EXPECT_EQ(f.ctrl.Q()(5, 5), wI);
  EXPECT_TRUE(f.ctrl.Q().col(5).head(5).isZero(0));

  const Eigen::VectorXd u_free = Eigen::VectorXd::Constant(1, 0.1);
  const Eigen::VectorXd held = Eigen::VectorXd::Zero(1);
  const Eigen::Vector4d x0(0, 0, -1.0, 0);  // z - beta = 0.5
  f.ctrl.Sample(0.0, x0, u_free, f.zd, held, true);
  EXPECT_EQ(f.ctrl.integrator()(0), 0.0);
  EXPECT_EQ(f.ctrl.integrator_frozen()[0], 0);  // unsaturated: integrate
  f.ctrl.Sample(0.2, Eigen::Vector4d(0, 0, -1.7, 0), u_free, f.zd, held, false);  // e = -0.2
  EXPECT_NEAR(f.ctrl.integrator()(0), 0.2 * 0.5, 1e-15);
  f.ctrl.Sample(0.5, x0, u_free, f.zd, held, false);
  EXPECT_NEAR(f.ctrl.integrator()(0), 0.1 + 0.3 * -0.2, 1e-15);

  // The fin beyond its upper bound: the rule freezes one sign of the error, integrates the other.
  const double upper = f.loop.spec.design->input_bounds()[0].upper;
  const Eigen::VectorXd u_sat = Eigen::VectorXd::Constant(1, 1.2 * upper);
  int frozen = 0;
  for (const double err : {0.3, -0.3}) {
    SCOPED_TRACE(err);
    f.ctrl.Sample(1.0, Eigen::Vector4d(0, 0, -1.5 + err, 0), u_sat, f.zd, held, false);
    const double q_at = f.ctrl.integrator()(0);
    const Eigen::MatrixXd K = f.form.B1a().transpose() * f.ctrl.P11() / f.loop.spec.R(0, 0);
    const bool pushes_up = -K(0, 5) * err > 0;
    EXPECT_EQ(f.ctrl.integrator_frozen()[0] != 0, pushes_up);
    frozen += pushes_up;
    // The next sample integrates over [1, 1.4) or not.
    f.ctrl.Sample(1.4, Eigen::Vector4d(0, 0, -1.5, 0), u_free, f.zd, held, false);
    EXPECT_NEAR(f.ctrl.integrator()(0), pushes_up ? q_at : q_at + 0.4 * err, 1e-15);
  }
  EXPECT_EQ(frozen, 1);
  // anti_windup: none never freezes.
  ControllerOptions no_aw = f.loop.spec.controller;
  no_aw.anti_windup = AntiWindup::kNone;
  SdreHinfController plain(f.form, f.loop.spec.Qa, f.loop.spec.R, no_aw);
  for (const double err : {0.3, -0.3}) {
    plain.Sample(0.0, Eigen::Vector4d(0, 0, -1.5 + err, 0), u_sat, f.zd, held, true);
    EXPECT_EQ(plain.integrator_frozen()[0], 0);
  }
}

/// The index of trajectory column `name`.
int Column(const RunResult& r, const std::string& name) {
  return static_cast<int>(std::find(r.columns.begin(), r.columns.end(), name) - r.columns.begin());
}

/// max over t >= t0 of |x_i - ref_i| of the trajectory rows, for state column `state`.
double MaxErrorFrom(const RunResult& r, const std::string& state, double t0) {
  const int is = Column(r, state), ir = Column(r, "ref_" + state);
  double e = 0;
  for (const auto& row : r.rows)
    if (row[0] >= t0 - 1e-9) e = std::max(e, std::abs(row[is] - row[ir]));
  return e;
}

RunResult RunScenario(const std::string& file, const std::vector<std::string>& sets) {
  const BuiltLoop b = BuildLoop(LoadScenario(SourcePath(file), sets));
  return RunClosedLoop(b.spec);
}

// The nominal ROV carries its net buoyancy W - B0 = -7 N (w0), which the paper's law leaves as
// a 6.6 cm depth offset; on top, an external constant heave force and pitch moment that no part
// of the controller knows. The integral design settles to |z - beta| < 1e-4 m over [55, 60] s
// (25 s after the last step: the slowest closed-loop mode's decay; the equilibrium itself is
// exact, tracking_form.h; measured 5.5e-5 m nominal), the paper's law stays centimetres off.
TEST(integral_action, RovSettlesWithoutOffsetUnderConstantDisturbances) {
  for (const char* w : {"[0, 0]", "[0.02, -0.01]"}) {
    SCOPED_TRACE(w);
    const std::vector<std::string> sets = {"controller.trigger=periodic", "simulation.t_final=60",
                                           std::string("plant.disturbance=") + w};
    const RunResult none = RunScenario("scenarios/rov-paper.yaml", sets);
    const RunResult integral = RunScenario("scenarios/rov-integral.yaml", sets);
    ASSERT_EQ(none.status, RunStatus::kOk) << none.message;
    ASSERT_EQ(integral.status, RunStatus::kOk) << integral.message;
    const double e_none = MaxErrorFrom(none, "z", 55), e_int = MaxErrorFrom(integral, "z", 55);
    EXPECT_GT(e_none, 0.02);
    EXPECT_LT(e_int, 1e-4);
    ASSERT_EQ(integral.integrator_states.rows(), 1);
    ASSERT_EQ(integral.integrator_states.cols(), integral.samples);
    std::printf("w = %s: |z - beta| over [55, 60] s: none %.3e m, integral %.3e m\n", w, e_none,
                e_int);
  }
}

// The torque-limited pendulum (scenarios/pendulum.yaml) under a constant torque of -0.2 N m that
// the design does not know: the paper's law holds theta 0.24 rad off its set-point (and with
// +0.2 N m it loses the pendulum), the integral design (Q_I = 10) settles onto it:
// |theta - ref| < 1e-4 rad over [28, 30] s (measured 9e-6; the equilibrium is exact).
TEST(integral_action, PendulumSettlesWithoutOffsetUnderAConstantTorque) {
  const std::vector<std::string> sets = {"plant.disturbance=[-0.2]", "simulation.t_final=30",
                                         "controller.trigger=periodic"};
  const RunResult none = RunScenario("scenarios/pendulum.yaml", sets);
  std::vector<std::string> with = sets;
  with.push_back("controller.offset_free=integral");
  with.push_back("controller.integral_weight=10");
  const RunResult integral = RunScenario("scenarios/pendulum.yaml", with);
  ASSERT_EQ(none.status, RunStatus::kOk) << none.message;
  ASSERT_EQ(integral.status, RunStatus::kOk) << integral.message;
  const double e_none = MaxErrorFrom(none, "theta", 28);
  const double e_int = MaxErrorFrom(integral, "theta", 28);
  EXPECT_GT(e_none, 0.1);
  EXPECT_LT(e_int, 1e-4);
  std::printf("pendulum, w = -0.2 N m: |theta - ref| over [28, 30] s: none %.3e, integral %.3e\n",
              e_none, e_int);
}

/// The deepest overshoot below the set-point after the steps at 15 and 30 s: max of beta - z.
double Overshoot(const RunResult& r) {
  double o = 0;
  const int iz = Column(r, "z"), ir = Column(r, "ref_z");
  for (const auto& row : r.rows)
    if (row[0] >= 15) o = std::max(o, row[ir] - row[iz]);
  return o;
}

// Anti-windup matters when the fin saturates: with Q_I = 10 the 1 m steps drive the fin to its
// 45 deg bound; without anti-windup the integrator keeps growing there and the depth overshoots
// the set-point by about 1 m, with conditional integration by about 0.65 m, and J drops
// (measured 226.6 -> 182.4). Both settle (the equilibrium is the same).
TEST(integral_action, ConditionalIntegrationCutsTheOvershootOfASaturatingStep) {
  const std::vector<std::string> base = {"controller.trigger=periodic",
                                         "controller.integral_weight=10"};
  std::vector<std::string> none = base, conditional = base;
  none.push_back("controller.anti_windup=none");
  conditional.push_back("controller.anti_windup=conditional");
  const RunResult wound = RunScenario("scenarios/rov-integral.yaml", none);
  const RunResult aw = RunScenario("scenarios/rov-integral.yaml", conditional);
  ASSERT_EQ(wound.status, RunStatus::kOk) << wound.message;
  ASSERT_EQ(aw.status, RunStatus::kOk) << aw.message;
  const double bound = 45.0 * M_PI / 180.0;
  EXPECT_NEAR(wound.max_abs_input[0], bound, 1e-12);  // the step saturates the fin
  EXPECT_EQ(wound.integrator_frozen_samples, 0);
  EXPECT_GT(aw.integrator_frozen_samples, 0);
  const double o_wound = Overshoot(wound), o_aw = Overshoot(aw);
  EXPECT_LT(o_aw, 0.8 * o_wound);
  EXPECT_LT(aw.cost, 0.9 * wound.cost);
  EXPECT_LT(MaxErrorFrom(aw, "z", 44), 0.01);
  std::printf("saturating step (Q_I = 10): overshoot %.3f m -> %.3f m, J %.2f -> %.2f, %d frozen\n",
              o_wound, o_aw, wound.cost, aw.cost, aw.integrator_frozen_samples);
}

// offset_free: none (the default) writes none of the new keys (the golden outputs stay as they
// were); integral writes its weight and anti-windup rule; bad values are errors naming the key.
TEST(integral_action, KeysRoundTrip) {
  const Scenario none = LoadScenario(SourcePath("scenarios/rov-paper.yaml"));
  EXPECT_FALSE(none.resolved["controller"]["integral_weight"]);
  EXPECT_FALSE(none.resolved["controller"]["anti_windup"]);
  const Scenario on = LoadScenario(SourcePath("scenarios/rov-integral.yaml"));
  EXPECT_EQ(on.resolved["controller"]["offset_free"].as<std::string>(), "integral");
  EXPECT_TRUE(on.resolved["controller"]["integral_weight"]);
  EXPECT_EQ(on.resolved["controller"]["anti_windup"].as<std::string>(), "conditional");
  EXPECT_FALSE(on.resolved["controller"]["disturbance_observer_gain"]);
  for (const char* bad : {"controller.integral_weight=0", "controller.integral_weight=-1",
                          "controller.anti_windup=clamp"}) {
    try {
      LoadScenario(SourcePath("scenarios/rov-integral.yaml"), {bad});
      ADD_FAILURE() << bad << " accepted";
    } catch (const ScenarioError& e) {
      const std::string key = std::string(bad).substr(11, std::string(bad).find('=') - 11);
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace etsdre
