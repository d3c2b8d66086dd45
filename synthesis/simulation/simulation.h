// etsdre/synthesis/simulation/simulation.h — one closed-loop run of the event-triggered (or
// periodic) SDRE H-infinity tracking controller on a continuous-time plant.
//
// The plant (the "truth" model, possibly with other parameters than the design model) is
// integrated with Dormand-Prince 5(4) between breakpoints: sample instants iT, reference
// jumps and output instants. At each sample the controller (SdreHinfController) decides and
// the actuator applies a command held constant to the next sample: the last transmitted one
// (controller.hold: zoh, the paper) or a model-based hold's plan (generator, packet;
// actuator_hold.h), which the trigger sees as the held command. With input augmentation
// the command is the actuator rate u~ and the actuator position u is a state: udot = u~, the
// plant sees sat(u). With controller.offset_free = disturbance_model a DisturbanceEstimator
// (synthesis/control/disturbance_estimator.h) runs at each sample before the controller and
// hands it d_hat; the plant still integrates its own w0 (and the spec's w). With
// controller.offset_free = integral the controller carries the integrators of the sampled
// tracked errors itself (sdre_controller.h): nothing of them is in the ODE state or the
// actuator. The metrics are
// integrated along the continuous trajectory:
//     J   = int_0^tf e^{-2 alpha t} (e^T Qa e + u~^T R u~) dt       (the cost of (4), design (25))
//     J_u = int_0^tf e^{-2 alpha t} (e^T Qa e + sat(u)^T R sat(u)) dt
//     MSE = (1/tf) int_0^tf sum_tracked (x_i - x_d,i)^2 dt
//
//   LoopSpec spec = ...;            // usually from a Scenario (synthesis/scenario/scenario.h)
//   RunResult r = RunClosedLoop(spec);
//   if (r.status != RunStatus::kOk) ...;   // ToString(r.status): "infeasible", "diverged", ...
#pragma once

#include <Eigen/Core>
#include <iosfwd>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "etsdre/models/model.h"
#include "etsdre/synthesis/control/reference.h"
#include "etsdre/synthesis/control/sdre_controller.h"
#include "etsdre/synthesis/simulation/integrator.h"

namespace etsdre {

struct SimulationOptions {
  /// Sampling time T of Remark 4 [s].
  double sampling_time = 0.2;
  /// Horizon t_f [s]; samples at iT for iT < t_f.
  double t_final = 45.0;
  /// Spacing of trajectory output rows [s] (0: one row per sample). Rows also at t_f.
  double output_dt = 0.02;
  /// Integrator tolerances. rtol = 1e-9 gives a trajectory within 6e-9 relative of a 1e-13
  /// reference on the paper scenario (tests/closed_loop_test.cc IntegrationAccuracy).
  DormandPrinceOptions integrator{.rtol = 1e-9, .atol = 1e-11};
  /// |x_i - x_d,i| below this over the last `tracking_window` seconds counts as tracked.
  double tracking_band = 0.1;
  double tracking_window = 5.0;
  /// A state beyond this magnitude ends the run as "diverged".
  double divergence_bound = 1e6;
  /// Keep per-output-row trajectory (false for tuning/Monte Carlo inner loops).
  bool record_trajectory = true;
  bool IsValid(std::string* error) const;
};

/// Everything one closed-loop run needs. Models are borrowed and must outlive the run.
struct LoopSpec {
  const Model* plant = nullptr;   ///< truth model integrated by the simulator
  const Model* design = nullptr;  ///< model the SDRE sees (same structure as plant)
  ReferenceExosystem reference;
  std::vector<double> sdc_weights;  ///< one per design-model factorization, on the simplex
  bool augment_input = true;        ///< input saturation by augmentation (21)-(24)
  double alpha = 1e-4;              ///< discount factor of (3)
  Eigen::MatrixXd Qa;               ///< weight on the design-state error (na x na)
  Eigen::MatrixXd R;                ///< weight on the design input (m x m)
  ControllerOptions controller;
  SimulationOptions simulation;
  Eigen::VectorXd x0;           ///< plant initial state (n)
  Eigen::VectorXd u0;           ///< initial actuator position (m; used when augmented)
  Eigen::VectorXd disturbance;  ///< constant external disturbance w (q) or empty
};

/// A sample where (8) had no admissible solution at the nominal gamma, and what the controller's
/// on_infeasible policy did there.
struct InfeasibleSample {
  double t = 0;
  RiccatiStatus status = RiccatiStatus::kOk;    ///< Riccati status at the nominal gamma
  SampleAction action = SampleAction::kFailed;  ///< held | raised_gamma | failed
  double gamma = 0;                             ///< gamma used at that sample
};

/// How a closed-loop run ended. The words of ToString are those of summary.json and the CSVs.
enum class RunStatus {
  kOk,                 ///< "ok": the horizon t_f was reached.
  kInfeasible,         ///< "infeasible": a sample had no admissible solution of (8) (policy).
  kIntegrationFailed,  ///< "integration_failed": step size underflow or a non-finite state.
  kDiverged,           ///< "diverged": a state beyond divergence_bound (or J beyond its square).
  kInvalid,            ///< "invalid": the run was not made (callers' use: an invalid design).
};
const char* ToString(RunStatus s);
/// Writes ToString(s).
std::ostream& operator<<(std::ostream& os, RunStatus s);

struct RunResult {
  RunStatus status = RunStatus::kOk;
  std::string message;
  int samples = 0;
  int transmissions = 0;
  /// Numbers per message (the hold's payload, actuator_hold.h: zoh m, generator
  /// n + nd + m (na + nd), packet m packet_length). Every transmission is one message.
  int message_size = 0;
  /// Messages whose commands came from the stops plan (controller.packet_plan: stops with a stop
  /// active in it; stops_plan.h); 0 otherwise.
  int stops_plans = 0;
  /// Messages sent (one per transmission).
  int messages() const { return transmissions; }
  /// Numbers the messages carried in total.
  long payload() const { return static_cast<long>(transmissions) * message_size; }
  double reduction_percent = 0;
  double cost = 0;    ///< J
  double cost_u = 0;  ///< J_u
  double mse = 0;
  double t_end = 0;                   ///< time reached
  std::vector<double> max_abs_input;  ///< max |applied input| per input channel
  double gamma_nominal = 0;
  double gamma_max_used = 0;
  /// max over samples of gamma*(X(iT)): the smallest gamma feasible along the whole run
  /// (NaN unless controller.compute_gamma_star).
  double gamma_star_max = std::numeric_limits<double>::quiet_NaN();
  std::vector<InfeasibleSample> infeasible;
  bool tracked_at_end = false;
  double max_tracking_error_window = 0;  ///< max |x - x_d| over the last tracking_window s

  // Per-sample records.
  std::vector<double> sample_time, eta, gamma_star;
  std::vector<char> transmitted;
  Eigen::MatrixXd candidates;  ///< m x samples, candidate commands
  /// m x samples, the command the actuator applied from each sample (the transmitted one, or
  /// the hold's plan).
  Eigen::MatrixXd commands;
  /// message_size x messages, the messages in the order sent (record_trajectory only; at the
  /// samples where `transmitted` is 1).
  Eigen::MatrixXd message_log;
  /// q x samples, the estimate d_hat the controller used at each sample (controller.offset_free
  /// != none; 0 x 0 otherwise).
  Eigen::MatrixXd disturbance_estimates;
  /// The input effectiveness theta_hat the controller used at each sample
  /// (controller.input_gain_estimate: scalar; empty otherwise).
  std::vector<double> input_gain_estimates;
  /// What the trigger rule computed at each sample (D_i, nu_i, V_e, the predictions;
  /// event_trigger.h), when controller.trigger_rule is not static (empty otherwise).
  std::vector<TriggerRecord> trigger_records;
  /// ni x samples, the integrator states q the controller used at each sample
  /// (controller.offset_free = integral; 0 x 0 otherwise), and how many (integrator, sample)
  /// pairs anti-windup froze.
  Eigen::MatrixXd integrator_states;
  std::vector<std::string> integrator_names;  ///< the tracked state of each integrator
  int integrator_frozen_samples = 0;

  // Trajectory rows (record_trajectory): columns named in `columns`.
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;

  // Work statistics.
  long rhs_evaluations = 0;
  long integrator_steps = 0;
  double seconds = 0;
};

/// spec.controller with what the loop fills in from the rest of the spec (the clamp interval of
/// rate_limit: stops is the sampling time).
ControllerOptions ControllerOptionsOf(const LoopSpec& spec);

/// Runs the loop. Never throws for numerical outcomes (they are a status); throws
/// std::invalid_argument for inconsistent specs (sizes, options).
RunResult RunClosedLoop(const LoopSpec& spec);

/// gamma*(X0): the smallest gamma with an admissible solution of (8) at the initial sample.
/// NaN when none is found in the search range.
double InitialGammaStar(const LoopSpec& spec);

}  // namespace etsdre
