// The transient check of the Monte Carlo (verify/montecarlo/transient_witness.h): a witness is a
// fin history within the stops that the loop's own integrator keeps inside the tracking band;
// a plant with almost no fin left at its trim has none.
#include "etsdre/verify/montecarlo/transient_witness.h"

#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "etsdre/synthesis/common/random.h"
#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/verify/montecarlo/monte_carlo.h"
#include "test_utilities.h"

namespace etsdre {
namespace {

using etsdre::testing::SourcePath;

// The independent draw `run` of `etsdre montecarlo FILE --runs 200 --spread 0.5 --seed 1`.
std::shared_ptr<const Model> SeedOneDraw(const BuiltLoop& loop, int run) {
  const Model& nominal = *loop.plant;
  const ParameterSet p = DrawParameters(nominal.parameters(), nominal.fixed_parameters(), 0.5,
                                        SplitMix64(1 + static_cast<std::uint64_t>(run)), {});
  return std::shared_ptr<const Model>(nominal.WithParameters(p));
}

// Draw 179 (trim fin -39.3 deg): the law cycles from stop to stop and misses; a history within
// the stops from the law's state at the last step tracks, and replaying it reproduces the
// verdict's error with the same integrator.
TEST(transient_witness, FindsAWitnessForAFeasibleMiss) {
  const BuiltLoop loop = BuildLoop(LoadScenario(SourcePath("scenarios/rov-robust-packet.yaml")));
  const std::shared_ptr<const Model> plant = SeedOneDraw(loop, 179);
  EXPECT_NEAR(plant->parameters().Get("W") - plant->parameters().Get("B0"), -24.104, 1e-2);
  LoopSpec spec = loop.spec;
  spec.plant = plant.get();
  const RunResult law = RunClosedLoop(spec);
  ASSERT_EQ(law.status, RunStatus::kOk);
  EXPECT_FALSE(law.tracked_at_end);
  EXPECT_GT(law.max_tracking_error_window, 10 * spec.simulation.tracking_band);

  const WitnessResult w = SearchTrackingWitness(spec);
  ASSERT_EQ(w.verdict, WitnessVerdict::kReachable) << w.witness_error;
  EXPECT_DOUBLE_EQ(w.t_start, 30.0);  // the last step before the window [40, 45]
  EXPECT_LT(w.witness_error, spec.simulation.tracking_band);
  // The search model (RK4, 4 steps per sample) and the loop's Dormand-Prince agree.
  EXPECT_NEAR(w.witness_error, w.search_error, 5e-3);
  // Knots u_0 .. u_75 at t = 30 + 0.2 k, every one within the stops.
  ASSERT_EQ(w.inputs.rows(), 1);
  ASSERT_EQ(w.inputs.cols(), 76);
  const InputBound b = plant->input_bounds()[0];
  for (Eigen::Index k = 0; k < w.inputs.cols(); ++k) {
    EXPECT_GE(w.inputs(0, k), b.lower) << k;
    EXPECT_LE(w.inputs(0, k), b.upper) << k;
  }
}

// Draw 162 (trim fin -44.56 deg: 0.44 deg left to the stop that drives the descent): from the
// law's state at t = 30 s no history found reaches the band; the best is no worse than the fin
// at the stop all along, which falls short as well.
TEST(transient_witness, NoWitnessWhenTheFinMarginIsTiny) {
  const BuiltLoop loop = BuildLoop(LoadScenario(SourcePath("scenarios/rov-robust-packet.yaml")));
  const std::shared_ptr<const Model> plant = SeedOneDraw(loop, 162);
  LoopSpec spec = loop.spec;
  spec.plant = plant.get();
  const RunResult law = RunClosedLoop(spec);
  ASSERT_EQ(law.status, RunStatus::kOk);
  EXPECT_FALSE(law.tracked_at_end);
  const WitnessResult w = SearchTrackingWitness(spec);
  ASSERT_EQ(w.verdict, WitnessVerdict::kNoWitness);
  EXPECT_GE(w.witness_error, spec.simulation.tracking_band);
  ASSERT_TRUE(std::isfinite(w.witness_error));
  // The fin at its lower stop from the first knot on (the "stop, then trim" history with the
  // stop throughout), replayed from the same state.
  Eigen::MatrixXd stop =
      Eigen::MatrixXd::Constant(1, w.inputs.cols(), plant->input_bounds()[0].lower);
  stop(0, 0) = w.inputs(0, 0);
  LoopSpec prefix = spec;
  prefix.simulation.t_final = w.t_start;
  const RunResult to_step = RunClosedLoop(prefix);
  ASSERT_EQ(to_step.status, RunStatus::kOk);
  const std::vector<double>& last = to_step.rows.back();
  const Eigen::VectorXd x = Eigen::Map<const Eigen::VectorXd>(last.data() + 1, 4);
  const double at_stop = ReplayWitness(spec, w.t_start, x, stop.col(0), stop);
  EXPECT_GE(at_stop, spec.simulation.tracking_band);
  EXPECT_LE(w.witness_error, at_stop + 1e-3);
}

// Draw 185 (trim fin -43.85 deg) from rest at the trim of z = -2.5 m at t = 30 s: the fin
// reaches the -45 deg stop one sample later at the earliest (the rate-driven actuator), and no
// history found reaches the band by the window; the best is no worse than the stop through
// 40.2 s, then the trim (docs/simulation.md: 0.103 m).
TEST(transient_witness, FromRestMissesByTheActuatorRamp) {
  const BuiltLoop loop = BuildLoop(LoadScenario(SourcePath("scenarios/rov-robust-packet.yaml")));
  const std::shared_ptr<const Model> plant = SeedOneDraw(loop, 185);
  LoopSpec spec = loop.spec;
  spec.plant = plant.get();
  WitnessOptions o;
  o.from = WitnessFrom::kRest;
  const WitnessResult w = SearchTrackingWitness(spec, o);
  ASSERT_EQ(w.verdict, WitnessVerdict::kNoWitness) << w.message;
  EXPECT_DOUBLE_EQ(w.t_start, 30.0);
  ASSERT_FALSE(w.trajectory.empty());
  // The start is at rest: f(x) + b1(x) u + b2(x) d = 0 at the first row, z at -2.5 m.
  const std::vector<double>& r0 = w.trajectory.front();
  EXPECT_DOUBLE_EQ(r0[0], 30.0);
  const Eigen::VectorXd x = Eigen::Map<const Eigen::VectorXd>(r0.data() + 1, 4);
  Eigen::VectorXd f(4);
  Eigen::MatrixXd b1(4, 1);
  plant->Drift(x, f);
  plant->InputMatrix(x, b1);
  EXPECT_LT((f + b1 * r0[5]).norm(), 1e-8);
  EXPECT_NEAR(x(2), -2.5, 1e-9);
  EXPECT_NEAR(r0[5], w.inputs(0, 0), 0);
  EXPECT_NEAR(r0[5] * 180 / M_PI, -43.85, 0.05);
  // The stop from the first interval to 40.2 s, then the trim.
  Eigen::MatrixXd stop = Eigen::MatrixXd::Constant(1, w.inputs.cols(), w.inputs(0, 0));
  for (Eigen::Index k = 1; k <= 51; ++k) stop(0, k) = plant->input_bounds()[0].lower;
  const double at_stop = ReplayWitness(spec, w.t_start, x, w.inputs.col(0), stop);
  EXPECT_GE(at_stop, spec.simulation.tracking_band);
  EXPECT_LE(w.witness_error, at_stop + 1e-3);
  EXPECT_GE(w.witness_error, spec.simulation.tracking_band);
  EXPECT_LT(w.witness_error, 0.11);
  // A plant whose trim is beyond the stops has no rest to start from (draw 50: trim 45.25 deg).
  const std::shared_ptr<const Model> heavy = SeedOneDraw(loop, 50);
  spec.plant = heavy.get();
  EXPECT_EQ(SearchTrackingWitness(spec, o).verdict, WitnessVerdict::kNotApplicable);
}

// Draw 179 (trim fin -39.29 deg, 5.7 deg left) from rest at t = 30 s: the zero-order-hold law
// started there tracks, so the search returns that history as a witness, within the stops.
TEST(transient_witness, FromRestFindsTheWitnessOfAFeasibleMiss) {
  const BuiltLoop loop = BuildLoop(LoadScenario(SourcePath("scenarios/rov-robust.yaml")));
  const std::shared_ptr<const Model> plant = SeedOneDraw(loop, 179);
  LoopSpec spec = loop.spec;
  spec.plant = plant.get();
  WitnessOptions o;
  o.from = WitnessFrom::kRest;
  const WitnessResult w = SearchTrackingWitness(spec, o);
  ASSERT_EQ(w.verdict, WitnessVerdict::kReachable) << w.witness_error;
  EXPECT_LT(w.witness_error, spec.simulation.tracking_band);
  EXPECT_NEAR(w.witness_error, w.search_error, 5e-3);
  const InputBound b = plant->input_bounds()[0];
  for (Eigen::Index k = 0; k < w.inputs.cols(); ++k) {
    EXPECT_GE(w.inputs(0, k), b.lower) << k;
    EXPECT_LE(w.inputs(0, k), b.upper) << k;
  }
}

// From t = 0 on the nominal plant over [0, 20 s] (one step, at 15 s; settled windows [10, 15)
// and [15, 20]): a history within the stops that keeps the scenario's branch and the branch
// without the step (which shares the history decided before 15 s) inside the band; its
// re-simulated rows meet the band in both windows, checked here from the rows.
TEST(transient_witness, FromStartCoversEverySettledWindow) {
  const BuiltLoop loop = BuildLoop(LoadScenario(SourcePath("scenarios/rov-robust-packet.yaml")));
  LoopSpec spec = loop.spec;
  spec.simulation.t_final = 25;
  WitnessOptions o;
  o.from = WitnessFrom::kStart;
  o.substeps = 64;  // RK4 at 3 ms: the law's history replays open loop inside the band
  const WitnessResult w = SearchTrackingWitness(spec, o);
  ASSERT_EQ(w.verdict, WitnessVerdict::kReachable) << w.witness_error;
  EXPECT_DOUBLE_EQ(w.t_start, 0.0);
  ASSERT_EQ(w.inputs.cols(), 126);  // knots at 0, 0.2, ..., 25 s
  EXPECT_DOUBLE_EQ(w.inputs(0, 0), spec.u0(0));
  const InputBound b = loop.plant->input_bounds()[0];
  for (Eigen::Index k = 0; k < w.inputs.cols(); ++k) {
    EXPECT_GE(w.inputs(0, k), b.lower) << k;
    EXPECT_LE(w.inputs(0, k), b.upper) << k;
  }
  ASSERT_FALSE(w.trajectory.empty());
  EXPECT_DOUBLE_EQ(w.trajectory.front()[0], 0.0);
  EXPECT_NEAR(w.trajectory.back()[0], 25.0, 1e-9);
  for (int i = 0; i < 4; ++i) EXPECT_DOUBLE_EQ(w.trajectory.front()[1 + i], spec.x0(i));
  double worst = 0;
  int rows = 0;
  for (const std::vector<double>& r : w.trajectory) {
    const double t = r[0];
    if (t < 10 - 1e-9 || (t >= 15 - 1e-9 && t < 20 - 1e-9)) continue;
    ++rows;
    worst = std::max(worst, std::abs(r[3] - spec.reference.OutputAt(2, t)));
  }
  EXPECT_EQ(rows, 2 * 250 + 1);
  EXPECT_LE(worst, w.witness_error + 1e-12);
  EXPECT_LT(worst, spec.simulation.tracking_band);
}

// Nothing is searched when no holdable run misses: the tracked and the unholdable runs stay
// not_checked, and the summary counts no check.
TEST(transient_witness, ChecksOnlyHoldableMisses) {
  const BuiltLoop loop = BuildLoop(LoadScenario(SourcePath("scenarios/rov-robust-packet.yaml")));
  std::vector<MonteCarloRun> runs(3);
  runs[0].can_hold = HoldVerdict::kCanHold;
  runs[0].result.tracked_at_end = true;
  runs[1].can_hold = HoldVerdict::kCannotHold;
  runs[2].can_hold = HoldVerdict::kNotApplicable;
  MonteCarloOptions o;
  o.witness_runs = 16;
  CheckHoldableMisses(loop, o, &runs);
  for (const MonteCarloRun& r : runs) EXPECT_EQ(r.witness.verdict, WitnessVerdict::kNotChecked);
  const MonteCarloSummary s = Summarize(runs);
  EXPECT_EQ(s.witness_checked, 0);
  EXPECT_EQ(s.witness_unchecked, 0);
  o.witness.target = 2;
  std::string error;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("witness.target"), std::string::npos) << error;
}

}  // namespace
}  // namespace etsdre
