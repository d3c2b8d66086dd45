#include "etsdre/synthesis/tuning/objectives.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

namespace etsdre {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double MaxDiagonal(const Eigen::MatrixXd& M) { return M.diagonal().maxCoeff(); }

// Value of a range at t in [0, 1].
double FromUnit(const TuneRange& r, double t) {
  t = std::clamp(t, 0.0, 1.0);
  if (r.log) return std::exp(std::log(r.lower) + t * (std::log(r.upper) - std::log(r.lower)));
  return r.lower + t * (r.upper - r.lower);
}
double ToUnit(const TuneRange& r, double v) {
  const double t = r.log ? (std::log(std::max(v, r.lower)) - std::log(r.lower)) /
                               (std::log(r.upper) - std::log(r.lower))
                         : (v - r.lower) / (r.upper - r.lower);
  return std::clamp(t, 0.0, 1.0);
}

}  // namespace

double RoundSignificant(double v, int digits) {
  if (v == 0 || !std::isfinite(v)) return v;
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return std::strtod(buf, nullptr);
}

Design DesignFromLoop(const BuiltLoop& b, bool need_ratio) {
  const LoopSpec& L = b.spec;
  Design d;
  d.sigma = L.controller.sigma;
  d.periodic = L.controller.trigger == TriggerMode::kPeriodic;
  d.alpha = L.alpha;
  d.q = MaxDiagonal(L.Qa);
  d.r = MaxDiagonal(L.R);
  d.sampling_time = L.simulation.sampling_time;
  d.weights = L.sdc_weights;
  d.observer_gain = L.controller.disturbance_estimator.gain;
  d.trigger_floor = L.controller.trigger_rule.floor;
  d.trigger_rate = L.controller.trigger_rule.rate;
  d.packet_length = L.controller.packet_length;
  d.hold = ToString(L.controller.hold);
  d.trigger_rule = ToString(L.controller.trigger_rule.rule);
  if (b.gamma_auto) {
    d.gamma_ratio = 1.0 + L.controller.gamma_margin;
  } else if (need_ratio) {
    const double gs = InitialGammaStar(L);
    d.gamma_ratio = std::isfinite(gs) && std::isfinite(b.gamma) ? b.gamma / gs : 2.0;
  } else {
    d.gamma_ratio = kNaN;  // keep the scenario's absolute gamma
  }
  return d;
}

DesignSpace::DesignSpace(const TuneSpec& spec, const Scenario& scenario, const BuiltLoop& base)
    : spec_(spec) {
  base_ = DesignFromLoop(base, spec.gamma_ratio.free || std::isfinite(spec.gamma_ratio.value));
  fnames_ = base.design->factorization_names();
  (void)scenario;
  struct Entry {
    const char* name;
    const TuneRange* range;
    double Design::*field;
    bool integer;
  };
  const Entry all[] = {
      {"sigma", &spec_.sigma, &Design::sigma, false},
      {"gamma_ratio", &spec_.gamma_ratio, &Design::gamma_ratio, false},
      {"alpha", &spec_.alpha, &Design::alpha, false},
      {"Q", &spec_.Q, &Design::q, false},
      {"R", &spec_.R, &Design::r, false},
      {"sampling_time", &spec_.sampling_time, &Design::sampling_time, false},
      {"disturbance_observer_gain", &spec_.observer_gain, &Design::observer_gain, false},
      {"trigger_floor", &spec_.trigger_floor, &Design::trigger_floor, false},
      {"trigger_rate", &spec_.trigger_rate, &Design::trigger_rate, false},
      {"packet_length", &spec_.packet_length, &Design::packet_length, true}};
  for (const Entry& e : all) {
    if (e.range->free) {
      coords_.push_back({e.range, e.field, e.integer});
      names_.push_back(e.name);
      base_.*e.field = std::clamp(base_.*e.field, e.range->lower, e.range->upper);
    } else if (std::isfinite(e.range->value)) {
      base_.*e.field = e.range->value;
    }
    if (e.integer) base_.*e.field = std::round(base_.*e.field);
  }
  const std::pair<const char*, Choice> categorical[] = {
      {"hold", {&spec_.holds, &Design::hold}},
      {"trigger_rule", {&spec_.trigger_rules, &Design::trigger_rule}}};
  for (const auto& [name, c] : categorical) {
    if (c.words->size() > 1) {
      choices_.push_back(c);
      names_.push_back(name);
      // The scenario's own word when listed, else the first listed.
      if (std::find(c.words->begin(), c.words->end(), base_.*c.field) == c.words->end())
        base_.*c.field = c.words->front();
    } else if (c.words->size() == 1) {
      base_.*c.field = c.words->front();
    }
  }
  if (spec_.free_factorization)
    for (size_t k = 0; k + 1 < fnames_.size(); ++k) names_.push_back("w_" + fnames_[k]);
}

Design DesignSpace::Decode(const std::vector<double>& z) const {
  Design d = base_;
  size_t i = 0;
  for (; i < coords_.size(); ++i) {
    const double v = FromUnit(*coords_[i].range, z[i]);
    d.*(coords_[i].field) = coords_[i].integer ? std::round(v) : RoundSignificant(v);
  }
  for (const Choice& c : choices_) {
    const int K = static_cast<int>(c.words->size());
    d.*c.field = (*c.words)[Bin(z[i++], K)];
  }
  if (spec_.free_factorization && fnames_.size() > 1) {
    // Stick breaking: w_k = t_k (1 - w_1 - ... - w_{k-1}), the last weight takes the rest.
    double rest = 1.0;
    for (size_t k = 0; k + 1 < fnames_.size(); ++k, ++i) {
      d.weights[k] = RoundSignificant(std::clamp(z[i], 0.0, 1.0) * rest);
      rest -= d.weights[k];
    }
    d.weights.back() = std::max(0.0, rest);
  }
  return d;
}

std::vector<double> DesignSpace::Encode(const Design& d) const {
  std::vector<double> z;
  for (const Coord& c : coords_) z.push_back(ToUnit(*c.range, d.*(c.field)));
  for (const Choice& c : choices_) {
    const auto it = std::find(c.words->begin(), c.words->end(), d.*c.field);
    const int k = it == c.words->end() ? 0 : static_cast<int>(it - c.words->begin());
    z.push_back((k + 0.5) / static_cast<double>(c.words->size()));
  }
  if (spec_.free_factorization && fnames_.size() > 1) {
    double rest = 1.0;
    for (size_t k = 0; k + 1 < fnames_.size(); ++k) {
      z.push_back(rest > 1e-15 ? std::clamp(d.weights[k] / rest, 0.0, 1.0) : 0.0);
      rest -= d.weights[k];
    }
  }
  return z;
}

int DesignSpace::Bin(double z, int K) {
  return std::clamp(static_cast<int>(std::floor(std::clamp(z, 0.0, 1.0) * K)), 0, K - 1);
}

Evaluator::Evaluator(const TuneSpec& spec, const BuiltLoop& base,
                     std::vector<std::shared_ptr<const Model>> extra_plants)
    : spec_(spec), base_(base) {
  plants_.push_back(base_.plant);
  for (auto& p : extra_plants) plants_.push_back(std::move(p));
  fnames_ = base_.design->factorization_names();
  Qa0_ = base_.spec.Qa;
  R0_ = base_.spec.R;
  q0_ = MaxDiagonal(Qa0_);
  r0_ = MaxDiagonal(R0_);
  if (!(q0_ > 0))
    throw ScenarioError("tune: the scenario's Q has no positive diagonal entry to scale");
  const SimulationOptions& so = base_.spec.simulation;
  baseline_samples_ =
      std::max(1, static_cast<int>(std::ceil(so.t_final / so.sampling_time - 1e-9)));
}

bool Evaluator::MakeSpec(const Design& d, LoopSpec* out, std::string* why) const {
  LoopSpec& L = *out;
  L = base_.spec;
  L.controller.sigma = d.sigma;
  if (d.periodic) L.controller.trigger = TriggerMode::kPeriodic;
  L.alpha = d.alpha;
  L.Qa = Qa0_ * (d.q / q0_);
  L.R = R0_ * (d.r / r0_);
  if (!d.weights.empty()) L.sdc_weights = d.weights;
  L.simulation.sampling_time = d.sampling_time;
  L.simulation.output_dt = 0;
  L.simulation.record_trajectory = false;
  ControllerOptions& c = L.controller;
  c.disturbance_estimator.gain = d.observer_gain;
  c.trigger_rule.floor = d.trigger_floor;
  c.trigger_rule.rate = d.trigger_rate;
  c.packet_length = static_cast<int>(d.packet_length);
  if (!ParseHoldKind(d.hold, &c.hold) || !ParseTriggerRule(d.trigger_rule, &c.trigger_rule.rule)) {
    if (why) *why = "unknown hold or trigger rule";
    return false;
  }
  if (std::string err; !c.IsValid(&err)) {
    if (why) *why = err;
    return false;
  }
  if (std::isfinite(d.gamma_ratio)) {
    // As BuildLoop resolves gamma: auto with gamma_margin = ratio - 1.
    L.controller.gamma_margin = d.gamma_ratio - 1.0;
    const double gs = InitialGammaStar(L);
    if (!std::isfinite(gs)) {
      if (why) *why = "no_admissible_gamma";
      return false;
    }
    L.controller.gamma = (1.0 + L.controller.gamma_margin) * gs;
  }
  return true;
}

double HeldInputIntegral(const RunResult& r, const Eigen::MatrixXd& W, double alpha, double T,
                         double t_final) {
  double sum = 0;
  Eigen::VectorXd held = Eigen::VectorXd::Zero(r.candidates.rows());
  const int n = std::min<int>(r.samples, static_cast<int>(r.transmitted.size()));
  for (int i = 0; i < n; ++i) {
    // The command the actuator applied from sample i (the last transmitted candidate under a
    // zero-order hold; the plan under a model-based hold).
    if (r.commands.cols() > i)
      held = r.commands.col(i);
    else if (r.transmitted[i])
      held = r.candidates.col(i);
    const double a = r.sample_time[i];
    const double b = i + 1 < n ? r.sample_time[i + 1] : std::min(a + T, t_final);
    const double w =
        alpha > 0 ? (std::exp(-2 * alpha * a) - std::exp(-2 * alpha * b)) / (2 * alpha) : b - a;
    sum += held.dot(W * held) * w;
  }
  (void)T;
  return sum;
}

Evaluation Evaluator::Score(const LoopSpec& L, const RunResult& r) const {
  Evaluation e;
  e.status = ToString(r.status);
  e.cost_design = r.cost;
  e.mse = r.mse;
  e.transmissions = r.transmissions;
  e.samples = r.samples;
  e.message_size = r.message_size;
  e.gamma = L.controller.gamma;
  e.rate = static_cast<double>(r.transmissions) / baseline_samples_;
  const double tf = L.simulation.t_final;
  {
    double mean_abs = 0;
    for (double v : r.eta) mean_abs += std::abs(v);
    mean_abs /= std::max<size_t>(1, r.eta.size());
    const double tau = std::max(mean_abs / 4, 1e-300);
    double s = r.eta.empty() ? 0 : 1;
    for (size_t i = 1; i < r.eta.size(); ++i)
      s += 1 / (1 + std::exp(-std::clamp(r.eta[i] / tau, -700.0, 700.0)));
    e.smooth_rate = s / baseline_samples_;
  }
  if (L.Qa == Qa0_ && L.R == R0_) {
    e.cost = r.cost;
  } else {
    const double q = MaxDiagonal(L.Qa);
    const double IR = HeldInputIntegral(r, L.R, L.alpha, L.simulation.sampling_time, tf);
    const double IR0 = HeldInputIntegral(r, R0_, L.alpha, L.simulation.sampling_time, tf);
    e.cost = (q0_ / q) * (r.cost - IR) + IR0;
  }
  e.objective = spec_.objective == "mse" ? e.mse : e.cost;
  e.infeasible = static_cast<int>(r.infeasible.size());
  if (r.status != RunStatus::kOk) {
    // A run that stopped early: violation 10 plus the part of the horizon not reached.
    e.violation += 10 + std::max(0.0, 1 - r.t_end / tf);
    e.objective = std::max(e.objective, 1e6);
  }
  e.violation += std::max(0, e.infeasible - spec_.max_infeasible);
  if (spec_.tracked_at_end && !r.tracked_at_end)
    e.violation += std::max(1e-3, r.max_tracking_error_window / L.simulation.tracking_band - 1);
  const std::vector<InputBound> bounds = L.plant->input_bounds();
  for (size_t j = 0; j < bounds.size() && j < r.max_abs_input.size(); ++j) {
    const double b = std::max(std::abs(bounds[j].lower), std::abs(bounds[j].upper));
    if (!std::isfinite(b)) continue;
    const double excess = r.max_abs_input[j] / (spec_.input_bound_fraction * b) - 1;
    if (excess > 1e-12) e.violation += excess;
  }
  return e;
}

Evaluation Evaluator::Evaluate(const Design& d) const {
  LoopSpec L;
  std::string why;
  if (!MakeSpec(d, &L, &why)) {
    Evaluation e;
    e.status = why == "no_admissible_gamma" ? why : "invalid_design: " + why;
    e.violation = 20;
    e.objective = e.cost = 1e6;
    return e;
  }
  return EvaluateSpec(std::move(L));
}

Evaluation Evaluator::EvaluateSpec(LoopSpec L) const {
  Evaluation agg;
  const bool mean = spec_.robust_aggregate == "mean";
  for (size_t p = 0; p < plants_.size(); ++p) {
    if (p > 0) L.plant = plants_[p].get();
    const Evaluation e = Score(L, RunClosedLoop(L));
    if (p == 0) {
      agg = e;
      continue;
    }
    auto combine = [&](double& a, double b) { a = mean ? a + b : std::max(a, b); };
    combine(agg.objective, e.objective);
    combine(agg.cost, e.cost);
    combine(agg.mse, e.mse);
    combine(agg.rate, e.rate);
    combine(agg.smooth_rate, e.smooth_rate);
    agg.infeasible = std::max(agg.infeasible, e.infeasible);
    agg.violation += e.violation;
  }
  if (mean && plants_.size() > 1) {
    const double k = static_cast<double>(plants_.size());
    agg.objective /= k;
    agg.cost /= k;
    agg.mse /= k;
    agg.rate /= k;
    agg.smooth_rate /= k;
  }
  return agg;
}

}  // namespace etsdre
