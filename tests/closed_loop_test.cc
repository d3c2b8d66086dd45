// The closed loop: trigger mathematics along real runs, agreement with the periodic baseline,
// reproducibility, integration accuracy, the infeasible-SDRE policies, the shipped scenarios,
// offset-free tracking (controller.offset_free).
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>

#include "etsdre/models/registry.h"
#include "etsdre/synthesis/control/tracking_form.h"
#include "etsdre/synthesis/riccati/tracking_riccati.h"
#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/synthesis/simulation/simulation.h"
#include "test_utilities.h"

namespace etsdre {
namespace {

using etsdre::testing::SourcePath;

Scenario Paper(const std::vector<std::string>& sets = {}) {
  return LoadScenario(SourcePath("scenarios/rov-paper.yaml"), sets);
}

RunResult RunPaper(const Scenario& s) {
  BuiltLoop b = BuildLoop(s);
  return RunClosedLoop(b.spec);
}

TEST(closed_loop, PaperScenarioRunsAndCountsAreConsistent) {
  const RunResult r = RunPaper(Paper());
  ASSERT_EQ(r.status, RunStatus::kOk) << r.message;
  EXPECT_EQ(r.samples, 225);
  EXPECT_EQ(r.sample_time.size(), 225u);
  int tx = 0;
  for (char c : r.transmitted) tx += c;
  EXPECT_EQ(tx, r.transmissions);
  EXPECT_EQ(r.transmitted[0], 1);  // the first sample always transmits
  EXPECT_NEAR(r.reduction_percent, 100.0 * (1.0 - r.transmissions / 225.0), 1e-12);
  EXPECT_GT(r.reduction_percent, 0.0);
  EXPECT_LT(r.reduction_percent, 100.0);
  EXPECT_TRUE(std::isfinite(r.cost) && r.cost > 0);
  EXPECT_LE(r.max_abs_input[0], 45.0 * M_PI / 180.0 + 1e-15);  // sat(u) never exceeds the bound
  EXPECT_DOUBLE_EQ(r.t_end, 45.0);
  // Rows: t = 0, 0.02, ..., 45 (2251 rows), each with every column.
  EXPECT_EQ(r.rows.size(), 2251u);
  for (const auto& row : r.rows) ASSERT_EQ(row.size(), r.columns.size());
  // Transmission flags in the trajectory equal the per-sample record.
  const int txcol = static_cast<int>(r.columns.size()) - 1;
  int tx_rows = 0;
  for (const auto& row : r.rows) tx_rows += row[txcol] > 0.5;
  EXPECT_EQ(tx_rows, r.transmissions);
}

TEST(closed_loop, PeriodicTransmitsEverySample) {
  const RunResult r = RunPaper(Paper({"controller.trigger=periodic"}));
  ASSERT_EQ(r.status, RunStatus::kOk) << r.message;
  EXPECT_EQ(r.transmissions, r.samples);
  EXPECT_EQ(r.reduction_percent, 0.0);
}

// Up to the first sample at which the event-triggered loop holds, it has transmitted every
// candidate, so its trajectory must equal the periodic baseline's exactly.
TEST(closed_loop, EventAndPeriodicAgreeUntilTheFirstHold) {
  const RunResult ev = RunPaper(Paper({"controller.sigma=0.35"}));
  const RunResult pe = RunPaper(Paper({"controller.trigger=periodic"}));
  size_t first_hold = 0;
  while (first_hold < ev.transmitted.size() && ev.transmitted[first_hold]) ++first_hold;
  ASSERT_GT(first_hold, 0u);
  ASSERT_LT(first_hold, ev.transmitted.size());
  const double t_hold = ev.sample_time[first_hold];
  size_t compared = 0;
  // Every column before the first hold; at the hold instant itself the states (t, w, q, z,
  // theta, fin angle) still agree while the commands part.
  for (size_t k = 0; k < ev.rows.size() && ev.rows[k][0] <= t_hold + 1e-12; ++k, ++compared) {
    const bool at_hold = ev.rows[k][0] > t_hold - 1e-12;
    const size_t ncols = at_hold ? 6 : ev.rows[k].size() - 2;  // all but eta and transmitted
    for (size_t c = 0; c < ncols; ++c)
      ASSERT_EQ(ev.rows[k][c], pe.rows[k][c]) << "row " << k << " column " << ev.columns[c];
  }
  EXPECT_GT(compared, 0u);
  for (size_t i = 0; i <= first_hold; ++i) EXPECT_EQ(ev.candidates(0, i), pe.candidates(0, i));
  EXPECT_NE(ev.rows.back()[5], pe.rows.back()[5]);
  // After the first hold the runs differ.
  EXPECT_NE(ev.rows.back()[3], pe.rows.back()[3]);
}

TEST(closed_loop, ReproducibleBitForBit) {
  const RunResult a = RunPaper(Paper());
  const RunResult b = RunPaper(Paper());
  ASSERT_EQ(a.rows.size(), b.rows.size());
  for (size_t k = 0; k < a.rows.size(); ++k) ASSERT_EQ(a.rows[k], b.rows[k]);
  EXPECT_EQ(a.cost, b.cost);
}

// Theorem 1 with Remark 4: at every sample where the loop holds (eta < 0), the frozen-P
// Lyapunov derivative of V = X^T P X along the design model with the held input and D = 0,
// computed on the full (na + nd) matrices, satisfies Vdot <= -sigma X^T M X - 2 gamma^-2
// |B2^T P X|^2 (the paper's (13) adds the worst-case disturbance, hence the last term).
TEST(closed_loop, LyapunovDecreaseAtHeldSamples) {
  Scenario s = Paper({"controller.sigma=0.5"});
  BuiltLoop b = BuildLoop(s);
  const RunResult r = RunClosedLoop(b.spec);
  ASSERT_EQ(r.status, RunStatus::kOk);
  const LoopSpec& L = b.spec;
  TrackingForm form(*L.design, L.reference, L.sdc_weights, L.augment_input, L.alpha);
  GameRiccatiOptions ro = L.controller.riccati;
  ro.compute_p22 = true;
  TrackingRiccatiSolver solver(form.na(), form.nd(), form.m(), form.q(), ro);
  const int n = L.design->num_states(), na = form.na(), nd = form.nd();
  const double gamma = b.gamma, sigma = L.controller.sigma;
  Eigen::VectorXd held = Eigen::VectorXd::Zero(1);
  int checked = 0;
  // Rebuild the sampled states from the trajectory rows (rows at every sample instant).
  const double T = L.simulation.sampling_time;
  for (size_t i = 0; i < r.sample_time.size(); ++i) {
    const double t = r.sample_time[i];
    const size_t row = static_cast<size_t>(std::lround(t / L.simulation.output_dt));
    ASSERT_NEAR(r.rows[row][0], t, 1e-9);
    Eigen::VectorXd x(n), u(1), zd(nd);
    for (int k = 0; k < n; ++k) x(k) = r.rows[row][1 + k];
    u(0) = r.rows[row][1 + n];
    zd = L.reference.StateAt(t);
    form.Evaluate(x, u);
    const GameRiccatiSummary& sm =
        solver.Solve(form.Aa(), form.Aad(), form.Ad(), form.B1a(), form.B2a(), L.Qa, L.R, gamma);
    ASSERT_TRUE(sm.ok()) << sm.BriefReport();
    if (!r.transmitted[i] && i > 0) {
      const Eigen::MatrixXd A = form.FullA(), B1 = form.FullB1(), B2 = form.FullB2();
      const Eigen::MatrixXd& P = solver.P();
      Eigen::VectorXd X(na + nd);
      Eigen::VectorXd xi(na);
      xi << x, u;
      X << xi - form.Hd() * zd, zd;
      const double disc = std::exp(-L.alpha * t);
      X *= disc;
      const Eigen::VectorXd Uh = disc * held;
      const Eigen::MatrixXd K = L.R.llt().solve(B1.transpose() * P);
      Eigen::MatrixXd Qt = Eigen::MatrixXd::Zero(na + nd, na + nd);
      Qt.topLeftCorner(na, na) = L.Qa;
      const Eigen::MatrixXd M =
          Qt + K.transpose() * L.R * K - P * B2 * B2.transpose() * P / (gamma * gamma);
      const double vdot = 2.0 * X.dot(P * (A * X + B1 * Uh));
      const double bound =
          -sigma * X.dot(M * X) - 2.0 * (B2.transpose() * P * X).squaredNorm() / (gamma * gamma);
      EXPECT_LE(vdot, bound + 1e-9 * (1 + std::abs(bound))) << "t = " << t;
      // And eta, recomputed here, is the slack: eta = Vdot_paper + sigma X^T M X < 0.
      EXPECT_NEAR(r.eta[i],
                  vdot + 2.0 * (B2.transpose() * P * X).squaredNorm() / (gamma * gamma) +
                      sigma * X.dot(M * X),
                  1e-7 * (1 + std::abs(r.eta[i])));
      ++checked;
    }
    if (r.transmitted[i]) held = r.candidates.col(i);
    (void)T;
  }
  EXPECT_GT(checked, 20);
}

// V(X(iT)) = X^T P(X) X along a nominal (disturbance-free) event-triggered run of the
// pendulum decreases from sample to sample up to the sampled-data slack: never grows by more
// than 1 % of its value, and falls by two orders of magnitude over the run.
TEST(closed_loop, LyapunovFunctionDecreasesAlongNominalPendulumRun) {
  Scenario s =
      LoadScenario(SourcePath("scenarios/pendulum.yaml"),
                   {"reference=[]", "controller.Q={theta: 20, omega: 1}", "simulation.t_final=6"});
  BuiltLoop b = BuildLoop(s);
  const RunResult r = RunClosedLoop(b.spec);
  ASSERT_EQ(r.status, RunStatus::kOk) << r.message;
  const LoopSpec& L = b.spec;
  TrackingForm form(*L.design, L.reference, L.sdc_weights, L.augment_input, L.alpha);
  TrackingRiccatiSolver solver(form.na(), form.nd(), form.m(), form.q(), L.controller.riccati);
  std::vector<double> V;
  for (size_t i = 0; i < r.sample_time.size(); ++i) {
    const double t = r.sample_time[i];
    const auto& row = r.rows[static_cast<size_t>(std::lround(t / L.simulation.output_dt))];
    Eigen::VectorXd x(2), u(1), xi(3);
    x << row[1], row[2];
    u << row[3];
    xi << x, u;
    form.Evaluate(x, u);
    ASSERT_TRUE(
        solver.Solve(form.Aa(), form.Aad(), form.Ad(), form.B1a(), form.B2a(), L.Qa, L.R, b.gamma)
            .ok());
    const double disc = std::exp(-L.alpha * t);
    V.push_back(disc * disc * xi.dot(solver.P11() * xi));
  }
  int increases = 0;
  for (size_t i = 1; i < V.size(); ++i) {
    EXPECT_LE(V[i], V[i - 1] * 1.01 + 1e-12) << "sample " << i;
    increases += V[i] > V[i - 1];
  }
  EXPECT_LT(V.back(), 1e-2 * V.front());
  EXPECT_LT(r.transmissions, r.samples);
}

// The plant integration meets the accuracy docs/paper-scenario.md asks for (relative 1e-8 or
// better): with the default tolerances every state of every output row, and J, agree with a run at
// rtol = 1e-13 to 1e-8.
TEST(closed_loop, IntegrationAccuracy) {
  for (const char* trigger : {"controller.trigger=periodic", "controller.trigger=event"}) {
    SCOPED_TRACE(trigger);
    const RunResult a = RunPaper(Paper({trigger}));
    const RunResult b =
        RunPaper(Paper({trigger, "simulation.rtol=1e-13", "simulation.atol=1e-15"}));
    ASSERT_EQ(a.status, RunStatus::kOk);
    ASSERT_EQ(b.status, RunStatus::kOk);
    ASSERT_EQ(a.rows.size(), b.rows.size());
    ASSERT_EQ(a.transmissions, b.transmissions);
    double worst = 0;
    for (size_t k = 0; k < a.rows.size(); ++k)
      for (size_t c = 1; c <= 5; ++c)
        worst =
            std::max(worst, std::abs(a.rows[k][c] - b.rows[k][c]) / (1 + std::abs(b.rows[k][c])));
    EXPECT_LT(worst, 1e-8);
    EXPECT_NEAR(a.cost, b.cost, 1e-8 * b.cost);
  }
}

TEST(closed_loop, PrintedGammaIsInfeasibleAndPoliciesReport) {
  // gamma = 1 as printed: no admissible solution at the first sample; `fail` stops there.
  const RunResult f = RunPaper(Paper({"controller.gamma=1", "controller.on_infeasible=fail"}));
  EXPECT_EQ(f.status, RunStatus::kInfeasible);
  EXPECT_NE(f.message.find("t = 0 s"), std::string::npos) << f.message;
  EXPECT_NE(f.message.find("z="), std::string::npos) << f.message;  // the state is named
  ASSERT_EQ(f.infeasible.size(), 1u);
  EXPECT_EQ(f.infeasible[0].action, SampleAction::kFailed);
  // `hold` cannot hold at the first sample either.
  EXPECT_EQ(RunPaper(Paper({"controller.gamma=1", "controller.on_infeasible=hold"})).status,
            RunStatus::kInfeasible);
  // `raise_gamma` solves every sample at (1 + margin) gamma*(X).
  const RunResult g =
      RunPaper(Paper({"controller.gamma=1", "controller.on_infeasible=raise_gamma"}));
  ASSERT_EQ(g.status, RunStatus::kOk) << g.message;
  EXPECT_EQ(static_cast<int>(g.infeasible.size()), g.samples);
  for (const auto& s : g.infeasible) {
    EXPECT_EQ(s.action, SampleAction::kRaisedGamma);
    EXPECT_GT(s.gamma, 5.0);  // gamma*(X) is about 5.1 for the paper's ROV
  }
}

TEST(closed_loop, HoldPolicyKeepsTheLastGain) {
  // Slightly above gamma*(X0) ~ 5.09: admissible at the start, not everywhere along the run.
  const RunResult h = RunPaper(Paper(
      {"controller.gamma=5.2", "controller.on_infeasible=hold", "controller.trigger=periodic"}));
  ASSERT_FALSE(h.infeasible.empty());
  for (const auto& s : h.infeasible) EXPECT_EQ(s.action, SampleAction::kHeld);
  EXPECT_EQ(h.infeasible.front().status == RiccatiStatus::kIndefinite ||
                h.infeasible.front().status == RiccatiStatus::kImaginaryAxis,
            true)
      << ToString(h.infeasible.front().status);
}

TEST(closed_loop, ShippedScenariosRun) {
  for (const auto& entry : std::filesystem::directory_iterator(SourcePath("scenarios"))) {
    if (entry.path().extension() != ".yaml") continue;
    SCOPED_TRACE(entry.path().string());
    const Scenario s = LoadScenario(entry.path().string());
    BuiltLoop b = BuildLoop(s);
    const RunResult r = RunClosedLoop(b.spec);
    EXPECT_EQ(r.status, RunStatus::kOk) << r.message;
    EXPECT_TRUE(r.tracked_at_end || entry.path().stem() == "rov-fig7")
        << r.max_tracking_error_window;
  }
}

/// Over the settled windows [10, 15), [25, 30), [40, 45) s (the last 5 s before each step):
/// the mean |z - beta| of the trajectory rows, |z - beta| at the windows' last row, and the
/// transmissions at the window samples.
struct Settled {
  double mean_error = 0, last_error = 0;
  int transmissions = 0, samples = 0;
};
Settled SettledWindows(const RunResult& r) {
  int iz = -1, iref = -1;
  for (size_t c = 0; c < r.columns.size(); ++c) {
    if (r.columns[c] == "z") iz = static_cast<int>(c);
    if (r.columns[c] == "ref_z") iref = static_cast<int>(c);
  }
  Settled s;
  int rows = 0;
  for (const double a : {10.0, 25.0, 40.0}) {
    for (const auto& row : r.rows)
      if (row[0] >= a - 1e-9 && row[0] < a + 5 - 1e-9) {
        s.mean_error += std::abs(row[iz] - row[iref]);
        s.last_error =
            std::max(s.last_error, row[0] > a + 4.9 ? std::abs(row[iz] - row[iref]) : 0.0);
        ++rows;
      }
    for (size_t i = 0; i < r.sample_time.size(); ++i)
      if (r.sample_time[i] >= a - 1e-9 && r.sample_time[i] < a + 5 - 1e-9) {
        s.transmissions += r.transmitted[i];
        ++s.samples;
      }
  }
  s.mean_error /= rows;
  return s;
}

// offset_free: disturbance_model on the nominal paper scenario (scenarios/rov-offset-free.yaml):
// the estimate stays at the design's w0 (plant = design), the 6.6 cm buoyancy offset of `none`
// is gone (below 1 mm at the end of each window; the window means, about 2 mm periodic, are the
// tail of the lightly damped settling after each 1 m step, not an offset), and the event
// trigger stops firing at nearly every settled sample.
TEST(closed_loop, OffsetFreeRemovesTheBuoyancyOffset) {
  const auto run = [](const std::string& file, const std::string& trigger) {
    return RunPaper(LoadScenario(SourcePath(file), {"controller.trigger=" + trigger}));
  };
  const RunResult none_p = run("scenarios/rov-paper.yaml", "periodic");
  const RunResult none_e = run("scenarios/rov-paper.yaml", "event");
  const RunResult of_p = run("scenarios/rov-offset-free.yaml", "periodic");
  const RunResult of_e = run("scenarios/rov-offset-free.yaml", "event");
  for (const RunResult* r : {&none_p, &none_e, &of_p, &of_e})
    ASSERT_EQ(r->status, RunStatus::kOk) << r->message;
  EXPECT_EQ(none_p.disturbance_estimates.size(), 0);
  ASSERT_EQ(of_p.disturbance_estimates.rows(), 2);
  ASSERT_EQ(of_p.disturbance_estimates.cols(), 225);
  const std::unique_ptr<Model> rov = CreateModel("rov");
  Eigen::VectorXd w0(2);
  rov->ConstantDisturbance(w0);
  for (int i = 0; i < 225; ++i)
    EXPECT_LT((of_p.disturbance_estimates.col(i) - w0).norm(), 1e-6 * w0.norm()) << i;

  const Settled sn = SettledWindows(none_p), sne = SettledWindows(none_e);
  const Settled so = SettledWindows(of_p), soe = SettledWindows(of_e);
  EXPECT_GT(sn.mean_error, 0.06);  // today: 6.6 cm short of every set-point
  EXPECT_GT(sne.transmissions, 70);
  EXPECT_LT(so.last_error, 1e-3);
  EXPECT_LT(so.mean_error, 3e-3);
  EXPECT_LT(soe.last_error, 2e-3);
  EXPECT_LT(soe.transmissions, 50);
  EXPECT_LT(of_p.cost, none_p.cost);
  // The steady state itself is offset-free, whatever alpha (tracking_form.h): 30 s after the
  // last step.
  for (const char* alpha : {"1e-4", "1e-3"}) {
    const RunResult longer =
        RunPaper(LoadScenario(SourcePath("scenarios/rov-offset-free.yaml"),
                              {"controller.trigger=periodic", "simulation.t_final=60",
                               std::string("controller.alpha=") + alpha}));
    ASSERT_EQ(longer.status, RunStatus::kOk) << longer.message;
    EXPECT_LT(std::abs(longer.rows.back()[3] - longer.rows.back()[6]), 1e-7) << alpha;
  }
  std::printf(
      "settled mean |z - beta| [mm]: none %.3f / %.3f, disturbance_model %.3f / %.3f "
      "(periodic / event); settled transmissions (event) %d -> %d of %d\n",
      1e3 * sn.mean_error, 1e3 * sne.mean_error, 1e3 * so.mean_error, 1e3 * soe.mean_error,
      sne.transmissions, soe.transmissions, soe.samples);
}

// A plant with 10 % more weight (net buoyancy +22.9 N instead of -7 N): the estimate leaves the
// design's w0 and settles at the plant's equivalent constant disturbance, and the loop tracks.
TEST(closed_loop, OffsetFreeEstimatesAnotherPlantsBuoyancy) {
  Scenario s =
      LoadScenario(SourcePath("scenarios/rov-offset-free.yaml"), {"controller.trigger=periodic"});
  BuiltLoop b = BuildLoop(s);
  ParameterSet p = b.plant->parameters();
  p.Set("W", 1.1 * p.Get("W"));
  const std::shared_ptr<const Model> heavy = b.plant->WithParameters(p);
  b.spec.plant = heavy.get();
  const RunResult r = RunClosedLoop(b.spec);
  ASSERT_EQ(r.status, RunStatus::kOk) << r.message;
  EXPECT_TRUE(r.tracked_at_end);
  // d_eq(x) = w0_design + b2^+ (f_plant(x) - f_design(x)) at the final state.
  const Eigen::VectorXd x = Eigen::Map<const Eigen::VectorXd>(r.rows.back().data() + 1, 4);
  Eigen::VectorXd fp(4), fd(4), w0(2);
  Eigen::MatrixXd b2(4, 2);
  heavy->Drift(x, fp);
  b.design->Drift(x, fd);
  b.design->DisturbanceMatrix(x, b2);
  b.design->ConstantDisturbance(w0);
  const Eigen::VectorXd d_eq = w0 + b2.completeOrthogonalDecomposition().solve(fp - fd);
  const Eigen::VectorXd d_end = r.disturbance_estimates.col(r.samples - 1);
  EXPECT_LT((d_end - d_eq).norm(), 1e-3 * (d_eq - w0).norm());
  EXPECT_LT(SettledWindows(r).last_error, 1e-3);
}

// offset_free: none (the default) is not written to resolved scenarios, so the outputs of
// every existing scenario stay as they were (tests/golden); disturbance_model round-trips.
TEST(closed_loop, OffsetFreeKeysRoundTrip) {
  const Scenario none = Paper();
  EXPECT_FALSE(none.resolved["controller"]["offset_free"]);
  const Scenario on = LoadScenario(SourcePath("scenarios/rov-offset-free.yaml"));
  EXPECT_EQ(on.resolved["controller"]["offset_free"].as<std::string>(), "disturbance_model");
  EXPECT_EQ(on.resolved["controller"]["disturbance_observer_gain"].as<double>(), 0.5);
  EXPECT_THROW(LoadScenario(SourcePath("scenarios/rov-offset-free.yaml"),
                            {"controller.disturbance_observer_gain=0"}),
               ScenarioError);
}

}  // namespace
}  // namespace etsdre
