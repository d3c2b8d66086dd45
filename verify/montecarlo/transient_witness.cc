#include "etsdre/verify/montecarlo/transient_witness.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlopt.hpp>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "etsdre/synthesis/control/hold_analysis.h"
#include "etsdre/synthesis/control/tracking_form.h"
#include "etsdre/synthesis/simulation/integrator.h"

namespace etsdre {

bool WitnessOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (max_evaluations < 1) return fail("max_evaluations: expected a positive integer");
  if (starts < 1) return fail("starts: expected a positive integer");
  if (substeps < 1) return fail("substeps: expected a positive integer");
  if (!(target > 0 && target <= 1)) return fail("target: expected a number in (0, 1]");
  return true;
}

const char* ToString(WitnessFrom f) {
  switch (f) {
    case WitnessFrom::kLastStep:
      return "last_step";
    case WitnessFrom::kRest:
      return "rest";
    case WitnessFrom::kStart:
      return "start";
  }
  return "?";
}

bool ParseWitnessFrom(const std::string& text, WitnessFrom* f) {
  for (WitnessFrom k : {WitnessFrom::kLastStep, WitnessFrom::kRest, WitnessFrom::kStart})
    if (text == ToString(k)) {
      *f = k;
      return true;
    }
  return false;
}

const char* ToString(WitnessVerdict v) {
  switch (v) {
    case WitnessVerdict::kNotChecked:
      return "not_checked";
    case WitnessVerdict::kReachable:
      return "reachable";
    case WitnessVerdict::kNoWitness:
      return "no_witness_found";
    case WitnessVerdict::kNotApplicable:
      return "not_applicable";
  }
  return "?";
}

namespace {

constexpr double kTimeTol = 1e-9;

// The time grid of the history: N intervals [t_s + kT, min(t_s + (k + 1) T, t_f)].
struct Grid {
  double ts = 0, tf = 0, tw = 0, T = 0;
  int N = 0;
  Grid(double t_start, const SimulationOptions& so)
      : ts(t_start), tf(so.t_final), tw(so.t_final - so.tracking_window), T(so.sampling_time) {
    N = std::max(1, static_cast<int>(std::ceil((tf - ts) / T - kTimeTol)));
  }
  double Start(int k) const { return ts + k * T; }
  double Length(int k) const { return std::min(ts + (k + 1) * T, tf) - Start(k); }
};

// The input applied at fraction f of interval k of history `h` (m x (N + 1) knots when augmented,
// m x N levels otherwise), and its derivative weights on the two knots (augmented) or the level.
struct InputAt {
  Eigen::VectorXd a;     // sat(u)
  Eigen::VectorXd dsat;  // 1 inside the bounds, 0 on or beyond them
};

void Applied(const Eigen::MatrixXd& h, bool aug, int k, double f,
             const std::vector<InputBound>& bounds, InputAt* in) {
  const int m = static_cast<int>(h.rows());
  for (int j = 0; j < m; ++j) {
    const double u = aug ? (1 - f) * h(j, k) + f * h(j, k + 1) : h(j, k);
    in->a(j) = Saturate(u, bounds[j]);
    in->dsat(j) = (u >= bounds[j].lower && u <= bounds[j].upper) ? 1.0 : 0.0;
  }
}

// One history of the search and where it is checked. slot[c] is the optimizer's index of input 0
// of history column c (knot c when augmented, level c otherwise; -1: fixed, the knot u_0); the
// check points are the integrator's step ends t with a - tol <= t < b - tol for a window [a, b);
// from t_cut on the tracked states' reference is `held` (the set-point before t_cut), before it
// the scenario's reference.
struct Window {
  double a = 0, b = std::numeric_limits<double>::infinity();
};
struct Branch {
  std::vector<int> slot;
  std::vector<Window> windows;
  double t_cut = std::numeric_limits<double>::infinity();
  Eigen::VectorXd held;
  bool Checked(double t) const {
    for (const Window& w : windows)
      if (t >= w.a - kTimeTol && t < w.b - kTimeTol) return true;
    return false;
  }
  double Target(const ReferenceExosystem& ref, const std::vector<int>& tracked, int q,
                double t) const {
    return t >= t_cut - kTimeTol ? held(q) : ref.OutputAt(tracked[q], t);
  }
};

// The history from t_s on checked over [t_f - W, t_f] against the scenario's reference, its
// free entries in time order (column c = (knot - 1) * m + j when augmented, level * m + j
// otherwise).
Branch LastWindowBranch(const Grid& g, bool aug, int m) {
  Branch b;
  b.windows = {{g.tw}};
  const int cols = aug ? g.N + 1 : g.N;
  for (int c = 0; c < cols; ++c) b.slot.push_back(aug ? (c == 0 ? -1 : (c - 1) * m) : c * m);
  return b;
}

// The search model: RK4 with forward sensitivities with respect to the optimizer's `free`
// entries, the history's columns mapped by the branch's slots.
class SearchModel {
 public:
  SearchModel(const LoopSpec& spec, const Grid& g, const VecRef& x_start, int substeps,
              Branch branch, int free)
      : plant_(*spec.plant),
        ref_(spec.reference),
        aug_(spec.augment_input),
        g_(g),
        n_(plant_.num_states()),
        m_(plant_.num_inputs()),
        sub_(substeps),
        tracked_(ref_.TrackedStates()),
        bounds_(plant_.input_bounds()),
        x0_(x_start),
        w_(spec.disturbance),
        br_(std::move(branch)),
        free_(free) {
    in_.a.resize(m_);
    in_.dsat.resize(m_);
    f_.resize(n_);
    gp_.resize(n_);
    gm_.resize(n_);
    J_.resize(n_, n_);
    b1_.resize(n_, m_);
    b2_.resize(n_, plant_.num_disturbances());
  }

  int free() const { return free_; }
  const Branch& branch() const { return br_; }
  int points() const {
    int c = 0;
    for (int k = 0; k < g_.N; ++k)
      for (int i = 1; i <= sub_; ++i)
        if (br_.Checked(g_.Start(k) + g_.Length(k) * i / sub_)) ++c;
    return c;
  }

  /// Fills the errors e (points x tracked, row-major by point) and, when de is not null, their
  /// gradients (one row per error, free() columns). Returns max |e| (+inf on a non-finite state).
  double Run(const Eigen::MatrixXd& h, std::vector<double>* e, Eigen::MatrixXd* de) {
    const int P = free(), nt = static_cast<int>(tracked_.size());
    Eigen::VectorXd x = x0_, xs(n_), k[4];
    Eigen::MatrixXd S, Ss, dK[4];
    const bool sens = de != nullptr;
    if (sens) {
      S.setZero(n_, P);
      for (auto& d : dK) d.resize(n_, P);
    }
    for (auto& v : k) v.resize(n_);
    e->clear();
    if (sens) de->resize(points() * nt, P);
    double worst = 0;
    int row = 0;
    static constexpr double c[4] = {0, 0.5, 0.5, 1};
    for (int iv = 0; iv < g_.N; ++iv) {
      const double len = g_.Length(iv), hstep = len / sub_;
      for (int st = 0; st < sub_; ++st) {
        for (int s = 0; s < 4; ++s) {
          xs = x;
          if (s > 0) xs.noalias() += c[s] * hstep * k[s - 1];
          const double f = (st + c[s]) / sub_;
          Applied(h, aug_, iv, f, bounds_, &in_);
          Rhs(xs, &k[s]);
          if (!sens) continue;
          Ss = S;
          if (s > 0) Ss.noalias() += c[s] * hstep * dK[s - 1];
          Jacobian(xs);
          dK[s].noalias() = J_ * Ss;
          // + b1 diag(dsat) da/dp on the knots (or the level) of this interval.
          for (int j = 0; j < m_; ++j) {
            if (in_.dsat(j) == 0) continue;
            if (aug_) {
              if (br_.slot[iv] >= 0) dK[s].col(br_.slot[iv] + j) += (1 - f) * b1_.col(j);
              if (br_.slot[iv + 1] >= 0) dK[s].col(br_.slot[iv + 1] + j) += f * b1_.col(j);
            } else if (br_.slot[iv] >= 0) {
              dK[s].col(br_.slot[iv] + j) += b1_.col(j);
            }
          }
        }
        x.noalias() += hstep / 6 * (k[0] + 2 * k[1] + 2 * k[2] + k[3]);
        if (sens) S.noalias() += hstep / 6 * (dK[0] + 2 * dK[1] + 2 * dK[2] + dK[3]);
        if (!x.allFinite()) return std::numeric_limits<double>::infinity();
        const double t = g_.Start(iv) + len * (st + 1) / sub_;
        if (!br_.Checked(t)) continue;
        for (int q = 0; q < nt; ++q) {
          const double err = x(tracked_[q]) - br_.Target(ref_, tracked_, q, t);
          e->push_back(err);
          worst = std::max(worst, std::abs(err));
          if (sens) de->row(row) = S.row(tracked_[q]);
          ++row;
        }
      }
    }
    return worst;
  }

 private:
  // f(x) + b1(x) a + b2(x) w, with b1 at x kept in b1_.
  void Rhs(const Eigen::VectorXd& x, Eigen::VectorXd* dx) {
    plant_.Drift(x, *dx);
    plant_.InputMatrix(x, b1_);
    dx->noalias() += b1_ * in_.a;
    if (w_.size() > 0) {
      plant_.DisturbanceMatrix(x, b2_);
      dx->noalias() += b2_ * w_;
    }
  }
  // d/dx of the right-hand side at x and in_.a: the drift Jacobian plus central differences of
  // b1(x) a + b2(x) w (zero for input and disturbance matrices that do not depend on x); b1_ is
  // b1(x) afterwards.
  void Jacobian(const Eigen::VectorXd& x) {
    plant_.DriftJacobian(x, J_);
    Eigen::VectorXd xp = x;
    for (int i = 0; i < n_; ++i) {
      const double d = 1e-7 * (1 + std::abs(x(i)));
      xp(i) = x(i) + d;
      InputTerms(xp, &gp_);
      xp(i) = x(i) - d;
      InputTerms(xp, &gm_);
      xp(i) = x(i);
      J_.col(i) += (gp_ - gm_) / (2 * d);
    }
    plant_.InputMatrix(x, b1_);
  }
  void InputTerms(const Eigen::VectorXd& x, Eigen::VectorXd* g) {
    plant_.InputMatrix(x, b1_);
    g->noalias() = b1_ * in_.a;
    if (w_.size() > 0) {
      plant_.DisturbanceMatrix(x, b2_);
      g->noalias() += b2_ * w_;
    }
  }

  const Model& plant_;
  const ReferenceExosystem& ref_;
  const bool aug_;
  const Grid g_;
  const int n_, m_, sub_;
  const std::vector<int> tracked_;
  const std::vector<InputBound> bounds_;
  const Eigen::VectorXd x0_, w_;
  const Branch br_;
  const int free_;
  InputAt in_;
  Eigen::VectorXd f_, gp_, gm_;
  Eigen::MatrixXd J_, b1_, b2_;
};

// The optimizer's free entries of a history (as WitnessResult::inputs) by the branch's slots.
void ToFree(const Eigen::MatrixXd& h, const Branch& b, std::vector<double>* p) {
  const int m = static_cast<int>(h.rows());
  for (Eigen::Index c = 0; c < h.cols(); ++c)
    if (b.slot[c] >= 0)
      for (int j = 0; j < m; ++j) (*p)[b.slot[c] + j] = h(j, c);
}
void FromFree(const double* p, const Branch& b, Eigen::MatrixXd* h) {
  const int m = static_cast<int>(h->rows());
  for (Eigen::Index c = 0; c < h->cols(); ++c)
    if (b.slot[c] >= 0)
      for (int j = 0; j < m; ++j) (*h)(j, c) = p[b.slot[c] + j];
}

bool Prefix(const LoopSpec& spec, double ts, Eigen::VectorXd* x, Eigen::VectorXd* u,
            std::string* why) {
  const Model& plant = *spec.plant;
  const int n = plant.num_states(), m = plant.num_inputs();
  *x = spec.x0;
  *u = spec.u0.size() == m ? spec.u0 : Eigen::VectorXd::Zero(m);
  if (ts <= 0) return true;
  LoopSpec p = spec;
  p.simulation.t_final = ts;
  p.simulation.record_trajectory = true;
  const RunResult r = RunClosedLoop(p);
  if (r.status != RunStatus::kOk || r.rows.empty()) {
    *why = "the law's run to t_s = " + std::to_string(ts) + " s ended " + ToString(r.status);
    return false;
  }
  const std::vector<double>& last = r.rows.back();
  auto column = [&](const std::string& name) {
    const auto it = std::find(r.columns.begin(), r.columns.end(), name);
    return it == r.columns.end() ? -1 : static_cast<int>(it - r.columns.begin());
  };
  const std::vector<std::string> states = plant.state_names(), inputs = plant.input_names();
  for (int i = 0; i < n; ++i) {
    const int c = column(states[i]);
    if (c < 0) {
      *why = "no trajectory column " + states[i];
      return false;
    }
    (*x)(i) = last[c];
  }
  if (spec.augment_input)
    for (int j = 0; j < m; ++j) {
      const int c = column("actuator_" + inputs[j]);
      if (c < 0) {
        *why = "no trajectory column actuator_" + inputs[j];
        return false;
      }
      (*u)(j) = last[c];
    }
  return true;
}

// max |x_k - x_d,k| over the branch's check points (and the rows every output_dt inside its
// windows) of history h from x(t_s), u(t_s), by DormandPrince; +inf when the integration fails.
double Replay(const LoopSpec& spec, const Grid& g, const VecRef& x_start, const VecRef& u_start,
              const Eigen::MatrixXd& inputs, const Branch& br,
              std::vector<std::vector<double>>* rows = nullptr) {
  const Model& plant = *spec.plant;
  const SimulationOptions& so = spec.simulation;
  const int n = plant.num_states(), m = plant.num_inputs();
  const bool aug = spec.augment_input;
  const std::vector<InputBound> bounds = plant.input_bounds();
  const std::vector<int> tracked = spec.reference.TrackedStates();
  Eigen::VectorXd y(aug ? n + m : n);
  y.head(n) = x_start;
  if (aug) y.tail(m) = u_start;
  Eigen::VectorXd a = Eigen::VectorXd::Zero(m), rate(m), fx(n);
  Eigen::MatrixXd b1(n, m), b2(n, plant.num_disturbances());
  const auto rhs = [&](double, const Eigen::VectorXd& yy, Eigen::VectorXd& dy) {
    const auto x = yy.head(n);
    for (int j = 0; j < m; ++j) a(j) = aug ? Saturate(yy(n + j), bounds[j]) : a(j);
    plant.Drift(x, fx);
    plant.InputMatrix(x, b1);
    dy.head(n) = fx + b1 * a;
    if (spec.disturbance.size() > 0) {
      plant.DisturbanceMatrix(x, b2);
      dy.head(n) += b2 * spec.disturbance;
    }
    if (aug) dy.tail(m) = rate;
  };
  DormandPrince dp(static_cast<int>(y.size()), so.integrator);
  const double dt = so.output_dt > 0 ? so.output_dt : so.sampling_time / 10;
  double worst = 0;
  auto observe = [&](double t) {
    if (rows) {
      rows->push_back({t});
      for (int i = 0; i < n; ++i) rows->back().push_back(y(i));
      for (int j = 0; j < m; ++j) rows->back().push_back(aug ? y(n + j) : a(j));
    }
    if (!br.Checked(t)) return;
    for (size_t q = 0; q < tracked.size(); ++q)
      worst = std::max(worst, std::abs(y(tracked[q]) -
                                       br.Target(spec.reference, tracked, static_cast<int>(q), t)));
  };
  observe(g.ts);
  for (int k = 0; k < g.N; ++k) {
    const double t0 = g.Start(k), len = g.Length(k);
    for (int j = 0; j < m; ++j) {
      if (aug) {
        rate(j) = (inputs(j, k + 1) - inputs(j, k)) / len;
      } else {
        a(j) = Saturate(inputs(j, k), bounds[j]);
      }
    }
    if (aug) y.tail(m) = inputs.col(k);  // the knot (equal to the integrated position)
    const int parts = std::max(1, static_cast<int>(std::ceil(len / dt - kTimeTol)));
    for (int p = 0; p < parts; ++p) {
      const double ta = t0 + len * p / parts, tb = t0 + len * (p + 1) / parts;
      if (!dp.Integrate(rhs, ta, tb, y) || !y.allFinite())
        return std::numeric_limits<double>::infinity();
      observe(tb);
    }
  }
  return worst;
}

// The law's input history on the grid (knots: the actuator position at the sampling instants;
// levels: the applied input), clamped into the bounds; empty when the law's run fails.
Eigen::MatrixXd LawHistory(const LoopSpec& spec, const Grid& g) {
  const Model& plant = *spec.plant;
  const int m = plant.num_inputs();
  const bool aug = spec.augment_input;
  LoopSpec p = spec;
  p.simulation.record_trajectory = true;
  const RunResult r = RunClosedLoop(p);
  if (r.status != RunStatus::kOk || r.rows.size() < 2) return {};
  const std::vector<InputBound> bounds = plant.input_bounds();
  const std::vector<std::string> inputs = plant.input_names();
  Eigen::MatrixXd h(m, aug ? g.N + 1 : g.N);
  for (int j = 0; j < m; ++j) {
    const std::string name = aug ? "actuator_" + inputs[j] : inputs[j];
    const auto it = std::find(r.columns.begin(), r.columns.end(), name);
    if (it == r.columns.end()) return {};
    const size_t col = static_cast<size_t>(it - r.columns.begin());
    size_t row = 0;
    for (Eigen::Index c = 0; c < h.cols(); ++c) {
      // the position at the knot's time, or the level at the interval's midpoint, linear
      // between rows
      const double t = aug ? g.Start(static_cast<int>(c)) : g.Start(static_cast<int>(c)) + g.T / 2;
      while (row + 2 < r.rows.size() && r.rows[row + 1][0] <= t) ++row;
      const std::vector<double>&ra = r.rows[row], &rb = r.rows[row + 1];
      const double f = rb[0] > ra[0] ? std::clamp((t - ra[0]) / (rb[0] - ra[0]), 0.0, 1.0) : 0.0;
      h(j, c) = Saturate((1 - f) * ra[col] + f * rb[col], bounds[j]);
    }
  }
  return h;
}

// The piecewise-constant reference without its jumps at or after t_cut (a steps component per
// exosystem state, from z_d(0)).
ReferenceExosystem Truncated(const ReferenceExosystem& ref, double t_cut) {
  const Eigen::VectorXd z0 = ref.InitialState();
  std::vector<std::vector<ReferenceStep>> steps(static_cast<size_t>(ref.size()));
  Eigen::VectorXd z = z0;
  for (const ReferenceJump& j : ref.Jumps()) {
    if (j.t >= t_cut - kTimeTol) break;
    steps[j.index].push_back({j.t, j.value - z(j.index)});
    z(j.index) = j.value;
  }
  ReferenceExosystem out;
  for (int i = 0; i < ref.size(); ++i) out.AddSteps(ref.output_state()[i], z0(i), steps[i]);
  return out;
}

}  // namespace

double ReplayWitness(const LoopSpec& spec, double t_start, const VecRef& x_start,
                     const VecRef& u_start, const Eigen::MatrixXd& inputs) {
  const Grid g(t_start, spec.simulation);
  return Replay(spec, g, x_start, u_start, inputs,
                LastWindowBranch(g, spec.augment_input, spec.plant->num_inputs()));
}

WitnessResult SearchTrackingWitness(const LoopSpec& spec, const WitnessOptions& o) {
  std::string err;
  if (!o.IsValid(&err)) throw std::invalid_argument("witness: " + err);
  WitnessResult res;
  const ReferenceExosystem& ref = spec.reference;
  const Model& plant = *spec.plant;
  const int n = plant.num_states(), m = plant.num_inputs();
  const std::vector<int> tracked = ref.TrackedStates();
  const int nt = static_cast<int>(tracked.size());
  auto not_applicable = [&](const std::string& why) {
    res.verdict = WitnessVerdict::kNotApplicable;
    res.message = why;
    return res;
  };
  if (tracked.empty() || ref.size() == 0 || !ref.Fd().isZero(0))
    return not_applicable("the reference is not piecewise constant");
  for (int k : tracked)
    if (k >= n) return not_applicable("a tracked state is not a plant state");
  if (m == 0) return not_applicable("the plant has no inputs");
  const SimulationOptions& so = spec.simulation;
  const double tw = so.t_final - so.tracking_window;
  // The set-point changes t_1 < ... < t_J at or before the window.
  std::vector<double> steps;
  for (const ReferenceJump& j : ref.Jumps())
    if (j.t <= tw + kTimeTol && (steps.empty() || j.t > steps.back() + kTimeTol))
      steps.push_back(j.t);
  const std::vector<InputBound> bounds = plant.input_bounds();
  const bool from_start = o.from == WitnessFrom::kStart;
  const double ts = from_start || steps.empty() ? 0.0 : steps.back();
  res.t_start = ts;
  Eigen::VectorXd x_start, u_start;
  if (o.from == WitnessFrom::kRest) {
    // At rest at the trim of the set-point before t_s (the state of a law that settled there).
    if (steps.empty()) return not_applicable("no set-point change before the window");
    Eigen::VectorXd before(tracked.size());
    for (size_t k = 0; k < tracked.size(); ++k)
      before(k) = ref.OutputAt(tracked[k], ts - std::min(1.0, 0.5 * so.sampling_time));
    Eigen::VectorXd u0 = spec.u0.size() == m ? spec.u0 : Eigen::VectorXd::Zero(m);
    const TrimResult rest = FindTrim(plant, tracked, before, spec.x0, u0, spec.disturbance);
    if (!rest.ok() || !rest.x.allFinite() || !rest.u.allFinite())
      return not_applicable("no trim at the set-point before t_s");
    for (int j = 0; j < m; ++j)
      if (rest.u(j) < bounds[j].lower || rest.u(j) > bounds[j].upper)
        return not_applicable("the trim at the set-point before t_s is beyond the input bounds");
    x_start = rest.x;
    u_start = rest.u;
  } else if (!Prefix(spec, ts, &x_start, &u_start, &err)) {
    return not_applicable(err);
  }

  const Grid g(ts, so);
  const bool aug = spec.augment_input;
  const int cols = aug ? g.N + 1 : g.N;
  // The set-point of segment s = [t_s, t_s+1) (t_0 = 0, t_J+1 = t_f) and its trim (inputs
  // clamped into the bounds).
  const int J = static_cast<int>(steps.size());
  auto segment_start = [&](int s) { return s == 0 ? 0.0 : steps[s - 1]; };
  auto segment_end = [&](int s) { return s == J ? so.t_final : steps[s]; };
  std::vector<Eigen::VectorXd> setpoint(J + 1), trim(J + 1);
  Eigen::VectorXd u_guess = u_start;
  for (int j = 0; j < m; ++j) u_guess(j) = Saturate(u_guess(j), bounds[j]);
  for (int s = 0; s <= J; ++s) {
    setpoint[s].resize(nt);
    const double t = s == J ? tw : 0.5 * (segment_start(s) + segment_end(s));
    for (int q = 0; q < nt; ++q) setpoint[s](q) = ref.OutputAt(tracked[q], t);
    const TrimResult tr = FindTrim(plant, tracked, setpoint[s], x_start, u_guess, spec.disturbance);
    trim[s] = tr.ok() && tr.u.allFinite() ? tr.u : u_guess;
    for (int j = 0; j < m; ++j) trim[s](j) = Saturate(trim[s](j), bounds[j]);
  }
  // The time at which history column c is decided (the start of the interval it acts on).
  auto decided = [&](int c) { return g.Start(aug ? c - 1 : c); };
  auto segment_of = [&](double t) {
    int s = 0;
    while (s < J && t >= steps[s] - kTimeTol) ++s;
    return s;
  };

  // The branches. From t_s: one, the last window. From t = 0: branch J follows the scenario's
  // reference over every settled window (the last W seconds before each set-point change whose
  // segment is that long, and [t_f - W, t_f]); branch b < J follows the reference without its
  // changes after t_b+1: it shares the history decided before t_b+1 with branch b + 1 (a causal
  // history cannot know of the change before it happens) and must hold set-point b over the
  // settled windows after t_b+1.
  std::vector<Branch> branches;
  int P = 0;
  if (!from_start) {
    branches.push_back(LastWindowBranch(g, aug, m));
    P = g.N * m;
  } else {
    std::vector<Window> windows;
    for (int s = 1; s <= J; ++s)
      if (steps[s - 1] - so.tracking_window >= segment_start(s - 1) - kTimeTol)
        windows.push_back({steps[s - 1] - so.tracking_window, steps[s - 1]});
    windows.push_back({tw});
    Branch main = LastWindowBranch(g, aug, m);
    main.windows = windows;
    branches.push_back(main);
    P = g.N * m;
    for (int b = J - 1; b >= 0; --b) {
      const Branch& next = branches.back();
      Branch br;
      br.t_cut = steps[b];
      br.held = setpoint[b];
      for (const Window& w : windows)
        if (w.a >= br.t_cut - kTimeTol) br.windows.push_back(w);
      for (int c = 0; c < cols; ++c) {
        if (decided(c) < br.t_cut - kTimeTol || next.slot[c] < 0) {
          br.slot.push_back(next.slot[c]);
        } else {
          br.slot.push_back(P);
          P += m;
        }
      }
      branches.push_back(br);
    }
  }
  std::vector<SearchModel> models;
  models.reserve(branches.size());
  for (const Branch& b : branches) models.emplace_back(spec, g, x_start, o.substeps, b, P);
  const int B = static_cast<int>(models.size());
  Eigen::MatrixXd h0(m, cols);
  if (aug) h0.col(0) = u_start;
  std::vector<Eigen::MatrixXd> hs(B, h0);
  std::vector<std::vector<double>> es(B);
  // The largest error of the free entries p over every branch (no sensitivities).
  auto evaluate = [&](const std::vector<double>& p) {
    double s = 0;
    for (int b = 0; b < B; ++b) {
      FromFree(p.data(), branches[b], &hs[b]);
      s = std::max(s, models[b].Run(hs[b], &es[b], nullptr));
    }
    ++res.evaluations;
    return s;
  };

  struct Candidate {
    double s;
    std::vector<double> p;
  };
  std::vector<Candidate> scan;
  std::vector<double> p(P, 0.0);
  if (o.from == WitnessFrom::kRest) {
    // The law started at rest at t_s on the last set-point (time shifted by t_s).
    LoopSpec shifted = spec;
    shifted.x0 = x_start;
    shifted.u0 = u_start;
    shifted.simulation.t_final = so.t_final - ts;
    ReferenceExosystem last;
    const Eigen::VectorXd z_last = ref.StateAt(ts);
    for (int i = 0; i < ref.size(); ++i) last.AddSteps(ref.output_state()[i], z_last(i), {});
    shifted.reference = last;
    const Eigen::MatrixXd h_law = LawHistory(shifted, Grid(0.0, shifted.simulation));
    if (h_law.cols() == cols) {
      Eigen::MatrixXd h = h_law;
      if (aug) h.col(0) = u_start;
      ToFree(h, branches[0], &p);
      scan.push_back({evaluate(p), p});
    }
  }
  if (!from_start) {
    // "stop, then trim": every input at one of its bounds for the first k intervals, then at
    // the trim of the last set-point.
    for (int side = 0; side < 2; ++side)
      for (int k = 0; k <= g.N; ++k) {
        Eigen::MatrixXd h(m, cols);
        for (int c = 0; c < cols; ++c)
          for (int j = 0; j < m; ++j) {
            const double stop = side == 0 ? bounds[j].lower : bounds[j].upper;
            const int interval = aug ? c - 1 : c;  // knot c ends interval c - 1
            h(j, c) = interval < k ? stop : trim[J](j);
          }
        ToFree(h, branches[0], &p);
        scan.push_back({evaluate(p), p});
      }
  } else {
    // The guesses of branch J (the others hold their set-point's trim after their change):
    // the trim of each segment; the law's own history; per segment in time order, "stop, then
    // trim" with the stop and the number of intervals that meet the segment's last window
    // best, the earlier segments fixed.
    auto fill = [&](const Eigen::MatrixXd& h_main, const std::vector<Eigen::MatrixXd>& own) {
      std::vector<double> q(P, 0.0);
      for (int b = B - 1; b >= 1; --b) {
        Eigen::MatrixXd h(m, cols);
        for (int c = 0; c < cols; ++c) h.col(c) = trim[J - b];
        if (own[b].cols() == cols) h = own[b];
        ToFree(h, branches[b], &q);
      }
      ToFree(h_main, branches[0], &q);
      return q;
    };
    const std::vector<Eigen::MatrixXd> trims(B);
    Eigen::MatrixXd h_trim(m, cols);
    for (int c = 0; c < cols; ++c) h_trim.col(c) = trim[segment_of(decided(c))];
    if (aug) h_trim.col(0) = u_start;
    p = fill(h_trim, trims);
    scan.push_back({evaluate(p), p});
    // The law on each branch's reference (the scenario's, and without the changes from t_b+1).
    std::vector<Eigen::MatrixXd> laws(B);
    laws[0] = LawHistory(spec, g);
    for (int b = 1; b < B; ++b) {
      LoopSpec truncated = spec;
      truncated.reference = Truncated(ref, branches[b].t_cut);
      laws[b] = LawHistory(truncated, g);
    }
    if (laws[0].cols() == cols) {
      p = fill(laws[0], laws);
      scan.push_back({evaluate(p), p});
    }
    Eigen::MatrixXd h_bang = h_trim;
    for (int s = 0; s <= J; ++s) {
      Branch probe = branches[0];
      probe.windows = {s == J ? Window{tw}
                              : Window{segment_end(s) - so.tracking_window, segment_end(s)}};
      SearchModel pm(spec, g, x_start, o.substeps, probe, P);
      std::vector<int> mine;
      for (int c = aug ? 1 : 0; c < cols; ++c)
        if (segment_of(decided(c)) == s) mine.push_back(c);
      double best_s = std::numeric_limits<double>::infinity();
      Eigen::MatrixXd best_h = h_bang;
      for (int side = 0; side < 2; ++side)
        for (size_t k = 0; k <= mine.size(); ++k) {
          Eigen::MatrixXd h = h_bang;
          for (size_t i = 0; i < mine.size(); ++i)
            for (int j = 0; j < m; ++j)
              h(j, mine[i]) = i < k ? (side == 0 ? bounds[j].lower : bounds[j].upper) : trim[s](j);
          ++res.evaluations;
          const double e = pm.Run(h, &es[0], nullptr);
          if (e < best_s) {
            best_s = e;
            best_h = h;
          }
        }
      h_bang = best_h;
    }
    p = fill(h_bang, trims);
    scan.push_back({evaluate(p), p});
  }
  std::stable_sort(scan.begin(), scan.end(),
                   [](const Candidate& a, const Candidate& b) { return a.s < b.s; });
  Candidate best = scan.front();
  const double goal = o.target * so.tracking_band;

  // SLSQP from the best guesses: minimize s over [free entries, s].
  int rows = 0;
  for (const SearchModel& sm : models) rows += sm.points() * nt;
  struct Context {
    std::vector<SearchModel>* models;
    std::vector<Eigen::MatrixXd> hs;
    std::vector<std::vector<double>> es;
    std::vector<Eigen::MatrixXd> des;
    Candidate* best;
    int* evaluations;
    double goal;
  };
  for (int start = 0; start < o.starts && start < static_cast<int>(scan.size()); ++start) {
    if (best.s <= goal) break;
    Context ctx{&models,
                hs,
                std::vector<std::vector<double>>(B),
                std::vector<Eigen::MatrixXd>(B),
                &best,
                &res.evaluations,
                goal};
    nlopt::opt opt(nlopt::LD_SLSQP, static_cast<unsigned>(P + 1));
    std::vector<double> lo(P + 1), hi(P + 1);
    for (int c = 0; c < P; ++c) {
      lo[c] = bounds[c % m].lower;
      hi[c] = bounds[c % m].upper;
    }
    lo[P] = 0;
    hi[P] = HUGE_VAL;
    opt.set_lower_bounds(lo);
    opt.set_upper_bounds(hi);
    opt.set_min_objective(
        [](unsigned nv, const double* y, double* grad, void*) {
          if (grad) {
            std::fill(grad, grad + nv, 0.0);
            grad[nv - 1] = 1.0;
          }
          return y[nv - 1];
        },
        nullptr);
    opt.add_inequality_mconstraint(
        [](unsigned nc, double* result, unsigned nv, const double* y, double* grad, void* data) {
          Context& c = *static_cast<Context*>(data);
          const int nb = static_cast<int>(c.models->size());
          double s = 0;
          for (int b = 0; b < nb; ++b) {
            SearchModel& sm = (*c.models)[b];
            FromFree(y, sm.branch(), &c.hs[b]);
            s = std::max(s, sm.Run(c.hs[b], &c.es[b], grad ? &c.des[b] : nullptr));
          }
          ++*c.evaluations;
          if (s < c.best->s) *c.best = {s, std::vector<double>(y, y + nv - 1)};
          const unsigned half = nc / 2;
          unsigned r = 0;
          for (int b = 0; b < nb; ++b)
            for (size_t i = 0; i < c.es[b].size(); ++i, ++r) {
              const double v = std::isfinite(s) ? c.es[b][i] : 1e10;
              result[r] = v - y[nv - 1];
              result[half + r] = -v - y[nv - 1];
              if (!grad) continue;
              for (unsigned q = 0; q + 1 < nv; ++q) {
                const double d = std::isfinite(s) ? c.des[b](static_cast<Eigen::Index>(i), q) : 0.0;
                grad[r * nv + q] = d;
                grad[(half + r) * nv + q] = -d;
              }
              grad[r * nv + nv - 1] = -1;
              grad[(half + r) * nv + nv - 1] = -1;
            }
          // a non-finite state ends a run early: its remaining errors count as 1e10
          for (; r < half; ++r) {
            result[r] = 1e10 - y[nv - 1];
            result[half + r] = -1e10 - y[nv - 1];
            if (!grad) continue;
            std::fill(grad + r * nv, grad + (r + 1) * nv, 0.0);
            std::fill(grad + (half + r) * nv, grad + (half + r + 1) * nv, 0.0);
            grad[r * nv + nv - 1] = -1;
            grad[(half + r) * nv + nv - 1] = -1;
          }
          if (c.best->s <= c.goal) throw nlopt::forced_stop();
        },
        &ctx, std::vector<double>(2 * rows, 1e-9));
    opt.set_maxeval(o.max_evaluations);
    opt.set_xtol_rel(1e-8);
    std::vector<double> y = scan[start].p;
    y.push_back(scan[start].s);
    double value = 0;
    try {
      opt.optimize(y, value);
    } catch (const std::exception&) {
      // forced stop at the goal, round-off limits, ...: the best history seen is kept.
    }
  }
  res.search_error = best.s;
  double worst = 0;
  for (int b = 0; b < B; ++b) {
    FromFree(best.p.data(), branches[b], &hs[b]);
    worst = std::max(worst, Replay(spec, g, x_start, u_start, hs[b], branches[b],
                                   b == 0 ? &res.trajectory : nullptr));
  }
  res.inputs = hs[0];
  res.witness_error = worst;
  res.verdict = res.witness_error < so.tracking_band ? WitnessVerdict::kReachable
                                                     : WitnessVerdict::kNoWitness;
  return res;
}

}  // namespace etsdre
