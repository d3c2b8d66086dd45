#include "etsdre/verify/montecarlo/transient_witness.h"

#include <algorithm>
#include <cmath>
#include <nlopt.hpp>
#include <stdexcept>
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

// The search model: RK4 with forward sensitivities with respect to the free entries of the
// history (knots 1..N when augmented, every level otherwise; column c = interval-or-knot * m + j).
class SearchModel {
 public:
  SearchModel(const LoopSpec& spec, const Grid& g, const VecRef& x_start, int substeps)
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
        w_(spec.disturbance) {
    in_.a.resize(m_);
    in_.dsat.resize(m_);
    f_.resize(n_);
    gp_.resize(n_);
    gm_.resize(n_);
    J_.resize(n_, n_);
    b1_.resize(n_, m_);
    b2_.resize(n_, plant_.num_disturbances());
  }

  int free() const { return g_.N * m_; }
  int points() const {
    int c = 0;
    for (int k = 0; k < g_.N; ++k)
      for (int i = 1; i <= sub_; ++i)
        if (g_.Start(k) + g_.Length(k) * i / sub_ >= g_.tw - kTimeTol) ++c;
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
              if (iv > 0) dK[s].col((iv - 1) * m_ + j) += (1 - f) * b1_.col(j);
              dK[s].col(iv * m_ + j) += f * b1_.col(j);
            } else {
              dK[s].col(iv * m_ + j) += b1_.col(j);
            }
          }
        }
        x.noalias() += hstep / 6 * (k[0] + 2 * k[1] + 2 * k[2] + k[3]);
        if (sens) S.noalias() += hstep / 6 * (dK[0] + 2 * dK[1] + 2 * dK[2] + dK[3]);
        if (!x.allFinite()) return std::numeric_limits<double>::infinity();
        const double t = g_.Start(iv) + len * (st + 1) / sub_;
        if (t < g_.tw - kTimeTol) continue;
        for (int q = 0; q < nt; ++q) {
          const double err = x(tracked_[q]) - ref_.OutputAt(tracked_[q], t);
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
  InputAt in_;
  Eigen::VectorXd f_, gp_, gm_;
  Eigen::MatrixXd J_, b1_, b2_;
};

// The free entries of a history as the optimizer's vector (the knot u_0 is fixed).
void ToFree(const Eigen::MatrixXd& h, bool aug, std::vector<double>* p) {
  const int m = static_cast<int>(h.rows()), first = aug ? 1 : 0;
  p->assign(static_cast<size_t>((h.cols() - first) * m), 0.0);
  for (Eigen::Index k = first; k < h.cols(); ++k)
    for (int j = 0; j < m; ++j) (*p)[(k - first) * m + j] = h(j, k);
}
void FromFree(const double* p, bool aug, Eigen::MatrixXd* h) {
  const int m = static_cast<int>(h->rows()), first = aug ? 1 : 0;
  for (Eigen::Index k = first; k < h->cols(); ++k)
    for (int j = 0; j < m; ++j) (*h)(j, k) = p[(k - first) * m + j];
}

// The plant state (and actuator position) the loop's law reaches at t_s.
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

}  // namespace

double ReplayWitness(const LoopSpec& spec, double t_start, const VecRef& x_start,
                     const VecRef& u_start, const Eigen::MatrixXd& inputs) {
  const Model& plant = *spec.plant;
  const SimulationOptions& so = spec.simulation;
  const Grid g(t_start, so);
  const int n = plant.num_states(), m = plant.num_inputs();
  const bool aug = spec.augment_input;
  const std::vector<InputBound> bounds = plant.input_bounds();
  const std::vector<int> tracked = spec.reference.TrackedStates();
  Eigen::VectorXd y(aug ? n + m : n);
  y.head(n) = x_start;
  if (aug) y.tail(m) = u_start;
  Eigen::VectorXd a(m), rate(m), fx(n);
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
    if (t < g.tw - kTimeTol) return;
    for (int k : tracked) worst = std::max(worst, std::abs(y(k) - spec.reference.OutputAt(k, t)));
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

WitnessResult SearchTrackingWitness(const LoopSpec& spec, const WitnessOptions& o) {
  std::string err;
  if (!o.IsValid(&err)) throw std::invalid_argument("witness: " + err);
  WitnessResult res;
  const ReferenceExosystem& ref = spec.reference;
  const Model& plant = *spec.plant;
  const int n = plant.num_states(), m = plant.num_inputs();
  const std::vector<int> tracked = ref.TrackedStates();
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
  double ts = 0;
  for (const ReferenceJump& j : ref.Jumps())
    if (j.t <= tw + kTimeTol) ts = std::max(ts, j.t);
  res.t_start = ts;
  Eigen::VectorXd x_start, u_start;
  if (!Prefix(spec, ts, &x_start, &u_start, &err)) return not_applicable(err);

  const Grid g(ts, so);
  const bool aug = spec.augment_input;
  const std::vector<InputBound> bounds = plant.input_bounds();
  // The trim of the last set-point (its input clamped into the bounds).
  Eigen::VectorXd values(tracked.size());
  for (size_t k = 0; k < tracked.size(); ++k) values(k) = ref.OutputAt(tracked[k], tw);
  Eigen::VectorXd u_guess = u_start;
  for (int j = 0; j < m; ++j) u_guess(j) = Saturate(u_guess(j), bounds[j]);
  const TrimResult trim = FindTrim(plant, tracked, values, x_start, u_guess, spec.disturbance);
  Eigen::VectorXd u_trim = trim.ok() && trim.u.allFinite() ? trim.u : u_guess;
  for (int j = 0; j < m; ++j) u_trim(j) = Saturate(u_trim(j), bounds[j]);

  SearchModel model(spec, g, x_start, o.substeps);
  const int cols = aug ? g.N + 1 : g.N;
  std::vector<double> e;
  struct Candidate {
    double s;
    Eigen::MatrixXd h;
  };
  std::vector<Candidate> scan;
  for (int side = 0; side < 2; ++side)
    for (int k = 0; k <= g.N; ++k) {
      Eigen::MatrixXd h(m, cols);
      for (int c = 0; c < cols; ++c)
        for (int j = 0; j < m; ++j) {
          const double stop = side == 0 ? bounds[j].lower : bounds[j].upper;
          const int interval = aug ? c - 1 : c;  // knot c ends interval c - 1
          h(j, c) = interval < k ? stop : u_trim(j);
        }
      if (aug) h.col(0) = u_start;
      ++res.evaluations;
      scan.push_back({model.Run(h, &e, nullptr), h});
    }
  std::stable_sort(scan.begin(), scan.end(),
                   [](const Candidate& a, const Candidate& b) { return a.s < b.s; });
  Candidate best = scan.front();
  const double goal = o.target * so.tracking_band;

  // SLSQP from the best scanned histories: minimize s over [free entries, s].
  const int P = model.free(), rows = model.points() * static_cast<int>(tracked.size());
  struct Context {
    SearchModel* model;
    Eigen::MatrixXd h;
    bool aug;
    int P;
    std::vector<double> e;
    Eigen::MatrixXd de;
    Candidate* best;
    int* evaluations;
    double goal;
  };
  for (int start = 0; start < o.starts && start < static_cast<int>(scan.size()); ++start) {
    if (best.s <= goal) break;
    Context ctx{&model, scan[start].h, aug, P, {}, {}, &best, &res.evaluations, goal};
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
          FromFree(y, c.aug, &c.h);
          const double s = c.model->Run(c.h, &c.e, grad ? &c.de : nullptr);
          ++*c.evaluations;
          if (s < c.best->s) *c.best = {s, c.h};
          const unsigned half = nc / 2;
          for (unsigned r = 0; r < half; ++r) {
            const double v = std::isfinite(s) ? c.e[r] : 1e10;
            result[r] = v - y[nv - 1];
            result[half + r] = -v - y[nv - 1];
            if (!grad) continue;
            for (unsigned q = 0; q + 1 < nv; ++q) {
              const double d = std::isfinite(s) ? c.de(r, q) : 0.0;
              grad[r * nv + q] = d;
              grad[(half + r) * nv + q] = -d;
            }
            grad[r * nv + nv - 1] = -1;
            grad[(half + r) * nv + nv - 1] = -1;
          }
          if (c.best->s <= c.goal) throw nlopt::forced_stop();
        },
        &ctx, std::vector<double>(2 * rows, 1e-9));
    opt.set_maxeval(o.max_evaluations);
    opt.set_xtol_rel(1e-8);
    std::vector<double> y;
    ToFree(scan[start].h, aug, &y);
    y.push_back(scan[start].s);
    double value = 0;
    try {
      opt.optimize(y, value);
    } catch (const std::exception&) {
      // forced stop at the goal, round-off limits, ...: the best history seen is kept.
    }
  }
  res.search_error = best.s;
  res.inputs = best.h;
  res.witness_error = ReplayWitness(spec, ts, x_start, u_start, best.h);
  res.verdict = res.witness_error < so.tracking_band ? WitnessVerdict::kReachable
                                                     : WitnessVerdict::kNoWitness;
  return res;
}

}  // namespace etsdre
