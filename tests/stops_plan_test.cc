// The stops plan (controller.packet_plan: stops, synthesis/control/stops_plan.h): the box QP
// against an enumeration of every active set; the condensed objective against the cost of the
// prediction simulated sample by sample; a plan at the stop inside the stops and no worse than
// the clamped unconstrained plan; the nominal robust run, where no stop is active in any plan,
// bit for bit today's packet; and draw 179 of the independent seed-1 Monte Carlo, which the plan
// does not rescue while a design that knows the draw's input matrix tracks it.
#include "etsdre/synthesis/control/stops_plan.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "etsdre/synthesis/control/hold_analysis.h"
#include "etsdre/synthesis/control/sdre_controller.h"
#include "etsdre/synthesis/control/tracking_form.h"
#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/synthesis/simulation/simulation.h"
#include "rov_test_plants.h"
#include "test_utilities.h"

namespace etsdre {
namespace {

using etsdre::testing::SourcePath;

// The minimizer of 0.5 y^T A y + b^T y over the box by trying every active set (each coordinate
// free, at its lower or at its upper bound): the one point that is feasible and has multipliers of
// the right sign (KKT; unique for A positive definite).
Eigen::VectorXd EnumeratedBoxQp(const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
                                const Eigen::VectorXd& lo, const Eigen::VectorXd& hi) {
  const int n = static_cast<int>(b.size());
  int patterns = 1;
  for (int i = 0; i < n; ++i) patterns *= 3;
  for (int p = 0; p < patterns; ++p) {
    std::vector<int> state(n);
    for (int i = 0, q = p; i < n; ++i, q /= 3) state[i] = q % 3;  // 0 free, 1 lower, 2 upper
    Eigen::VectorXd y = Eigen::VectorXd::Zero(n);
    std::vector<int> free;
    for (int i = 0; i < n; ++i) {
      if (state[i] == 1) y(i) = lo(i);
      if (state[i] == 2) y(i) = hi(i);
      if (state[i] == 0) free.push_back(i);
    }
    if (!free.empty()) {
      const int nf = static_cast<int>(free.size());
      Eigen::MatrixXd Aff(nf, nf);
      Eigen::VectorXd r(nf);
      for (int a = 0; a < nf; ++a) {
        r(a) = -b(free[a]);
        for (int i = 0; i < n; ++i)
          if (state[i] != 0) r(a) -= A(free[a], i) * y(i);
        for (int c = 0; c < nf; ++c) Aff(a, c) = A(free[a], free[c]);
      }
      const Eigen::VectorXd yf = Aff.llt().solve(r);
      for (int a = 0; a < nf; ++a) y(free[a]) = yf(a);
    }
    const Eigen::VectorXd g = A * y + b;
    bool kkt = true;
    for (int i = 0; i < n; ++i) {
      if (state[i] == 0) kkt = kkt && y(i) >= lo(i) - 1e-12 && y(i) <= hi(i) + 1e-12;
      if (state[i] == 1) kkt = kkt && g(i) >= -1e-12;  // pushing below the lower bound
      if (state[i] == 2) kkt = kkt && g(i) <= 1e-12;
    }
    if (kkt) return y;
  }
  ADD_FAILURE() << "no KKT point";
  return Eigen::VectorXd::Zero(n);
}

TEST(stops_plan, BoxQpIsTheMinimizerEveryActiveSetEnumerationFinds) {
  std::mt19937 rng(12);
  std::normal_distribution<double> N(0.0, 1.0);
  int with_active = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const int n = 6;
    Eigen::MatrixXd M(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) M(i, j) = N(rng);
    const Eigen::MatrixXd A = M * M.transpose() + 0.1 * Eigen::MatrixXd::Identity(n, n);
    Eigen::VectorXd b(n), lo(n), hi(n);
    for (int i = 0; i < n; ++i) {
      b(i) = 3 * N(rng);
      lo(i) = -0.5 - std::abs(N(rng));
      hi(i) = 0.5 + std::abs(N(rng));
    }
    const Eigen::VectorXd reference = EnumeratedBoxQp(A, b, lo, hi);
    Eigen::VectorXd y = Eigen::VectorXd::Zero(n);
    const BoxQpResult r = SolveBoxQp(A, b, lo, hi, y);
    ASSERT_TRUE(r.converged) << trial << ": residual " << r.kkt_residual;
    EXPECT_LE((y - reference).cwiseAbs().maxCoeff(), 1e-8) << trial;
    EXPECT_TRUE((y.array() >= lo.array()).all() && (y.array() <= hi.array()).all()) << trial;
    const Eigen::VectorXd free_min = A.llt().solve(-b);
    if ((free_min.array() < lo.array()).any() || (free_min.array() > hi.array()).any())
      ++with_active;
  }
  EXPECT_GE(with_active, 20);  // the instances exercise the bounds
}

// The controller at one state of the robust design (rov-robust-packet.yaml), its form evaluated.
struct PlanSetup {
  BuiltLoop loop;
  std::unique_ptr<TrackingForm> form;
  std::unique_ptr<SdreHinfController> ctrl;
  Eigen::VectorXd z;  // [z_d; d_hat]
};

void ControllerAt(PlanSetup* p, const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                  const Eigen::VectorXd& d_hat) {
  p->loop = BuildLoop(LoadScenario(SourcePath("scenarios/rov-robust-packet.yaml")));
  const LoopSpec& spec = p->loop.spec;
  p->form = std::make_unique<TrackingForm>(*spec.design, spec.reference, spec.sdc_weights,
                                           spec.augment_input, spec.alpha, true);
  p->ctrl =
      std::make_unique<SdreHinfController>(*p->form, spec.Qa, spec.R, ControllerOptionsOf(spec));
  p->ctrl->SetDisturbanceEstimate(d_hat);
  const Eigen::VectorXd zd = spec.reference.InitialState();
  ASSERT_TRUE(p->ctrl->Sample(0.0, x, u, zd, Eigen::VectorXd::Zero(1), true).admissible);
  p->z.resize(zd.size() + d_hat.size());
  p->z << zd, d_hat;
}

// J_H of (P) by simulating the sampled prediction sample by sample from positions y.
double SimulatedCost(const PlanSetup& p, const Eigen::VectorXd& u0, const Eigen::VectorXd& y,
                     double T) {
  const TrackingForm& f = *p.form;
  const int na = f.na(), nd = f.nd(), H = static_cast<int>(y.size());
  Eigen::MatrixXd A = f.FullA();
  A.diagonal().array() += f.alpha();
  Eigen::MatrixXd Phi, G;
  HeldExponentials(A, f.FullB1(), T, &Phi, &G);
  Eigen::VectorXd s(na + nd);
  s << p.ctrl->error(), p.z;
  const Eigen::MatrixXd& Qa = p.loop.spec.Qa;
  const Eigen::MatrixXd& R = p.loop.spec.R;
  double J = 0, u_prev = u0(0);
  for (int i = 0; i < H; ++i) {
    Eigen::VectorXd v(1);
    v(0) = (y(i) - u_prev) / T;
    u_prev = y(i);
    if (i > 0) J += T * s.head(na).dot(Qa * s.head(na));
    J += T * v.dot(R * v);
    s = (Phi * s + G * v).eval();
    EXPECT_NEAR(s(na - 1) + (f.Hd() * s.tail(nd))(na - 1), y(i), 1e-9);  // u is the position
  }
  const Eigen::VectorXd e = s.head(na), z = s.tail(nd);
  return J + e.dot(p.ctrl->P11() * e) + 2 * e.dot(p.ctrl->P12() * z);
}

Eigen::VectorXd Vec(std::initializer_list<double> v) {
  Eigen::VectorXd r(static_cast<Eigen::Index>(v.size()));
  int i = 0;
  for (double a : v) r(i++) = a;
  return r;
}

TEST(stops_plan, CondensedObjectiveIsTheSimulatedCostOfThePrediction) {
  PlanSetup p;
  const Eigen::VectorXd x = Vec({-0.3, -0.1, -1.2, -0.2}), u = Vec({-0.6});
  ControllerAt(&p, x, u, Vec({-0.4, -0.8}));
  const double T = p.loop.spec.simulation.sampling_time;
  StopsPlanner planner(*p.form, p.loop.spec.Qa, p.loop.spec.R, T, 25);
  planner.Plan(p.ctrl->error(), p.z, u, p.ctrl->P11(), p.ctrl->P12());
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-0.78, 0.78);
  Eigen::VectorXd y1(25), y2(25);
  for (int i = 0; i < 25; ++i) {
    y1(i) = U(rng);
    y2(i) = U(rng);
  }
  // (P) = Objective + a constant: differences agree.
  const double dJ = SimulatedCost(p, u, y1, T) - SimulatedCost(p, u, y2, T);
  const double dO = 2 * (planner.Objective(y1) - planner.Objective(y2));
  EXPECT_NEAR(dO, dJ, 1e-9 * std::max(1.0, std::abs(dJ)));
  EXPECT_GT(std::abs(dJ), 1e-3);  // not two equal costs by chance
}

TEST(stops_plan, PlanAtTheStopStaysInsideAndBeatsTheClampedFreePlan) {
  PlanSetup p;
  const double stop = -M_PI / 4;
  // At the lower stop, above the set-point and rising: the free plan leaves the stops.
  const Eigen::VectorXd x = Vec({-0.3, -0.1, -1.2, -0.3}), u = Vec({stop});
  ControllerAt(&p, x, u, Vec({-0.6, -0.85}));
  const double T = p.loop.spec.simulation.sampling_time;
  const int H = 50;
  StopsPlanner planner(*p.form, p.loop.spec.Qa, p.loop.spec.R, T, H);
  ASSERT_TRUE(planner.Plan(p.ctrl->error(), p.z, u, p.ctrl->P11(), p.ctrl->P12()));
  ASSERT_TRUE(planner.last_solve().converged) << planner.last_solve().kkt_residual;
  const Eigen::MatrixXd& y = planner.positions();
  EXPECT_GE(y.minCoeff(), stop - 1e-12);
  EXPECT_LE(y.maxCoeff(), -stop + 1e-12);
  // Rates and positions agree: u_{i+1} = u_i + T v_i.
  double pos = u(0);
  for (int i = 0; i < H; ++i) {
    pos += T * planner.rates()(0, i);
    EXPECT_NEAR(pos, y(0, i), 1e-12);
  }
  // The constrained optimum is no worse than the free optimum clamped into the stops, and no
  // better than the free optimum.
  const Eigen::VectorXd yv = Eigen::Map<const Eigen::VectorXd>(y.data(), H);
  const Eigen::VectorXd free_min = planner.A().llt().solve(-planner.b());
  EXPECT_TRUE((free_min.array() < stop - 1e-6).any());  // the free plan passes the stop
  const Eigen::VectorXd clamped = free_min.cwiseMax(stop).cwiseMin(-stop);
  EXPECT_LE(planner.Objective(yv), planner.Objective(clamped) + 1e-9);
  EXPECT_GE(planner.Objective(yv), planner.Objective(free_min) - 1e-9);
  EXPECT_LT(planner.Objective(yv), planner.Objective(clamped) - 1e-6);  // the plan is not a clamp
}

RunResult RunRobust(std::vector<std::string> sets) {
  sets.push_back("simulation.output_dt=0.2");
  return RunClosedLoop(
      BuildLoop(LoadScenario(SourcePath("scenarios/rov-robust-packet.yaml"), sets)).spec);
}

TEST(stops_plan, NoStopActiveInAnyPlanIsTodaysPacketBitForBit) {
  const RunResult sdre = RunRobust({});
  const RunResult stops = RunRobust({"controller.packet_plan=stops"});
  ASSERT_EQ(sdre.status, RunStatus::kOk) << sdre.message;
  ASSERT_EQ(stops.status, RunStatus::kOk) << stops.message;
  EXPECT_EQ(stops.stops_plans, 0);  // the nominal plant: every horizon plan inside the stops
  EXPECT_EQ(stops.transmissions, sdre.transmissions);
  EXPECT_EQ(stops.cost, sdre.cost);
  EXPECT_EQ(stops.commands, sdre.commands);
}

// Draw 179 of `etsdre montecarlo scenarios/rov-robust-packet.yaml --runs 200 --spread 0.5
// --seed 1` (its runs.csv row; trim fin -39.29 deg, inside the stops).
TEST(stops_plan, Draw179MissesWithThePlanAndTracksWithItsInputMatrixKnown) {
  std::vector<std::string> sets = Draw179("plant");
  sets.push_back("controller.packet_plan=stops");
  const RunResult planned = RunRobust(sets);
  ASSERT_EQ(planned.status, RunStatus::kOk) << planned.message;
  EXPECT_GT(planned.stops_plans, 50);  // the plan is at work
  EXPECT_FALSE(planned.tracked_at_end);
  EXPECT_GT(planned.max_tracking_error_window, 1.0);  // the saturated cycle remains
  // The design model given the draw's fin coefficients and inertias (b1 = M^-1 v^2 [Z_vv; M_vv]):
  for (const char* k :
       {"M_vv=-4.434340375", "Z_vv=-4.537858753", "m=44.82399821", "I_yy=2.231972039"})
    sets.push_back(std::string("model.parameters.") + k);
  const RunResult known = RunRobust(sets);
  ASSERT_EQ(known.status, RunStatus::kOk) << known.message;
  EXPECT_TRUE(known.tracked_at_end);
  EXPECT_LT(known.max_tracking_error_window, 0.01);
}

TEST(stops_plan, ScenarioRejectsThePlanWhereItDoesNotApply) {
  const auto message = [](const std::vector<std::string>& sets) -> std::string {
    try {
      LoadScenario(SourcePath("scenarios/rov-robust-packet.yaml"), sets);
    } catch (const ScenarioError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(message({"controller.packet_plan=stops", "controller.hold=generator"})
                .find("controller.packet_plan"),
            std::string::npos);
  EXPECT_NE(message({"controller.packet_plan=stops", "controller.plan_horizon=5"})
                .find("controller.plan_horizon"),
            std::string::npos);
  EXPECT_NE(message({"controller.packet_plan=mpc"}).find("controller.packet_plan"),
            std::string::npos);
}

}  // namespace
}  // namespace etsdre
