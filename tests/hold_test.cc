// The actuator holds (controller.hold, synthesis/simulation/actuator_hold.h) along real runs of
// the ROV scenarios: the packet of length 1 is the zero-order hold; an actuator that reads only
// the logged messages and its own position reproduces every applied command (the controller's
// replica is the actuator); the packet plays its commands in order and then holds the last;
// with plant = design model the generator's plan is the frozen-gain law at the measured state
// (its model copy tracks the plant), so the plan equals what a message would carry.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/synthesis/simulation/actuator_hold.h"
#include "etsdre/synthesis/simulation/simulation.h"
#include "test_utilities.h"

namespace etsdre {
namespace {

using etsdre::testing::SourcePath;

struct HeldRun {
  BuiltLoop loop;
  RunResult result;
};

HeldRun RunOffsetFree(const std::vector<std::string>& sets) {
  const Scenario s = LoadScenario(SourcePath("scenarios/rov-offset-free.yaml"), sets);
  HeldRun r{BuildLoop(s), {}};
  r.result = RunClosedLoop(r.loop.spec);
  return r;
}

/// The trajectory row at t (sample instants are rows at output_dt = 0.02 s).
const std::vector<double>& RowAt(const RunResult& r, double t) {
  for (const auto& row : r.rows)
    if (std::abs(row[0] - t) < 1e-9) return row;
  ADD_FAILURE() << "no row at t = " << t;
  return r.rows.front();
}

TEST(hold, PacketOfLengthOneIsTheZeroOrderHold) {
  const HeldRun zoh = RunOffsetFree({});
  const HeldRun one = RunOffsetFree({"controller.hold=packet", "controller.packet_length=1"});
  ASSERT_EQ(zoh.result.status, RunStatus::kOk) << zoh.result.message;
  ASSERT_EQ(one.result.status, RunStatus::kOk) << one.result.message;
  EXPECT_EQ(zoh.result.transmissions, one.result.transmissions);
  EXPECT_EQ(zoh.result.cost, one.result.cost);  // bit for bit
  EXPECT_EQ(zoh.result.commands, one.result.commands);
  EXPECT_EQ(zoh.result.message_size, 1);  // one number (the fin rate) per message
  EXPECT_EQ(zoh.result.message_log.cols(), zoh.result.transmissions);  // one message each
  // zoh: the command is the last candidate transmitted.
  for (int i = 0, last = 0; i < zoh.result.samples; ++i) {
    if (zoh.result.transmitted[i]) last = i;
    EXPECT_EQ(zoh.result.commands(0, i), zoh.result.candidates(0, last)) << i;
  }
}

// An actuator that has only the messages and its own position u (the trajectory rows at the
// samples) applies, at every sample, exactly the command the controller's replica planned.
void ExpectActuatorReproducesThePlan(const HeldRun& run) {
  const RunResult& r = run.result;
  ASSERT_EQ(r.status, RunStatus::kOk) << r.message;
  ASSERT_EQ(r.message_log.cols(), r.messages());
  EXPECT_EQ(r.payload(), r.message_log.size());  // the numbers the messages carried
  const LoopSpec& spec = run.loop.spec;
  TrackingForm form(*spec.design, spec.reference, spec.sdc_weights, spec.augment_input, spec.alpha,
                    spec.controller.offset_free != OffsetFree::kNone);
  ActuatorHold actuator(spec, form);
  const int iu = spec.design->num_states() + 1;  // actuator_fin column after t and the states
  int k = 0;
  double worst = 0;
  for (int i = 0; i < r.samples; ++i) {
    const double t = r.sample_time[i];
    Eigen::VectorXd u(1);
    u(0) = RowAt(r, t)[iu];
    if (i > 0) actuator.Advance(u);
    if (r.transmitted[i]) actuator.Receive(r.message_log.col(k++), u);
    worst = std::max(worst, std::abs(actuator.command()(0) - r.commands(0, i)));
  }
  EXPECT_EQ(worst, 0.0);
}

TEST(hold, ActuatorFromMessagesAloneAppliesTheReplicasPlan) {
  ExpectActuatorReproducesThePlan(RunOffsetFree({"controller.hold=generator"}));
  ExpectActuatorReproducesThePlan(
      RunOffsetFree({"controller.hold=generator", "controller.hold_model=frozen_linear"}));
  ExpectActuatorReproducesThePlan(
      RunOffsetFree({"controller.hold=packet", "controller.packet_length=6",
                     "controller.packet_law=frozen_gain"}));
  ExpectActuatorReproducesThePlan(RunOffsetFree(
      {"controller.hold=packet", "controller.packet_length=6", "controller.packet_law=resolved"}));
}

TEST(hold, PacketPlaysItsCommandsThenHoldsTheLast) {
  const int N = 6;
  const HeldRun run = RunOffsetFree({"controller.hold=packet", "controller.packet_length=6"});
  const RunResult& r = run.result;
  ASSERT_EQ(r.status, RunStatus::kOk) << r.message;
  ASSERT_EQ(r.message_size, N);
  int k = -1, since = 0;
  for (int i = 0; i < r.samples; ++i) {
    if (r.transmitted[i]) {
      ++k;
      since = 0;
      EXPECT_EQ(r.message_log(0, k), r.candidates(0, i)) << i;  // first command: the candidate
    } else {
      ++since;
    }
    EXPECT_EQ(r.commands(0, i), r.message_log(std::min(since, N - 1), k)) << i;
  }
  EXPECT_LT(r.messages(), r.samples);
}

// Plant = design model (the nominal scenario, d_hat = w0 throughout): the generator's model copy
// follows the plant, so between messages and away from reference jumps the plan at sample i is
// the frozen gain of the last message applied to the measured state,
//     c_i = -K1 (xi_i - H_d z) - K2 z   (xi_i = [x(iT); u(iT)], z and K from the message),
// to the integration tolerance.
TEST(hold, GeneratorPlanIsTheFrozenLawAtTheMeasuredState) {
  for (const char* model : {"nonlinear", "frozen_linear"}) {
    const HeldRun run =
        RunOffsetFree({"controller.hold=generator", std::string("controller.hold_model=") + model});
    const RunResult& r = run.result;
    ASSERT_EQ(r.status, RunStatus::kOk) << r.message;
    const int n = 4, na = 5, nd = 3;  // z = [z_d; d_hat (2)]
    ASSERT_EQ(r.message_size, n + nd + na + nd);
    const std::vector<ReferenceJump> jumps = run.loop.spec.reference.Jumps();
    int k = -1;
    double worst = 0, scale = 0;
    int compared = 0;
    for (int i = 0; i < r.samples; ++i) {
      const double t = r.sample_time[i];
      if (r.transmitted[i]) ++k;
      bool jumped = false;  // a reference jump since the last message: the plan is stale
      for (const ReferenceJump& j : jumps) {
        int last = i;
        while (last > 0 && !r.transmitted[last]) --last;
        jumped = jumped || (j.t > r.sample_time[last] + 1e-9 && j.t <= t + 1e-9);
      }
      if (r.transmitted[i] || jumped) continue;
      const std::vector<double>& row = RowAt(r, t);
      const Eigen::VectorXd msg = r.message_log.col(k);
      Eigen::VectorXd xi(na);
      for (int s = 0; s < na; ++s) xi(s) = row[1 + s];
      const Eigen::VectorXd z = msg.segment(n, nd);
      Eigen::VectorXd e = xi;
      e(2) -= z(0);  // H_d: z_d drives the depth
      const Eigen::Map<const Eigen::MatrixXd> K1(msg.data() + n + nd, 1, na);
      const Eigen::Map<const Eigen::MatrixXd> K2(msg.data() + n + nd + na, 1, nd);
      const double law = -(K1 * e)(0) - (K2 * z)(0);
      worst = std::max(worst, std::abs(law - r.commands(0, i)));
      scale = std::max(scale, std::abs(law));
      ++compared;
    }
    ASSERT_GT(compared, 100) << model;
    // nonlinear: the copy is the plant up to the integrators' tolerances; frozen_linear: the SDC
    // matrices frozen at the message, exact only to first order in the motion since then.
    if (std::string(model) == "nonlinear") {
      EXPECT_LT(worst, 1e-6 * scale) << model;
    }
    std::printf(
        "generator (%s): max |plan - frozen law at the measured state| = %.3g (max |c| "
        "%.3g) over %d samples; %d messages\n",
        model, worst, scale, compared, r.messages());
  }
}

RunResult RunFile(const std::string& file, const std::vector<std::string>& sets = {}) {
  const Scenario s = LoadScenario(SourcePath(file), sets);
  const BuiltLoop b = BuildLoop(s);
  return RunClosedLoop(b.spec);
}

/// Over the settled windows [10, 15), [25, 30), [40, 45) s: the mean |z - beta| of the trajectory
/// rows and the transmissions at the window samples (as scripts/settled_windows.py).
std::pair<double, int> SettledWindows(const RunResult& r) {
  double err = 0;
  int rows = 0, tx = 0;
  for (const double a : {10.0, 25.0, 40.0}) {
    for (const auto& row : r.rows)
      if (row[0] >= a - 1e-9 && row[0] < a + 5 - 1e-9) {
        err += std::abs(row[3] - row[6]);  // z and ref_z
        ++rows;
      }
    for (size_t i = 0; i < r.sample_time.size(); ++i)
      if (r.sample_time[i] >= a - 1e-9 && r.sample_time[i] < a + 5 - 1e-9) tx += r.transmitted[i];
  }
  return {err / rows, tx};
}

// The shipped model-based designs against the targets of issue 12: at most 45 of 225 messages at
// J <= 1.05 x the paper-form periodic SDRE's J; on Fig. 7 at least the paper's 67.86 % fewer at
// J <= 1.05 x its periodic J; the settled windows below 1 mm with at most 10 % transmitting.
TEST(hold, ShippedDesignsMeetTheirTargets) {
  const RunResult paper = RunFile("scenarios/rov-paper.yaml", {"controller.trigger=periodic"});
  ASSERT_EQ(paper.status, RunStatus::kOk) << paper.message;
  for (const char* file : {"scenarios/rov-generator.yaml", "scenarios/rov-packet.yaml"}) {
    const RunResult r = RunFile(file);
    ASSERT_EQ(r.status, RunStatus::kOk) << file << ": " << r.message;
    EXPECT_LE(r.messages(), 45) << file;
    EXPECT_LE(r.cost, 1.05 * paper.cost) << file;
    EXPECT_EQ(r.payload(), r.message_log.size()) << file;
    std::printf("%s: %d of %d messages, J = %.4g (periodic paper-form %.4g), payload %ld\n", file,
                r.messages(), r.samples, r.cost, paper.cost, r.payload());
  }
  const RunResult fig7p = RunFile("scenarios/rov-fig7.yaml", {"controller.trigger=periodic"});
  const RunResult fig7 = RunFile("scenarios/rov-fig7-packet.yaml");
  ASSERT_EQ(fig7.status, RunStatus::kOk) << fig7.message;
  EXPECT_GE(fig7.reduction_percent, 67.86);
  EXPECT_LE(fig7.cost, 1.05 * fig7p.cost);
  std::printf("rov-fig7-packet: %.2f %% fewer, J = %.4g (periodic %.4g)\n", fig7.reduction_percent,
              fig7.cost, fig7p.cost);
  const RunResult settled = RunFile("scenarios/rov-generator-settled.yaml");
  ASSERT_EQ(settled.status, RunStatus::kOk) << settled.message;
  const auto [mean_error, tx] = SettledWindows(settled);
  EXPECT_LT(mean_error, 1e-3);
  EXPECT_LE(tx, 7);  // 10 % of the 75 window samples
  std::printf("rov-generator-settled: mean |z - beta| %.3g mm, %d of 75 window samples transmit\n",
              1e3 * mean_error, tx);
}

// A reference jump is unknown to the actuator: its plan is stale and the trigger sees it. Every
// jump of the paper scenario (t = 15, 30 s) is followed by a message at that sample.
TEST(hold, ReferenceJumpsAreSeenByTheTrigger) {
  for (const char* hold : {"generator", "packet"}) {
    const HeldRun run = RunOffsetFree({std::string("controller.hold=") + hold});
    ASSERT_EQ(run.result.status, RunStatus::kOk) << run.result.message;
    for (const ReferenceJump& j : run.loop.spec.reference.Jumps()) {
      const int i = static_cast<int>(std::lround(j.t / 0.2));
      EXPECT_TRUE(run.result.transmitted[i]) << hold << " at t = " << j.t;
    }
  }
}

}  // namespace
}  // namespace etsdre
