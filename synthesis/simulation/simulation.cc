#include "etsdre/synthesis/simulation/simulation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "etsdre/synthesis/control/tracking_form.h"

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
  TrackingForm form(*spec.design, spec.reference, spec.sdc_weights, spec.augment_input, spec.alpha);
  ControllerOptions co = spec.controller;
  co.gamma = 1.0;  // unused by GammaStarHere
  SdreHinfController ctrl(form, spec.Qa, spec.R, co);
  const int m = spec.design->num_inputs();
  Eigen::VectorXd u0 = spec.u0.size() == m ? spec.u0 : Eigen::VectorXd::Zero(m);
  form.Evaluate(spec.x0, u0);
  return ctrl.GammaStarHere(0);
}

RunResult RunClosedLoop(const LoopSpec& spec) {
  const auto start = std::chrono::steady_clock::now();
  RunResult r;
  if (!spec.plant || !spec.design)
    throw std::invalid_argument("loop: plant and design models required");
  const Model& plant = *spec.plant;
  const int n = plant.num_states(), m = plant.num_inputs(), q = plant.num_disturbances();
  if (spec.design->num_states() != n || spec.design->num_inputs() != m ||
      spec.design->num_disturbances() != q)
    throw std::invalid_argument("loop: plant and design models differ in dimensions");
  if (spec.x0.size() != n)
    throw std::invalid_argument("loop: initial state must have " + std::to_string(n) + " entries");
  const bool aug = spec.augment_input;
  if (aug && spec.u0.size() != m)
    throw std::invalid_argument("loop: initial input must have " + std::to_string(m) + " entries");
  if (spec.disturbance.size() != 0 && spec.disturbance.size() != q)
    throw std::invalid_argument("loop: disturbance must have " + std::to_string(q) + " entries");
  std::string err;
  if (!spec.simulation.IsValid(&err)) throw std::invalid_argument("simulation: " + err);
  const SimulationOptions& so = spec.simulation;

  TrackingForm form(*spec.design, spec.reference, spec.sdc_weights, aug, spec.alpha);
  SdreHinfController ctrl(form, spec.Qa, spec.R, spec.controller);
  const int na = form.na(), nd = form.nd();
  const std::vector<InputBound> bounds = plant.input_bounds();
  const std::vector<int> tracked = spec.reference.TrackedStates();
  const Eigen::MatrixXd Hd = form.Hd();
  const Eigen::MatrixXd& Fd = spec.reference.Fd();
  const double alpha = spec.alpha;

  // ODE state y = [x (n); u (m, augmented); z_d (nd); J; J_u; SE]. Between breakpoints (samples,
  // reference jumps, t_f) the right-hand side is smooth up to the saturation kink and the
  // integrator is never stopped; output rows in between come from its dense output.
  const int iu = n, iz = n + (aug ? m : 0), iJ = iz + nd, ny = iJ + 3;
  Eigen::VectorXd y = Eigen::VectorXd::Zero(ny);
  y.head(n) = spec.x0;
  if (aug) y.segment(iu, m) = spec.u0;
  y.segment(iz, nd) = spec.reference.InitialState();

  Eigen::VectorXd held = Eigen::VectorXd::Zero(m);  // command the actuator holds
  Eigen::VectorXd w = spec.disturbance.size() == q ? spec.disturbance : Eigen::VectorXd::Zero(q);
  Eigen::VectorXd fx(n), applied(m), e(na), qe(na), ru(m);
  Eigen::MatrixXd b1(n, m), b2(n, q);

  // H_d is a 0/1 selection (each exosystem state drives at most one design state): keep the
  // pairs instead of multiplying by it. All products below are tiny, so they use Eigen's
  // coefficient-based lazyProduct rather than the general matrix-vector kernel.
  std::vector<std::pair<int, int>> hd_pairs;  // (design state, exosystem state)
  for (int j = 0; j < nd; ++j)
    for (int i = 0; i < na; ++i)
      if (Hd(i, j) != 0) hd_pairs.emplace_back(i, j);
  const bool disturbed = q > 0 && spec.disturbance.size() == q;
  const Eigen::MatrixXd Qa = spec.Qa, R = spec.R;
  double held_cost = 0;  // u_h^T R u_h of the held command, constant between samples
  auto rhs = [&](double t, const Eigen::VectorXd& s, Eigen::VectorXd& ds) {
    const auto x = s.head(n);
    plant.Drift(x, fx);
    for (int j = 0; j < m; ++j) applied(j) = Saturate(aug ? s(iu + j) : held(j), bounds[j]);
    plant.InputMatrix(x, b1);
    ds.head(n) = fx;
    ds.head(n).noalias() += b1.lazyProduct(applied);
    if (disturbed) {
      plant.DisturbanceMatrix(x, b2);
      ds.head(n).noalias() += b2.lazyProduct(w);
    }
    if (aug) ds.segment(iu, m) = held;
    if (nd > 0) ds.segment(iz, nd).noalias() = Fd.lazyProduct(s.segment(iz, nd));
    e.head(n) = x;
    if (aug) e.tail(m) = s.segment(iu, m);
    for (const auto& [i, j] : hd_pairs) e(i) -= s(iz + j);
    qe.noalias() = Qa.lazyProduct(e);
    const double ec = e.dot(qe);
    const double disc = std::exp(-2.0 * alpha * t);
    ru.noalias() = R.lazyProduct(applied);
    ds(iJ) = disc * (ec + held_cost);  // the design input is the held command (u~ or u)
    ds(iJ + 1) = disc * (ec + applied.dot(ru));
    double se = 0;
    for (int i : tracked) se += e(i) * e(i);
    ds(iJ + 2) = se;
  };

  const double T = so.sampling_time, tf = so.t_final;
  const int samples = static_cast<int>(std::ceil(tf / T - 1e-9));
  const std::vector<ReferenceJump> jumps = spec.reference.Jumps();
  std::vector<double> interior_outputs;
  const std::vector<Breakpoint> bps = Breakpoints(so, samples, jumps, &interior_outputs);
  size_t next_output = 0;
  size_t next_jump = 0;

  r.samples = 0;
  r.gamma_nominal = spec.controller.gamma;
  r.max_abs_input.assign(m, 0.0);
  r.sample_time.reserve(samples);
  r.eta.reserve(samples);
  r.gamma_star.reserve(samples);
  r.transmitted.reserve(samples);
  r.candidates.setZero(m, samples);
  if (so.record_trajectory) {
    r.columns.push_back("t");
    for (const std::string& s : plant.state_names()) r.columns.push_back(s);
    const std::vector<std::string> in = plant.input_names();
    if (aug)
      for (int j = 0; j < m; ++j) r.columns.push_back("actuator_" + in[j]);
    for (int i : tracked) {
      const std::string nm = i < n ? plant.state_names()[i] : "actuator_" + in[i - n];
      r.columns.push_back("ref_" + nm);
    }
    for (int j = 0; j < m; ++j) r.columns.push_back("applied_" + in[j]);
    for (int j = 0; j < m; ++j) r.columns.push_back((aug ? "command_rate_" : "command_") + in[j]);
    r.columns.push_back("eta");
    r.columns.push_back("transmitted");
    r.rows.reserve(bps.size());
  }

  DormandPrince dp(ny, so.integrator);
  double last_eta = 0;
  double max_err_window = 0;
  const double window_start = tf - so.tracking_window;
  bool stopped = false;

  // Metrics and trajectory rows at an instant, from the state `ys` there.
  auto record_metrics_at = [&](double t, const Eigen::VectorXd& ys) {
    for (int j = 0; j < m; ++j) {
      const double a = Saturate(aug ? ys(iu + j) : held(j), bounds[j]);
      r.max_abs_input[j] = std::max(r.max_abs_input[j], std::abs(a));
    }
    if (t >= window_start - 1e-12) {
      for (int i : tracked) {
        double ref = 0;
        for (int j = 0; j < nd; ++j) ref += Hd(i, j) * ys(iz + j);
        max_err_window = std::max(max_err_window, std::abs(ys(i) - ref));
      }
    }
  };
  auto record_row = [&](double t, const Eigen::VectorXd& ys, bool tx) {
    std::vector<double> row;
    row.reserve(r.columns.size());
    row.push_back(t);
    for (int i = 0; i < n; ++i) row.push_back(ys(i));
    if (aug)
      for (int j = 0; j < m; ++j) row.push_back(ys(iu + j));
    for (int i : tracked) {
      double ref = 0;
      for (int j = 0; j < nd; ++j) ref += Hd(i, j) * ys(iz + j);
      row.push_back(ref);
    }
    for (int j = 0; j < m; ++j) row.push_back(Saturate(aug ? ys(iu + j) : held(j), bounds[j]));
    for (int j = 0; j < m; ++j) row.push_back(held(j));
    row.push_back(last_eta);
    row.push_back(tx ? 1.0 : 0.0);
    r.rows.push_back(std::move(row));
  };
  auto on_output = [&](double t, const Eigen::VectorXd& ys) {
    record_metrics_at(t, ys);
    if (so.record_trajectory) record_row(t, ys, false);
  };

  for (size_t k = 0; k < bps.size() && !stopped; ++k) {
    const Breakpoint& bp = bps[k];
    const double t = bp.t;
    // Reference jumps at this instant (right-continuous reference).
    while (next_jump < jumps.size() && jumps[next_jump].t <= t + 1e-9 * std::max(1.0, T)) {
      y(iz + jumps[next_jump].index) = jumps[next_jump].value;
      ++next_jump;
    }
    bool tx = false;
    if (bp.sample >= 0) {
      const int i = bp.sample;
      const auto x = y.head(n);
      const Eigen::VectorXd u_act = aug ? Eigen::VectorXd(y.segment(iu, m)) : held;
      const SampleDecision d = ctrl.Sample(t, x, u_act, y.segment(iz, nd), held, /*first=*/i == 0);
      r.gamma_max_used = std::max(r.gamma_max_used, d.gamma);
      if (d.infeasible) r.infeasible.push_back({t, ToString(d.status), d.action, d.gamma});
      if (!d.admissible) {
        r.status = "infeasible";
        std::ostringstream os;
        os << "no admissible solution of the game Riccati equation (8) at t = " << t
           << " s (sample " << i << ", gamma = " << d.gamma << ", " << ToString(d.status) << ": "
           << ctrl.last_summary().message << "), state "
           << FormatState(y.head(n), plant.state_names());
        r.message = os.str();
        r.t_end = t;
        stopped = true;
        break;
      }
      ++r.samples;
      if (d.transmit) {
        held = ctrl.candidate();
        held_cost = held.dot(R * held);
        ++r.transmissions;
        tx = true;
      }
      last_eta = d.eta;
      r.sample_time.push_back(t);
      r.eta.push_back(d.eta);
      r.gamma_star.push_back(d.gamma_star);
      r.transmitted.push_back(d.transmit ? 1 : 0);
      r.candidates.col(i) = ctrl.candidate();
      if (std::isfinite(d.gamma_star))
        r.gamma_star_max =
            std::isnan(r.gamma_star_max) ? d.gamma_star : std::max(r.gamma_star_max, d.gamma_star);
    }
    record_metrics_at(t, y);
    if (bp.output && so.record_trajectory) record_row(t, y, tx);
    if (k + 1 == bps.size()) break;
    const double t1 = bps[k + 1].t;
    const size_t first_out = next_output;
    while (next_output < interior_outputs.size() && interior_outputs[next_output] < t1)
      ++next_output;
    if (!dp.Integrate(rhs, t, t1, y, interior_outputs.data() + first_out,
                      static_cast<int>(next_output - first_out), on_output)) {
      r.status = "integration_failed";
      std::ostringstream os;
      os << "the plant integration failed at t = " << dp.failure_time()
         << " s (step size underflow or non-finite state), state "
         << FormatState(y.head(n), plant.state_names());
      r.message = os.str();
      r.t_end = dp.failure_time();
      stopped = true;
      break;
    }
    // Plant and actuator states, and the cost integrals, must stay finite and bounded.
    if (!y.allFinite() || y.head(iz).cwiseAbs().maxCoeff() > so.divergence_bound ||
        y(iJ) > so.divergence_bound * so.divergence_bound) {
      r.status = "diverged";
      std::ostringstream os;
      os << "the closed loop diverged by t = " << t1 << " s (a plant or actuator state beyond "
         << so.divergence_bound << ", or the cost beyond its square), state "
         << FormatState(y.head(iz), plant.state_names()) << ", J = " << y(iJ);
      r.message = os.str();
      r.t_end = t1;
      stopped = true;
      break;
    }
    r.t_end = t1;
  }

  r.cost = y(iJ);
  r.cost_u = y(iJ + 1);
  r.mse = r.t_end > 0 ? y(iJ + 2) / r.t_end : 0;
  r.reduction_percent = r.samples > 0 ? 100.0 * (1.0 - double(r.transmissions) / r.samples) : 0;
  r.max_tracking_error_window = max_err_window;
  r.tracked_at_end = r.status == "ok" && max_err_window < so.tracking_band;
  if (r.status == "ok") {
    std::ostringstream os;
    os << r.samples << " samples, " << r.transmissions << " transmissions (" << r.reduction_percent
       << " % fewer than periodic), J = " << r.cost;
    if (!r.infeasible.empty()) os << ", " << r.infeasible.size() << " infeasible SDRE samples";
    r.message = os.str();
  }
  r.rhs_evaluations = dp.evaluations();
  r.integrator_steps = dp.accepted_steps();
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace etsdre
