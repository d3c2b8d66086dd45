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
