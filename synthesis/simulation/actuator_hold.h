// etsdre/synthesis/simulation/actuator_hold.h — what the actuator applies between transmissions
// (scenario key controller.hold), and the messages that carry it.
//
// The controller samples at t_i = iT and transmits only when its trigger fires. Between
// transmissions the actuator applies, over each [iT, (i+1)T), a command c_i held constant (so the
// plant's input stays piecewise constant):
//   zoh        c_i = the last transmitted command (the paper). Message: the candidate (m numbers).
//   generator  (Lunze and Lehmann, Automatica 46(1), 2010, sampled.) A message at sample k carries
//              the measured plant state x_k (n), the exosystem state z_k = [z_d; d_hat] (nd) and
//              the gain K = [K1, K2] of that sample (m (na + nd)); with input augmentation the
//              actuator's own position u is the rest of the design state xi = [x; u], not sent.
//              The actuator runs its copy of the design model: xi_hat_k = xi_k, and per sample
//                  xi_hat_{i+1} = Phi_T(xi_hat_i, c_i)  (then u replaced by the measured u),
//                  z_{i+1} = e^{F_d T} z_i,   c_i = -K1 (xi_hat_i - H_d z_i) - K2 z_i,
//              so c_k is the candidate of sample k. Phi_T is the design model over T under c_i
//              (hold_model nonlinear: Dormand-Prince on f(x) + b1 sat(u) + b2 (d_hat - w0)) or the
//              tracking form frozen at the message (frozen_linear: xi' = A_p xi + B1a c + B2a D,
//              discretized once per message by the Van Loan exponential).
//              Message: n (+ m when not augmented) + nd + m (na + nd) numbers.
//   packet     (Packetized predictive control, Quevedo and Nesic.) A message at sample k carries
//              the commands c_k, ..., c_{k+N-1} (N = packet_length) of the design model simulated
//              forward from x_k, u_k, z_k under the law (packet_law frozen_gain: K of sample k,
//              propagated with hold_model; resolved: the SDRE solved again at each predicted
//              state, the design model integrated by Dormand-Prince); the actuator plays them in
//              order and then holds the last one. Message: N m numbers. N = 1 is the zoh.
// The controller runs the same ActuatorHold on the messages it sends (its replica), so it knows
// c_i at every sample: the trigger compares the candidate with this plan (the `held` of
// SdreHinfController::Sample). The replica is the actuator: it reads only the message and the
// actuator's own position u. A reference jump is unknown to the actuator (z evolves by F_d): its
// plan is then wrong and the trigger sees it.
//
//   ActuatorHold hold(spec, form);           // spec.controller.hold etc.
//   at sample i > 0:  hold.Advance(u_i);     // c_i from the model copy (or the packet)
//   ctrl.Sample(..., /*held=*/hold.command(), ...);
//   if transmit:      hold.Compose(ctrl, x_i, u_i, message); hold.Receive(message, u_i);
// Advance and Receive allocate nothing except frozen_linear's exponential (once per message);
// Compose allocates nothing.
#pragma once

#include <Eigen/Core>
#include <memory>

#include "etsdre/synthesis/control/sdre_controller.h"
#include "etsdre/synthesis/control/small_products.h"
#include "etsdre/synthesis/control/stops_plan.h"
#include "etsdre/synthesis/control/tracking_form.h"
#include "etsdre/synthesis/simulation/dop853.h"
#include "etsdre/synthesis/simulation/integrator.h"

namespace etsdre {

struct LoopSpec;

/// The design model run under a gain frozen at a message: the state (xi, z), one sample's
/// propagation and the law's command. Used by the generator (actuator side) and by a
/// frozen-gain packet's prediction (controller side).
class DesignReplica {
 public:
  /// `spec` (design model, reference, options) must outlive the replica.
  explicit DesignReplica(const LoopSpec& spec);
  /// Sets xi = [x; u] (u when augmented), z = [z_d; d_hat], the gain, and computes the command.
  /// With frozen_linear the tracking form is evaluated and discretized here.
  void Load(const VecRef& x, const VecRef& u, const VecRef& z, const Eigen::MatrixXd& K1,
            const Eigen::MatrixXd& K2);
  /// Sets xi and z only (no gain; for Propagate).
  void SetState(const VecRef& x, const VecRef& u, const VecRef& z);
  /// Advances xi over T under the constant command c (nonlinear: at the estimator's tolerances,
  /// the 8th-order Dormand-Prince pair of dop853.h with offset_free: disturbance_model, as the
  /// estimator, else and with the estimator's reference_computation the 5th-order pair;
  /// frozen_linear: Phi xi + Gamma [c; D]) and z by e^{F_d T}. False if the integration failed.
  bool Propagate(const VecRef& c, HoldModel model);
  /// After Propagate with the loaded gain: u replaced by `u_measured` (augmented; may be empty),
  /// then c = -K1 (xi - H_d z) - K2 z.
  void UpdateCommand(const VecRef& u_measured);
  const Eigen::VectorXd& command() const { return c_; }
  const Eigen::VectorXd& xi() const { return xi_; }
  const Eigen::VectorXd& z() const { return z_; }
  bool ok() const { return ok_; }

 private:
  void Rhs(const Eigen::VectorXd& y, Eigen::VectorXd& dy);
  const Model& model_;
  const bool aug_, with_d_;
  const int n_, m_, q_, na_, nd_;
  const double T_;
  const bool discretize_;  // hold_model frozen_linear: Phi, Gamma at each Load
  TrackingForm form_;
  PlantRhs plant_;
  std::vector<InputBound> bounds_;
  const bool reference_;  // the 5th-order pair dp_, else dp8_ (Propagate)
  DormandPrince dp_;
  DormandPrince853 dp8_;
  Eigen::MatrixXd Hd_, Ez_, K1_, K2_, Phi_, Gamma_;
  Eigen::VectorXd xi_, z_, c_, e_, w0_, dd_, applied_, v_, tmp_, zt_;
  bool ok_ = true;
};

class ActuatorHold {
 public:
  /// `spec` must outlive the hold; `form` is the controller's (sizes and H_d). Throws
  /// std::invalid_argument for bad options.
  ActuatorHold(const LoopSpec& spec, const TrackingForm& form);
  ~ActuatorHold();

  /// Numbers in one message (docs/simulation.md lists them per hold).
  int message_size() const { return message_size_; }

  /// Controller side: the message at a transmitting sample, from the controller's last Sample
  /// (candidate, gain, d_hat) and the measured x, u, z_d. `message` has message_size() entries.
  void Compose(const SdreHinfController& ctrl, const VecRef& x, const VecRef& u, const VecRef& zd,
               Eigen::VectorXd& message);
  /// Actuator (and replica) side: a message received at this sample, with the actuator's own u.
  void Receive(const Eigen::VectorXd& message, const VecRef& u);
  /// Actuator (and replica) side: the next sample without a message; `u` the actuator's own
  /// position there (augmented; else ignored).
  void Advance(const VecRef& u);
  /// The command applied from this sample to the next.
  const Eigen::VectorXd& command() const { return command_; }
  /// False once a model copy's integration failed (the command is then held).
  bool ok() const { return ok_; }
  /// Messages whose commands came from the stops plan (packet_plan: stops, a stop active).
  int stops_plans() const { return stops_plans_; }

 private:
  const LoopSpec& spec_;
  const ControllerOptions& options_;
  const int n_, m_, na_, nd_;
  int message_size_ = 0;
  Eigen::VectorXd command_;
  // generator
  std::unique_ptr<DesignReplica> generator_;
  // packet
  std::unique_ptr<DesignReplica> predictor_;
  std::unique_ptr<TrackingForm> planner_form_;
  std::unique_ptr<SdreHinfController> planner_;
  Eigen::MatrixXd packet_;  // m x N received
  int packet_index_ = 0;
  Eigen::VectorXd x_buf_, u_buf_, z_buf_, zd_buf_;
  Eigen::MatrixXd K1_buf_, K2_buf_;
  // packet_plan: stops
  std::unique_ptr<StopsPlanner> stops_planner_;
  int stops_plans_ = 0;
  bool ok_ = true;
};

}  // namespace etsdre
