// etsdre/synthesis/control/sdre_controller.h — the sampled SDRE H-infinity tracking law with the
// event trigger (paper (7)-(12), Theorem 1, Remark 4).
//
// At every sample t = iT the controller
//   1. evaluates the tracking form (5)-(6) at the measured state (TrackingForm),
//   2. solves the game Riccati equation (8) for P11, P12 (TrackingRiccatiSolver, warm-started
//      from the previous sample, structured: the reference block is never factorized),
//   3. forms the candidate u~_c = -R^-1 B1^T P [e; z_d]   (7)
//   4. evaluates eta of (11) against the command the actuator applies if nothing is sent, and
//      transmits the candidate when the trigger rule says so (options.trigger_rule; static:
//      eta >= 0, event_trigger.h), on the first sample, or always in periodic mode.
// When (8) has no admissible solution at a sample the policy decides: kFail stops the run,
// kHold keeps the last admissible P (and gain), kRaiseGamma solves again at
// (1 + margin) gamma*(X) for that sample. Every such sample is reported by the caller.
// Sample() allocates nothing unless gamma* is computed.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

#include "etsdre/synthesis/control/disturbance_estimator.h"
#include "etsdre/synthesis/control/event_trigger.h"
#include "etsdre/synthesis/control/tracking_form.h"
#include "etsdre/synthesis/riccati/game_riccati.h"
#include "etsdre/synthesis/riccati/gamma_star.h"
#include "etsdre/synthesis/riccati/tracking_riccati.h"

namespace etsdre {

enum class TriggerMode { kEvent, kPeriodic };
enum class InfeasiblePolicy { kFail, kHold, kRaiseGamma };
/// Constant-disturbance rejection (tracking_form.h, disturbance_estimator.h).
enum class OffsetFree {
  kNone,              ///< "none": the paper's law (a constant disturbance leaves an offset)
  kDisturbanceModel,  ///< "disturbance_model": d_hat states in the exosystem, estimated
  kIntegral,          ///< "integral": integrators of the tracked errors in the design state
};
/// What the integrators of offset_free: integral do while the actuator saturates.
///
/// kConditional (conditional integration): at sample i the controller integrates tracked error
/// k over [t_i, t_{i+1}) unless, for some input channel j whose actuator is at or beyond a
/// bound (the position u_j when augmented, else the held command), the increment would push
/// the command further into that bound:
///     freeze_k  iff  exists j:  (s_j >= u_max,j  and  -K_I(j,k) e_k > 0)
///                           or  (s_j <= u_min,j  and  -K_I(j,k) e_k < 0),
///     q_{k,i+1} = q_{k,i} + (t_{i+1} - t_i) e_{k,i}   unless freeze_k,
/// with K_I = R^-1 B1a^T P11 restricted to the integrator columns (the gain of the integrators
/// in the candidate -K [e_I; z_d]) and e_k = (C_t e)_k at t_i. An increment that pulls the command
/// back out of saturation is always integrated.
enum class AntiWindup {
  kNone,         ///< "none": integrate at every sample
  kConditional,  ///< "conditional": the rule above
};
/// What the law and the actuator do with a fin-rate command at the actuator's stops (input
/// augmentation only: the command is the rate u~ of the actuator position u, the plant sees
/// sat(u)).
///
/// kStops: a rate command c applied from sample t_i, where the actuator is at u_i, is clamped to
///     clip_i(c)_j = clamp(c_j, (lower_j - u_ij) / T, (upper_j - u_ij) / T),
/// the rates that keep u inside [lower, upper] over the whole sampling interval [t_i, t_i + T]
/// (u(t) = u_i + (t - t_i) c is affine in t, so its end points decide). The controller clamps its
/// candidate (7) before the trigger compares it with the held command, and the actuator clamps
/// the command it applies at every sample (a held zero-order command, a packet's or a
/// generator's). Guarantee: if lower <= u_0 <= upper, then lower <= u(t) <= upper for all t, so
/// sat(u) = u and the position never winds up beyond a stop (with u_0 outside, u is back inside
/// after the first sample). Without it the position integrates every rate, and a command that
/// pushes into a stop winds u up far beyond it while the plant sees the stop (the design then
/// sees S(u) = sat(u)/u << 1, a fin that looks ineffective).
enum class RateLimit {
  kNone,   ///< "none": u integrates every commanded rate (the paper's (21)-(24))
  kStops,  ///< "stops": the clamp above
};
/// clip_i of RateLimit::kStops: c clamped in place to the rates that keep u_i + s c inside the
/// bounds for s in [0, T] (T > 0).
void ClipRateToStops(const VecRef& u, const std::vector<InputBound>& bounds, double T,
                     Eigen::VectorXd& c);

/// What the controller did at a sample: solved at the nominal gamma, or, when (8) had no
/// admissible solution there, what the InfeasiblePolicy made of it.
enum class SampleAction {
  kSolved,       ///< "solved"
  kHeld,         ///< "held": the last admissible P and gain are kept (kHold)
  kRaisedGamma,  ///< "raised_gamma": solved at (1 + gamma_margin) gamma*(X) (kRaiseGamma)
  kFailed,       ///< "failed": no admissible P (kFail, or kHold/kRaiseGamma without a way out)
};
/// What the actuator applies between transmissions (synthesis/simulation/actuator_hold.h).
enum class HoldKind {
  kZoh,        ///< "zoh": the last transmitted command (the paper)
  kGenerator,  ///< "generator": the design model with the last transmitted state and gain
  kPacket,     ///< "packet": the next packet_length planned commands, then the last of them
};
/// The model an actuator-side generator (and a frozen-gain packet's prediction) runs.
enum class HoldModel {
  kNonlinear,     ///< "nonlinear": the design model integrated over T (Dormand-Prince)
  kFrozenLinear,  ///< "frozen_linear": the tracking-form matrices at the message, e^{A T}
};
/// The law along a packet's prediction.
enum class PacketLaw {
  kFrozenGain,  ///< "frozen_gain": K of the transmitting sample
  kResolved,    ///< "resolved": the SDRE solved again at each predicted state
};
/// How a message's commands are planned (hold: packet and zoh; stops_plan.h).
enum class PacketPlan {
  kSdre,   ///< "sdre": the candidate (zoh) or the packet_law prediction (packet)
  kStops,  ///< "stops": the horizon plan (P) of stops_plan.h when a stop is active in it
};
const char* ToString(TriggerMode m);
const char* ToString(HoldKind h);
/// Parses a ToString(HoldKind) word; false when unknown.
bool ParseHoldKind(const std::string& word, HoldKind* h);
const char* ToString(HoldModel h);
const char* ToString(PacketLaw p);
const char* ToString(PacketPlan p);
const char* ToString(InfeasiblePolicy p);
const char* ToString(SampleAction a);
const char* ToString(OffsetFree o);
const char* ToString(AntiWindup a);
const char* ToString(RateLimit r);

struct ControllerOptions {
  /// Triggering factor sigma in (0, 1] of (12).
  double sigma = 0.35;
  TriggerMode trigger = TriggerMode::kEvent;
  /// Which inequality decides at a sample in event mode, and its parameters (event_trigger.h).
  TriggerRuleOptions trigger_rule;
  /// Attenuation level gamma of (3)-(4) and (8); +inf gives the LQR-SDRE.
  double gamma = 1.0;
  /// What to do at a sample where (8) has no admissible solution.
  InfeasiblePolicy on_infeasible = InfeasiblePolicy::kFail;
  /// kRaiseGamma uses (1 + gamma_margin) gamma* at such a sample (gamma* found to a relative
  /// tolerance of gamma_margin / 10 there: the margin dwarfs a finer one).
  double gamma_margin = 0.1;
  /// Compute gamma*(X) at every sample (for reporting the smallest gamma feasible along the
  /// run). Costs a bisection per sample.
  bool compute_gamma_star = false;
  /// kDisturbanceModel needs a TrackingForm with disturbance_states and the estimate passed to
  /// SetDisturbanceEstimate before each Sample (RunClosedLoop does both).
  OffsetFree offset_free = OffsetFree::kNone;
  /// The estimator RunClosedLoop runs with kDisturbanceModel.
  DisturbanceEstimatorOptions disturbance_estimator;
  /// What the actuator does between transmissions (RunClosedLoop; actuator_hold.h).
  HoldKind hold = HoldKind::kZoh;
  /// Commands per packet (hold = kPacket), >= 1; packet_length 1 is the zero-order hold.
  int packet_length = 10;
  /// The generator's model (hold = kGenerator) and the frozen-gain packet's prediction model.
  HoldModel hold_model = HoldModel::kNonlinear;
  /// The law along a packet's prediction (hold = kPacket).
  PacketLaw packet_law = PacketLaw::kResolved;
  /// How a message is planned (hold zoh or packet; kStops needs input augmentation), and the
  /// horizon H of the plan (P) in samples (>= packet_length with a packet).
  PacketPlan packet_plan = PacketPlan::kSdre;
  int plan_horizon = 50;
  /// kIntegral needs a TrackingForm with integral_states. Q_I = integral_weight I weighs the
  /// integrators (scenario key controller.integral_weight); anti_windup as above.
  double integral_weight = 1.0;
  AntiWindup anti_windup = AntiWindup::kConditional;
  /// The rate command at the actuator's stops (needs input augmentation), and the sampling time
  /// T its clamp uses (> 0 with kStops; RunClosedLoop and the packet planner set it from the
  /// simulation's sampling time).
  RateLimit rate_limit = RateLimit::kNone;
  double rate_limit_interval = 0;
  GameRiccatiOptions riccati;
  GammaStarOptions gamma_star;
  bool IsValid(std::string* error) const;
};

/// What the controller decided at one sample.
struct SampleDecision {
  bool admissible = true;   ///< an admissible P was available (solved, held or raised)
  bool infeasible = false;  ///< (8) had no admissible solution at the nominal gamma
  bool transmit = false;
  double eta = 0;      ///< (11), discounted; 0 on the first sample
  TriggerRecord rule;  ///< what the trigger rule computed (its guarantee's quantities)
  double gamma = 0;    ///< gamma used at this sample
  double gamma_star = std::numeric_limits<double>::quiet_NaN();
  RiccatiStatus status = RiccatiStatus::kOk;  ///< of the nominal-gamma solve
  SampleAction action = SampleAction::kSolved;
};

class SdreHinfController {
 public:
  /// Qa weighs the error e of the design state, R (m x m) the design input: Qa is na x na, or,
  /// for a form with integral states, np x np and the controller uses blkdiag(Qa, Q_I).
  /// `form` must outlive the controller. Throws std::invalid_argument on bad sizes/options.
  SdreHinfController(TrackingForm& form, const Eigen::MatrixXd& Qa, const Eigen::MatrixXd& R,
                     const ControllerOptions& options);

  /// One sample at time t: plant state x, actuator state u (used when augmented), reference
  /// state zd, the command the actuator currently holds, and whether this is the first sample.
  SampleDecision Sample(double t, const VecRef& x, const VecRef& u, const VecRef& zd,
                        const VecRef& held, bool first);

  /// The disturbance estimate d_hat (q) the next Samples use (form with disturbance_states only;
  /// starts at zero).
  void SetDisturbanceEstimate(const VecRef& d_hat) { d_hat_ = d_hat; }
  const Eigen::VectorXd& disturbance_estimate() const { return d_hat_; }

  /// The integrator states q (form with integral states; ni entries, else empty) the last Sample
  /// used: q_0 = 0 at the first sample, then q_{i} = q_{i-1} + (t_i - t_{i-1}) C_t e_{i-1} for
  /// the integrators not frozen at sample i - 1 (anti_windup).
  const Eigen::VectorXd& integrator() const { return q_; }
  /// Which integrators the last Sample froze for the interval that follows it.
  const std::vector<char>& integrator_frozen() const { return frozen_; }
  /// The weight the Riccati solve uses (na x na: blkdiag(Qa, Q_I) with integral states).
  const Eigen::MatrixXd& Q() const { return Qa_; }

  /// The candidate command of the last Sample (u~_c, undiscounted).
  const Eigen::VectorXd& candidate() const { return candidate_; }
  /// The error e = xi - H_d z_d of the last Sample.
  const Eigen::VectorXd& error() const { return e_; }
  const Eigen::MatrixXd& P11() const { return P11_; }
  const Eigen::MatrixXd& P12() const { return P12_; }
  /// The gain K = [K1, K2] = R^-1 B1a^T [P11, P12] in use (the candidate is -K1 e - K2 z).
  const Eigen::MatrixXd& K1() const { return K1_; }
  const Eigen::MatrixXd& K2() const { return K2_; }
  const TrackingRiccatiSolver& solver() const { return solver_; }
  const ControllerOptions& options() const { return options_; }
  const GameRiccatiSummary& last_summary() const { return solver_.summary(); }

  /// gamma*(X) at the state of the last Sample (structured bisection), or NaN if none; to the
  /// relative tolerance of options().gamma_star or `relative_tolerance`, the coarser.
  double GammaStarHere(double hint, double relative_tolerance = 0);

 private:
  bool Solve(double gamma);
  void IntegrateSampledError(double t, bool first);
  void DecideFreeze(const VecRef& u, const VecRef& held_next);
  TrackingForm& form_;
  Eigen::MatrixXd Qa_, R_, Rinv_;
  ControllerOptions options_;
  TrackingRiccatiSolver solver_;
  TriggerRuleEvaluator trigger_;
  Eigen::VectorXd xi_, e_, candidate_, tmp_m_, zd_buffer_, d_hat_;
  Eigen::VectorXd q_, e_tracked_;  // integrators and the tracked error they integrate next
  std::vector<char> frozen_;
  std::vector<InputBound> bounds_;
  double t_previous_ = 0;
  Eigen::MatrixXd P11_, P12_;  // the P in use (last admissible)
  Eigen::MatrixXd K1_, K2_;    // K = [K1, K2] = R^-1 B1a^T [P11, P12]
  bool have_admissible_ = false;
  bool nominal_infeasible_ = false;  // the last sample's nominal-gamma solve failed
  double gamma_star_hint_ = 0;
};

}  // namespace etsdre
