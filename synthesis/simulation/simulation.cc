#include "etsdre/synthesis/simulation/simulation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include "etsdre/synthesis/control/disturbance_estimator.h"
#include "etsdre/synthesis/control/input_gain_model.h"
#include "etsdre/synthesis/control/small_products.h"
#include "etsdre/synthesis/control/tracking_form.h"
#include "etsdre/synthesis/simulation/actuator_hold.h"

namespace etsdre {
namespace {

struct Breakpoint {
  double t;
  int sample = -1;  // sample index or -1
  bool output = false;
};

std::string FormatState(const Eigen::VectorXd& x, const std::vector<std::string>& names) {
  std::ostringstream os;
  os.precision(6);
  os << "[";
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    if (i) os << ", ";
    if (i < static_cast<Eigen::Index>(names.size())) os << names[i] << "=";
    os << x(i);
  }
  os << "]";
  return os.str();
}

// Merges sample and jump times and t_f into one sorted list (times closer than tol coincide);
// output instants that coincide with one of them flag it, the others are returned in
// `interior` (sorted) for the integrator's dense output.
std::vector<Breakpoint> Breakpoints(const SimulationOptions& o, int samples,
                                    const std::vector<ReferenceJump>& jumps,
                                    std::vector<double>* interior) {
  std::vector<Breakpoint> b;
  const double T = o.sampling_time, tf = o.t_final;
  const double tol = 1e-9 * std::max(1.0, T);
  for (int i = 0; i < samples; ++i) b.push_back({i * T, i, o.output_dt <= 0});
  b.push_back({tf, -1, true});
  for (const ReferenceJump& j : jumps)
    if (j.t < tf) b.push_back({j.t, -1, false});
  std::sort(b.begin(), b.end(), [](const Breakpoint& a, const Breakpoint& c) { return a.t < c.t; });
  std::vector<Breakpoint> merged;
  for (const Breakpoint& p : b) {
    if (!merged.empty() && std::abs(p.t - merged.back().t) <= tol) {
      Breakpoint& q = merged.back();
      if (p.sample >= 0) {
        q.sample = p.sample;
        q.t = p.t;  // sample instants are exact multiples iT
      }
      q.output = q.output || p.output;
    } else {
      merged.push_back(p);
    }
  }
  interior->clear();
  if (o.output_dt > 0) {
    const long n_out = static_cast<long>(std::floor(tf / o.output_dt + 1e-9));
    size_t k = 0;
    for (long i = 0; i <= n_out; ++i) {
      const double t = std::min(i * o.output_dt, tf);
      while (k + 1 < merged.size() && merged[k + 1].t < t - tol) ++k;
      if (std::abs(merged[k].t - t) <= tol) {
        merged[k].output = true;
      } else if (k + 1 < merged.size() && std::abs(merged[k + 1].t - t) <= tol) {
        merged[k + 1].output = true;
      } else {
        interior->push_back(t);
      }
    }
  }
  return merged;
}

/// Where each quantity lives in the ODE state y = [x (n); u (m, augmented only); z_d (nd); J; J_u;
/// SE] that the integrator advances between breakpoints.
struct LoopLayout {
  LoopLayout(int n_, int m_, int q_, int nd_, bool aug_)
      : n(n_),
        m(m_),
        q(q_),
        nd(nd_),
        aug(aug_),
        iu(n_),
        iz(n_ + (aug_ ? m_ : 0)),
        iJ(iz + nd_),
        ny(iJ + 3) {}
  int n, m, q, nd;
  bool aug;
  int iu;  ///< actuator position u (augmented)
  int iz;  ///< exosystem state z_d
  int iJ;  ///< J, then J_u and the integral SE of the squared tracking error
  int ny;
};

/// The actuator: the command it applies from one sample to the next (held constant over the
/// sample interval; which command is the hold's choice, actuator_hold.h) and the saturated input
/// it applies, sat(u) of the actuator state when augmented, else sat(held).
struct Actuator {
  Actuator(const LoopLayout& layout, std::vector<InputBound> input_bounds)
      : L(layout), bounds(std::move(input_bounds)), held(Eigen::VectorXd::Zero(layout.m)) {}
  /// The applied input of channel j at the state ys.
  double Applied(const Eigen::VectorXd& ys, int j) const {
    return Saturate(L.aug ? ys(L.iu + j) : held(j), bounds[j]);
  }
  /// The command applied from now on, with its design-input cost u_h^T R u_h.
  void Hold(const Eigen::VectorXd& command, const Eigen::MatrixXd& R) {
    held = command;
    held_cost = held.dot(R * held);
  }
  const LoopLayout L;
  const std::vector<InputBound> bounds;
  Eigen::VectorXd held;  ///< command the actuator holds (u~ when augmented, else u)
  double held_cost = 0;  ///< u_h^T R u_h of the held command, constant between samples
};

/// x_d,i = (H_d z_d)_i at the state ys.
double TrackedReference(const Eigen::MatrixXd& Hd, const LoopLayout& L, int i,
                        const Eigen::VectorXd& ys) {
  double ref = 0;
  for (int j = 0; j < L.nd; ++j) ref += Hd(i, j) * ys(L.iz + j);
  return ref;
}

/// out = A v for a square n x n A (SetProduct), with n a compile-time constant for n <= N so that
/// the loops unroll: the same operations in the same order.
template <int N = 6>
void SquareProduct(const double* A, int n, const double* v, double* out) {
  if constexpr (N == 0)
    SetProduct(A, n, n, v, out);
  else if (n == N)
    SetProduct(A, N, N, v, out);
  else
    SquareProduct<N - 1>(A, n, v, out);
}

/// The run's metrics: the integrands of the integrals carried in the ODE state,
///     J   = int_0^tf e^{-2 alpha t} (e^T Qa e + u~^T R u~) dt       (the cost of (4), design (25))
///     J_u = int_0^tf e^{-2 alpha t} (e^T Qa e + sat(u)^T R sat(u)) dt
///     SE  = int_0^tf sum_tracked (x_i - x_d,i)^2 dt                 (MSE = SE / t_end)
/// and the pointwise ones observed at breakpoints and output instants: max |applied input| per
/// channel and max |x_i - x_d,i| over the last tracking_window seconds. Allocation-free per call.
class MetricsAccumulator {
 public:
  MetricsAccumulator(const LoopSpec& spec, const TrackingForm& form, const LoopLayout& layout,
                     const Actuator& actuator)
      : L_(layout),
        actuator_(actuator),
        Qa_(spec.Qa),
        R_(spec.R),
        Hd_(form.Hd()),
        alpha_(spec.alpha),
        tracked_(spec.reference.TrackedStates()),
        window_start_(spec.simulation.t_final - spec.simulation.tracking_window),
        e_(form.np()),
        qe_(form.np()),
        ru_(layout.m),
        max_abs_input_(layout.m, 0.0) {
    // H_d is a 0/1 selection (each exosystem state drives at most one design state): keep the
    // pairs instead of multiplying by it.
    for (int j = 0; j < form.nd(); ++j)
      for (int i = 0; i < form.np(); ++i)
        if (Hd_(i, j) != 0) hd_pairs_.emplace_back(i, j);
  }

  /// ds(iJ), ds(iJ + 1), ds(iJ + 2): the three integrands at time t, state s and applied input.
  /// The products are tiny: plain loops in the order of Eigen's lazyProduct (small_products.h).
  void Integrands(double t, const Eigen::VectorXd& s, const Eigen::VectorXd& applied,
                  Eigen::VectorXd& ds) {
    const int np = static_cast<int>(e_.size());
    double* e = e_.data();
    for (int i = 0; i < L_.n; ++i) e[i] = s(i);
    if (L_.aug)
      for (int j = 0; j < L_.m; ++j) e[L_.n + j] = s(L_.iu + j);
    for (const auto& [i, j] : hd_pairs_) e[i] -= s(L_.iz + j);
    SquareProduct(Qa_.data(), np, e, qe_.data());
    const double ec = e_.dot(qe_);
    const double disc = std::exp(-2.0 * alpha_ * t);
    if (L_.m > 0) SquareProduct(R_.data(), L_.m, applied.data(), ru_.data());
    ds(L_.iJ) = disc * (ec + actuator_.held_cost);  // the design input is the held command
    ds(L_.iJ + 1) = disc * (ec + applied.dot(ru_));
    double se = 0;
    for (int i : tracked_) se += e_(i) * e_(i);
    ds(L_.iJ + 2) = se;
  }

  /// Max |applied input| and, inside the tracking window, max |x_i - x_d,i| at (t, ys).
  void Observe(double t, const Eigen::VectorXd& ys) {
    for (int j = 0; j < L_.m; ++j)
      max_abs_input_[j] = std::max(max_abs_input_[j], std::abs(actuator_.Applied(ys, j)));
    if (t >= window_start_ - 1e-12)
      for (int i : tracked_)
        max_err_window_ =
            std::max(max_err_window_, std::abs(ys(i) - TrackedReference(Hd_, L_, i, ys)));
  }

  /// J, J_u, MSE, max |input|, the window error and tracked_at_end into r (whose status and
  /// t_end are final), from the final ODE state y.
  void Finish(const Eigen::VectorXd& y, double tracking_band, RunResult* r) {
    r->cost = y(L_.iJ);
    r->cost_u = y(L_.iJ + 1);
    r->mse = r->t_end > 0 ? y(L_.iJ + 2) / r->t_end : 0;
    r->max_abs_input = max_abs_input_;
    r->max_tracking_error_window = max_err_window_;
    r->tracked_at_end = r->status == RunStatus::kOk && max_err_window_ < tracking_band;
  }

 private:
  const LoopLayout L_;
  const Actuator& actuator_;
  const Eigen::MatrixXd Qa_, R_, Hd_;
  const double alpha_;
  const std::vector<int> tracked_;
  const double window_start_;
  std::vector<std::pair<int, int>> hd_pairs_;  // (design state, exosystem state)
  Eigen::VectorXd e_, qe_, ru_;
  std::vector<double> max_abs_input_;
  double max_err_window_ = 0;
};

/// The right-hand side of the closed loop between breakpoints: the plant
///     xdot = f(x) + b1(x) sat(u) + b2(x) w,   udot = u~_h (augmented),   zdot_d = F_d z_d
/// with the actuator holding its command (zero-order hold), then the metrics' integrands.
/// Smooth up to the saturation kink, so the integrator is never stopped between breakpoints.
class ClosedLoopRhs {
 public:
  ClosedLoopRhs(const LoopSpec& spec, const LoopLayout& layout, const Actuator& actuator,
                MetricsAccumulator& metrics)
      : plant_(*spec.plant),
        L_(layout),
        actuator_(actuator),
        metrics_(metrics),
        Fd_(spec.reference.Fd()),
        disturbed_(layout.q > 0 && spec.disturbance.size() == layout.q),
        w_(disturbed_ ? spec.disturbance : Eigen::VectorXd::Zero(layout.q)),
        applied_(layout.m) {}

  void operator()(double t, const Eigen::VectorXd& s, Eigen::VectorXd& ds) {
    const int m = L_.m, nd = L_.nd;
    for (int j = 0; j < m; ++j) applied_(j) = actuator_.Applied(s, j);
    double* out = ds.data();
    plant_.Evaluate(s.data(), applied_.data(), disturbed_ ? w_.data() : nullptr, out);
    if (L_.aug)
      for (int j = 0; j < m; ++j) out[L_.iu + j] = actuator_.held(j);
    if (nd > 0) SquareProduct(Fd_.data(), nd, s.data() + L_.iz, out + L_.iz);
    metrics_.Integrands(t, s, applied_, ds);
  }

 private:
  PlantRhs plant_;
  const LoopLayout L_;
  const Actuator& actuator_;
  MetricsAccumulator& metrics_;
  const Eigen::MatrixXd& Fd_;
  const bool disturbed_;
  const Eigen::VectorXd w_;
  Eigen::VectorXd applied_;
};

/// The trajectory table (SimulationOptions::record_trajectory; a no-op when false): columns
///     t, states, actuator_<input> (augmented), ref_<tracked state>, applied_<input>,
///     command_rate_<input> (augmented) or command_<input>, eta, transmitted
/// and one row per output instant.
class TrajectoryRecorder {
 public:
  TrajectoryRecorder(const LoopSpec& spec, const TrackingForm& form, const LoopLayout& layout,
                     const Actuator& actuator, size_t expected_rows)
      : L_(layout),
        actuator_(actuator),
        Hd_(form.Hd()),
        tracked_(spec.reference.TrackedStates()),
        enabled_(spec.simulation.record_trajectory) {
    if (!enabled_) return;
    const std::vector<std::string> states = spec.plant->state_names();
    const std::vector<std::string> in = spec.plant->input_names();
    columns_.push_back("t");
    for (const std::string& s : states) columns_.push_back(s);
    if (L_.aug)
      for (int j = 0; j < L_.m; ++j) columns_.push_back("actuator_" + in[j]);
    for (int i : tracked_)
      columns_.push_back("ref_" + (i < L_.n ? states[i] : "actuator_" + in[i - L_.n]));
    for (int j = 0; j < L_.m; ++j) columns_.push_back("applied_" + in[j]);
    for (int j = 0; j < L_.m; ++j)
      columns_.push_back((L_.aug ? "command_rate_" : "command_") + in[j]);
    columns_.push_back("eta");
    columns_.push_back("transmitted");
    rows_.reserve(expected_rows);
  }

  /// One row at (t, ys) with the last eta and whether a command was transmitted at t.
  void Record(double t, const Eigen::VectorXd& ys, double eta, bool transmitted) {
    if (!enabled_) return;
    std::vector<double> row;
    row.reserve(columns_.size());
    row.push_back(t);
    for (int i = 0; i < L_.n; ++i) row.push_back(ys(i));
    if (L_.aug)
      for (int j = 0; j < L_.m; ++j) row.push_back(ys(L_.iu + j));
    for (int i : tracked_) row.push_back(TrackedReference(Hd_, L_, i, ys));
    for (int j = 0; j < L_.m; ++j) row.push_back(actuator_.Applied(ys, j));
    for (int j = 0; j < L_.m; ++j) row.push_back(actuator_.held(j));
    row.push_back(eta);
    row.push_back(transmitted ? 1.0 : 0.0);
    rows_.push_back(std::move(row));
  }

  /// Hands the table to the result.
  void MoveInto(RunResult* r) {
    r->columns = std::move(columns_);
    r->rows = std::move(rows_);
  }

 private:
  const LoopLayout L_;
  const Actuator& actuator_;
  const Eigen::MatrixXd Hd_;
  const std::vector<int> tracked_;
  const bool enabled_;
  std::vector<std::string> columns_;
  std::vector<std::vector<double>> rows_;
};

/// Throws std::invalid_argument unless the spec's models, vectors and options fit together.
void ValidateLoopSpec(const LoopSpec& spec) {
  if (!spec.plant || !spec.design)
    throw std::invalid_argument("loop: plant and design models required");
  const Model& plant = *spec.plant;
  const int n = plant.num_states(), m = plant.num_inputs(), q = plant.num_disturbances();
  if (spec.design->num_states() != n || spec.design->num_inputs() != m ||
      spec.design->num_disturbances() != q)
    throw std::invalid_argument("loop: plant and design models differ in dimensions");
  if (spec.x0.size() != n)
    throw std::invalid_argument("loop: initial state must have " + std::to_string(n) + " entries");
  if (spec.augment_input && spec.u0.size() != m)
    throw std::invalid_argument("loop: initial input must have " + std::to_string(m) + " entries");
  if (spec.disturbance.size() != 0 && spec.disturbance.size() != q)
    throw std::invalid_argument("loop: disturbance must have " + std::to_string(q) + " entries");
  std::string err;
  if (!spec.simulation.IsValid(&err)) throw std::invalid_argument("simulation: " + err);
}

/// The run's end: status, message and the time reached.
void Stop(RunResult* r, RunStatus status, const std::ostringstream& message, double t_end) {
  r->status = status;
  r->message = message.str();
  r->t_end = t_end;
}

}  // namespace

bool SimulationOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!(sampling_time > 0) || !std::isfinite(sampling_time))
    return fail("sampling_time: expected a positive number");
  if (!(t_final > 0) || !std::isfinite(t_final)) return fail("t_final: expected a positive number");
  if (!(output_dt >= 0) || !std::isfinite(output_dt))
    return fail("output_dt: expected a non-negative number");
  if (!(integrator.rtol > 0) || !(integrator.atol > 0))
    return fail("integrator tolerances: expected positive numbers");
  if (!(tracking_band > 0)) return fail("tracking_band: expected a positive number");
  if (!(tracking_window >= 0)) return fail("tracking_window: expected a non-negative number");
  return true;
}

double InitialGammaStar(const LoopSpec& spec) {
  // gamma* depends on the (8) 11-block only: the integrators are in it, the d_hat states not.
  const bool integral = spec.controller.offset_free == OffsetFree::kIntegral;
  TrackingForm form(*spec.design, spec.reference, spec.sdc_weights, spec.augment_input, spec.alpha,
                    false, integral);
  ControllerOptions co = ControllerOptionsOf(spec);
  co.gamma = 1.0;  // unused by GammaStarHere
  if (!integral) co.offset_free = OffsetFree::kNone;
  SdreHinfController ctrl(form, spec.Qa, spec.R, co);
  const int m = spec.design->num_inputs();
  Eigen::VectorXd u0 = spec.u0.size() == m ? spec.u0 : Eigen::VectorXd::Zero(m);
  form.Evaluate(spec.x0, u0);
  return ctrl.GammaStarHere(0);
}

const char* ToString(RunStatus s) {
  switch (s) {
    case RunStatus::kOk:
      return "ok";
    case RunStatus::kInfeasible:
      return "infeasible";
    case RunStatus::kIntegrationFailed:
      return "integration_failed";
    case RunStatus::kDiverged:
      return "diverged";
    case RunStatus::kInvalid:
      return "invalid";
  }
  return "?";
}

std::ostream& operator<<(std::ostream& os, RunStatus s) { return os << ToString(s); }

ControllerOptions ControllerOptionsOf(const LoopSpec& spec) {
  ControllerOptions co = spec.controller;
  if (co.rate_limit == RateLimit::kStops) co.rate_limit_interval = spec.simulation.sampling_time;
  return co;
}

RunResult RunClosedLoop(const LoopSpec& loop_spec) {
  const auto start = std::chrono::steady_clock::now();
  RunResult r;
  ValidateLoopSpec(loop_spec);
  // controller.input_gain_estimate: the law, the holds and the estimator see the design model
  // through an InputGainModel whose theta the estimator sets (disturbance_estimator.h).
  const bool input_gain = loop_spec.controller.offset_free == OffsetFree::kDisturbanceModel &&
                          loop_spec.controller.disturbance_estimator.input_gain.enabled;
  if (input_gain && loop_spec.controller.hold == HoldKind::kGenerator)
    throw std::invalid_argument(
        "loop: the input gain estimate is not sent to a generator hold (hold: zoh or packet)");
  std::optional<InputGainModel> gain_model;
  LoopSpec gain_spec;
  if (input_gain) {
    gain_model.emplace(*loop_spec.design);
    gain_spec = loop_spec;
    gain_spec.design = &*gain_model;
  }
  const LoopSpec& spec = input_gain ? gain_spec : loop_spec;
  const Model& plant = *spec.plant;
  const SimulationOptions& so = spec.simulation;
  const bool aug = spec.augment_input;
  const int n = plant.num_states(), m = plant.num_inputs();

  const bool offset_free = spec.controller.offset_free == OffsetFree::kDisturbanceModel;
  const bool integral = spec.controller.offset_free == OffsetFree::kIntegral;
  TrackingForm form(*spec.design, spec.reference, spec.sdc_weights, aug, spec.alpha, offset_free,
                    integral);
  SdreHinfController ctrl(form, spec.Qa, spec.R, ControllerOptionsOf(spec));
  const LoopLayout L(n, m, plant.num_disturbances(), form.nr(), aug);
  std::optional<DisturbanceEstimator> estimator;
  if (offset_free)
    estimator.emplace(*spec.design, aug, so.sampling_time, spec.controller.disturbance_estimator,
                      input_gain ? &*gain_model : nullptr);
  const Eigen::MatrixXd R = spec.R;

  // The ODE state y (LoopLayout). Between breakpoints (samples, reference jumps, t_f) the
  // integrator is never stopped; output rows in between come from its dense output.
  Eigen::VectorXd y = Eigen::VectorXd::Zero(L.ny);
  y.head(n) = spec.x0;
  if (aug) y.segment(L.iu, m) = spec.u0;
  y.segment(L.iz, L.nd) = spec.reference.InitialState();

  const double T = so.sampling_time, tf = so.t_final;
  const int samples = static_cast<int>(std::ceil(tf / T - 1e-9));
  const std::vector<ReferenceJump> jumps = spec.reference.Jumps();
  std::vector<double> interior_outputs;
  const std::vector<Breakpoint> bps = Breakpoints(so, samples, jumps, &interior_outputs);
  size_t next_output = 0;
  size_t next_jump = 0;

  Actuator actuator(L, plant.input_bounds());
  // The hold logic; the controller's replica of it is this same object: it reads only the
  // messages and the actuator's own position (actuator_hold.h).
  ActuatorHold hold(spec, form);
  Eigen::VectorXd message(hold.message_size());
  std::vector<Eigen::VectorXd> message_log;
  // The actuator applies the hold's command; under controller.rate_limit: stops clamped to the
  // rates that keep its position u inside the stops over the sampling interval (sdre_controller.h).
  const bool clip_rate = aug && spec.controller.rate_limit == RateLimit::kStops;
  Eigen::VectorXd clipped(m);
  const auto apply_hold = [&](const Eigen::VectorXd& u) {
    if (!clip_rate) return actuator.Hold(hold.command(), R);
    clipped = hold.command();
    ClipRateToStops(u, actuator.bounds, so.sampling_time, clipped);
    actuator.Hold(clipped, R);
  };
  MetricsAccumulator metrics(spec, form, L, actuator);
  ClosedLoopRhs rhs(spec, L, actuator, metrics);
  TrajectoryRecorder recorder(spec, form, L, actuator, bps.size());

  r.samples = 0;
  r.gamma_nominal = spec.controller.gamma;
  r.sample_time.reserve(samples);
  r.eta.reserve(samples);
  r.gamma_star.reserve(samples);
  r.transmitted.reserve(samples);
  r.candidates.setZero(m, samples);
  if (offset_free) r.disturbance_estimates.setZero(form.q(), samples);
  if (input_gain) r.input_gain_estimates.reserve(samples);
  r.commands.setZero(m, samples);
  r.message_size = hold.message_size();
  const bool record_rule = spec.controller.trigger_rule.rule != TriggerRule::kStatic;
  if (record_rule) r.trigger_records.reserve(samples);
  if (integral) {
    r.integrator_states.setZero(form.ni(), samples);
    const std::vector<std::string> states = plant.state_names(), in = plant.input_names();
    for (int i : form.tracked())
      r.integrator_names.push_back(i < n ? states[i] : "actuator_" + in[i - n]);
  }

  DormandPrince dp(L.ny, so.integrator);
  double last_eta = 0;
  const auto on_output = [&](double t, const Eigen::VectorXd& ys) {
    metrics.Observe(t, ys);
    recorder.Record(t, ys, last_eta, false);
  };

  for (size_t k = 0; k < bps.size(); ++k) {
    const Breakpoint& bp = bps[k];
    const double t = bp.t;
    // Reference jumps at this instant (right-continuous reference).
    while (next_jump < jumps.size() && jumps[next_jump].t <= t + 1e-9 * std::max(1.0, T)) {
      y(L.iz + jumps[next_jump].index) = jumps[next_jump].value;
      ++next_jump;
    }
    bool tx = false;
    if (bp.sample >= 0) {
      const int i = bp.sample;
      const auto x = y.head(n);
      const Eigen::VectorXd u_act = aug ? Eigen::VectorXd(y.segment(L.iu, m)) : actuator.held;
      // The plan: what the actuator applies from this sample on if nothing is sent.
      if (i > 0 && spec.controller.hold != HoldKind::kZoh) {
        hold.Advance(u_act);
        apply_hold(u_act);
      } else if (clip_rate) {
        apply_hold(u_act);  // the held zero-order command, clamped from the new position
      }
      if (estimator) {
        ctrl.SetDisturbanceEstimate(estimator->Update(x, u_act));
        r.disturbance_estimates.col(i) = estimator->estimate();
        if (input_gain) r.input_gain_estimates.push_back(estimator->input_gain());
      }
      const SampleDecision d =
          ctrl.Sample(t, x, u_act, y.segment(L.iz, L.nd), actuator.held, /*first=*/i == 0);
      r.gamma_max_used = std::max(r.gamma_max_used, d.gamma);
      if (d.infeasible) r.infeasible.push_back({t, d.status, d.action, d.gamma});
      if (!d.admissible) {
        std::ostringstream os;
        os << "no admissible solution of the game Riccati equation (8) at t = " << t
           << " s (sample " << i << ", gamma = " << d.gamma << ", " << ToString(d.status) << ": "
           << ctrl.last_summary().message << "), state "
           << FormatState(y.head(n), plant.state_names());
        Stop(&r, RunStatus::kInfeasible, os, t);
        break;
      }
      ++r.samples;
      if (d.transmit) {
        hold.Compose(ctrl, x, u_act, y.segment(L.iz, L.nd), message);
        hold.Receive(message, u_act);
        apply_hold(u_act);
        ++r.transmissions;
        if (so.record_trajectory) message_log.push_back(message);
        tx = true;
      }
      r.commands.col(i) = actuator.held;
      if (estimator) estimator->Hold(actuator.held);
      last_eta = d.eta;
      r.sample_time.push_back(t);
      r.eta.push_back(d.eta);
      r.gamma_star.push_back(d.gamma_star);
      r.transmitted.push_back(d.transmit ? 1 : 0);
      if (record_rule) r.trigger_records.push_back(d.rule);
      r.candidates.col(i) = ctrl.candidate();
      if (integral) {
        r.integrator_states.col(i) = ctrl.integrator();
        for (char f : ctrl.integrator_frozen()) r.integrator_frozen_samples += f ? 1 : 0;
      }
      if (std::isfinite(d.gamma_star))
        r.gamma_star_max =
            std::isnan(r.gamma_star_max) ? d.gamma_star : std::max(r.gamma_star_max, d.gamma_star);
    }
    metrics.Observe(t, y);
    if (bp.output) recorder.Record(t, y, last_eta, tx);
    if (k + 1 == bps.size()) break;
    const double t1 = bps[k + 1].t;
    const size_t first_out = next_output;
    while (next_output < interior_outputs.size() && interior_outputs[next_output] < t1)
      ++next_output;
    if (!dp.Integrate(rhs, t, t1, y, interior_outputs.data() + first_out,
                      static_cast<int>(next_output - first_out), on_output)) {
      std::ostringstream os;
      os << "the plant integration failed at t = " << dp.failure_time()
         << " s (step size underflow or non-finite state), state "
         << FormatState(y.head(n), plant.state_names());
      Stop(&r, RunStatus::kIntegrationFailed, os, dp.failure_time());
      break;
    }
    // Plant and actuator states, and the cost integrals, must stay finite and bounded.
    if (!y.allFinite() || y.head(L.iz).cwiseAbs().maxCoeff() > so.divergence_bound ||
        y(L.iJ) > so.divergence_bound * so.divergence_bound) {
      std::ostringstream os;
      os << "the closed loop diverged by t = " << t1 << " s (a plant or actuator state beyond "
         << so.divergence_bound << ", or the cost beyond its square), state "
         << FormatState(y.head(L.iz), plant.state_names()) << ", J = " << y(L.iJ);
      Stop(&r, RunStatus::kDiverged, os, t1);
      break;
    }
    r.t_end = t1;
  }

  metrics.Finish(y, so.tracking_band, &r);
  recorder.MoveInto(&r);
  r.message_log.resize(hold.message_size(), static_cast<Eigen::Index>(message_log.size()));
  for (size_t k = 0; k < message_log.size(); ++k) r.message_log.col(k) = message_log[k];
  r.reduction_percent = r.samples > 0 ? 100.0 * (1.0 - double(r.transmissions) / r.samples) : 0;
  if (r.status == RunStatus::kOk) {
    std::ostringstream os;
    os << r.samples << " samples, " << r.transmissions << " transmissions (" << r.reduction_percent
       << " % fewer than periodic), J = " << r.cost;
    if (!r.infeasible.empty()) os << ", " << r.infeasible.size() << " infeasible SDRE samples";
    r.message = os.str();
  }
  r.stops_plans = hold.stops_plans();
  r.rhs_evaluations = dp.evaluations();
  r.integrator_steps = dp.accepted_steps();
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace etsdre
