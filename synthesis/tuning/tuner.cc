#include "etsdre/synthesis/tuning/tuner.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <numeric>
#include <random>
#include <set>

#include "etsdre/synthesis/common/batch.h"
#include "etsdre/synthesis/common/parallel.h"
#include "etsdre/synthesis/common/random.h"
#include "etsdre/synthesis/tuning/ipopt_search.h"
#include "etsdre/synthesis/tuning/nlopt_search.h"
#include "etsdre/synthesis/tuning/pareto.h"

namespace etsdre {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Sample {
  std::vector<double> z;
  Design design;
  Evaluation eval;
};
using Archive = std::vector<Sample>;

// Batch slots as bytes (batch.h): designs, evaluations, samples and points, doubles exactly.
void Put(ByteWriter& w, const Design& d) {
  for (double v : {d.sigma, d.gamma_ratio, d.alpha, d.q, d.r, d.sampling_time, d.observer_gain,
                   d.trigger_floor, d.trigger_rate, d.packet_length})
    w.Put(v);
  w.Put(d.weights);
  w.Put(d.periodic);
  w.Put(d.hold);
  w.Put(d.trigger_rule);
}
void Get(ByteReader& r, Design* d) {
  for (double* v : {&d->sigma, &d->gamma_ratio, &d->alpha, &d->q, &d->r, &d->sampling_time,
                    &d->observer_gain, &d->trigger_floor, &d->trigger_rate, &d->packet_length})
    r.Get(*v);
  r.Get(d->weights);
  r.Get(d->periodic);
  r.Get(d->hold);
  r.Get(d->trigger_rule);
}
void Put(ByteWriter& w, const Evaluation& e) {
  for (double v :
       {e.objective, e.cost, e.cost_design, e.mse, e.rate, e.smooth_rate, e.violation, e.gamma})
    w.Put(v);
  w.Put(e.transmissions);
  w.Put(e.samples);
  w.Put(e.infeasible);
  w.Put(e.message_size);
  w.Put(e.status);
}
void Get(ByteReader& r, Evaluation* e) {
  for (double* v : {&e->objective, &e->cost, &e->cost_design, &e->mse, &e->rate, &e->smooth_rate,
                    &e->violation, &e->gamma})
    r.Get(*v);
  r.Get(e->transmissions);
  r.Get(e->samples);
  r.Get(e->infeasible);
  r.Get(e->message_size);
  r.Get(e->status);
}
void Put(ByteWriter& w, const Sample& a) {
  w.Put(a.z);
  Put(w, a.design);
  Put(w, a.eval);
}
void Get(ByteReader& r, Sample* a) {
  r.Get(a->z);
  Get(r, &a->design);
  Get(r, &a->eval);
}
void Put(ByteWriter& w, const TunePoint& p) {
  w.Put(p.label);
  Put(w, p.design);
  Put(w, p.eval);
  w.Put(p.yaml);
}
void Get(ByteReader& r, TunePoint* p) {
  r.Get(p->label);
  Get(r, &p->design);
  Get(r, &p->eval);
  r.Get(p->yaml);
}

// A batch over slots[0, n) of the batch layer: run(i) fills slot i; a slot computed elsewhere
// (another rank, a shard) is recorded on the progress board when it arrives, like a local one.
template <typename T, typename Board>
Batch SlotBatch(const std::string& name, std::vector<T>& slots, int threads, Board& board,
                std::function<void(int)> run) {
  Batch b;
  b.name = name;
  b.size = static_cast<int>(slots.size());
  b.threads = threads;
  b.run = std::move(run);
  b.save = [&slots](int i, ByteWriter& w) { Put(w, slots[i]); };
  b.load = [&slots, &board](int i, ByteReader& r) {
    Get(r, &slots[i]);
    board.Record(slots[i].eval);
  };
  b.progress = board.Callback();
  return b;
}

// n points of [0, 1]^d, one per stratum in every coordinate, from a seeded 64-bit Mersenne
// twister (its output sequence is fixed by the standard, so the design is portable).
std::vector<std::vector<double>> LatinHypercube(int n, int d, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  auto unit = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  std::vector<std::vector<double>> z(n, std::vector<double>(d));
  std::vector<int> perm(n);
  for (int j = 0; j < d; ++j) {
    std::iota(perm.begin(), perm.end(), 0);
    for (int i = n - 1; i > 0; --i)
      std::swap(perm[i], perm[rng() % static_cast<std::uint64_t>(i + 1)]);
    for (int i = 0; i < n; ++i) z[i][j] = (perm[i] + unit()) / n;
  }
  return z;
}

std::vector<ObjectivePoint> FeasiblePoints(const Archive& a, std::vector<int>* index) {
  std::vector<ObjectivePoint> p;
  index->clear();
  for (int i = 0; i < static_cast<int>(a.size()); ++i)
    if (a[i].eval.feasible()) {
      p.push_back({a[i].eval.rate, a[i].eval.objective});
      index->push_back(i);
    }
  return p;
}

// Warm starts of a subproblem, best first: the feasible designs within the budget by
// objective, then the rest by penalized objective; designs within 0.05 (max-norm, cube
// coordinates) of a better start are skipped, so that restarts explore other basins.
std::vector<int> StartOrder(const Archive& a, double budget, double scale, int wanted) {
  std::vector<int> order(a.size());
  std::vector<double> key(a.size());
  for (size_t i = 0; i < a.size(); ++i) {
    const Evaluation& e = a[i].eval;
    order[i] = static_cast<int>(i);
    key[i] = e.feasible() && e.rate <= budget ? e.objective / scale - 1e6
                                              : PenalizedObjective(e, budget, scale);
  }
  std::stable_sort(order.begin(), order.end(), [&](int x, int y) { return key[x] < key[y]; });
  std::vector<int> starts;
  for (int i : order) {
    bool near = false;
    for (int j : starts) {
      double dist = 0;
      for (size_t c = 0; c < a[i].z.size(); ++c)
        dist = std::max(dist, std::abs(a[i].z[c] - a[j].z[c]));
      near = near || dist < 0.05;
    }
    if (!near) starts.push_back(i);
    if (static_cast<int>(starts.size()) >= wanted) break;
  }
  return starts;
}

// Progress shared by the workers (read by the reporting thread).
class ProgressBoard {
 public:
  ProgressBoard(const std::function<void(const TuneProgress&)>& cb, long planned) : cb_(cb) {
    state_.planned = planned;
    state_.best_objective = kInf;
  }
  void Record(const Evaluation& e) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++state_.evaluations;
    if (e.feasible()) {
      points_.push_back({e.rate, e.objective});
      state_.best_objective = std::min(state_.best_objective, e.objective);
    }
  }
  void Phase(const std::string& p) {
    std::lock_guard<std::mutex> lock(mutex_);
    state_.phase = p;
  }
  void Report() {
    if (!cb_) return;
    TuneProgress s;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (points_.size() != counted_) {
        front_ = static_cast<int>(ParetoFront(points_).size());
        counted_ = points_.size();
      }
      s = state_;
      s.front_size = front_;
    }
    cb_(s);
  }
  long evaluations() {
    std::lock_guard<std::mutex> lock(mutex_);
    return state_.evaluations;
  }
  std::function<void(int, int)> Callback() {
    return [this](int, int) { Report(); };
  }

 private:
  std::function<void(const TuneProgress&)> cb_;
  std::mutex mutex_;
  TuneProgress state_;
  std::vector<ObjectivePoint> points_;
  size_t counted_ = 0;
  int front_ = 0;
};

Eigen::MatrixXd Rounded(const Eigen::MatrixXd& M) {
  return M.unaryExpr([](double v) { return RoundSignificant(v, 12); });
}

// The scenario's spec without its tune: section, renamed.
ScenarioSpec Untuned(const Scenario& s, const std::string& name) {
  ScenarioSpec spec = s.spec;
  spec.tune = YAML::Node();
  spec.name = name;
  return spec;
}

}  // namespace

std::string DesignScenarioYaml(const Scenario& s, const Evaluator& ev, const Design& d,
                               const std::string& name) {
  ScenarioSpec spec = Untuned(s, name);
  spec.description = "designed by etsdre tune from " + s.source;
  ControllerSpec& c = spec.controller;
  c.sigma = d.sigma;
  c.trigger = d.periodic ? "periodic" : "event";
  if (std::isfinite(d.gamma_ratio)) {
    c.gamma_auto = true;
    c.gamma_margin = RoundSignificant(d.gamma_ratio - 1.0, 12);
  }
  c.alpha = d.alpha;
  // Q and R scale the scenario's matrices (as Evaluator::MakeSpec does).
  c.Q = Rounded(s.spec.controller.Q * (d.q / ev.q0()));
  c.R = Rounded(s.spec.controller.R * (d.r / ev.r0()));
  if (!d.weights.empty()) {
    const std::vector<std::string>& names = ev.factorization_names();
    spec.model.factorization.clear();
    for (size_t k = 0; k < names.size() && k < d.weights.size(); ++k)
      if (d.weights[k] > 0) spec.model.factorization.emplace_back(names[k], d.weights[k]);
  }
  spec.simulation.sampling_time = d.sampling_time;
  c.disturbance_observer_gain = d.observer_gain;
  c.trigger_floor = d.trigger_floor;
  c.trigger_rate = d.trigger_rate;
  c.packet_length = static_cast<int>(d.packet_length);
  c.hold = d.hold;
  c.trigger_rule = d.trigger_rule;
  return ScenarioToYaml(spec);
}

std::vector<std::shared_ptr<const Model>> RobustPlants(const BuiltLoop& nominal,
                                                       const TuneSpec& spec,
                                                       const std::string& source) {
  std::vector<std::shared_ptr<const Model>> plants;
  const Model& plant = *nominal.plant;
  for (const auto& group : spec.robust_common_factor)
    for (const std::string& p : group)
      if (!plant.parameters().Has(p))
        throw ScenarioError(source + ": key 'tune.robust.common_factor': '" + p +
                            "' is not a parameter of model '" + plant.name() + "'");
  for (int i = 0; i < spec.robust_plants; ++i)
    plants.emplace_back(plant.WithParameters(
        DrawParameters(plant.parameters(), plant.fixed_parameters(), spec.robust_spread,
                       SplitMix64(spec.robust_seed + i), spec.robust_common_factor)));
  return plants;
}

Evaluation EvaluateScenarioText(const std::string& yaml, const Evaluator& ev,
                                const std::vector<std::shared_ptr<const Model>>&) {
  // base_dir "." is what `etsdre simulate` uses for a file in the current folder; built-in
  // models do not depend on it.
  const Scenario s = LoadScenarioText(yaml, "<tuned>");
  BuiltLoop b;
  try {
    b = BuildLoop(s);
  } catch (const ScenarioError&) {
    throw;
  } catch (const std::runtime_error&) {
    Evaluation e;
    e.status = "no_admissible_gamma";
    e.violation = 20;
    e.objective = e.cost = 1e6;
    return e;
  }
  b.spec.simulation.record_trajectory = false;
  return ev.EvaluateSpec(b.spec);
}

TuneResult Tune(const Scenario& s, const TuneSpec& spec, const TuneOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  TuneResult result;
  const BuiltLoop base = BuildLoop(s);
  int threads = opt.threads >= 0 ? opt.threads : spec.threads;
  if (threads <= 0) threads = DefaultThreadCount();
  result.threads = threads;
  result.method = spec.method == "ipopt" ? "ipopt (smooth-rate surrogate, FD gradients)"
                                         : "nlopt " + spec.local;
  if (s.spec.controller.offset_free == "integral")
    for (const std::string& h : spec.holds)
      if (h != "zoh")
        throw ScenarioError(s.source + ": key 'tune.parameters.hold': expected zoh only, got '" +
                            h +
                            "': controller.offset_free: integral runs with a zero-order hold "
                            "(the generator and the packet carry no integrator states)");
  const Evaluator ev(spec, base, opt.plants);
  const DesignSpace space(spec, s, base);
  result.parameter_names = space.names();
  const int d = space.dimension();
  const int K = spec.points;
  const ControllerSpec& c0 = s.spec.controller;
  const bool paper_form =
      c0.offset_free == "none" && c0.hold == "zoh" && c0.trigger_rule == "static";
  const long planned = 1 + spec.reference_sigmas.size() + (paper_form ? 0 : 1) + spec.explore + 1 +
                       static_cast<long>(spec.rounds) * K * spec.local_evaluations + K;
  ProgressBoard board(opt.progress, planned);
  const std::string name = s.spec.name;

  // ---- reference designs: the periodic baseline, the reference sigmas and, for a design
  // that is not the paper's (offset-free, a model-based hold or another trigger rule), the
  // paper-form periodic SDRE ----
  {
    board.Phase("references");
    const int ns = static_cast<int>(spec.reference_sigmas.size());
    std::vector<TunePoint> refs(1 + ns + (paper_form ? 0 : 1));
    RunBatch(SlotBatch("tune.references", refs, threads, board, [&](int i) {
      Design dd = DesignFromLoop(base, false);
      std::string label = "periodic";
      ScenarioSpec rs = Untuned(s, name + "-periodic");
      if (i == 0 || i == ns + 1) {
        dd.periodic = true;
        if (i == ns + 1) {
          label = "periodic-paper-form";
          rs.name = name + "-periodic-paper-form";
          rs.controller.offset_free = "none";
          rs.controller.hold = dd.hold = "zoh";
          rs.controller.trigger_rule = dd.trigger_rule = "static";
        }
      } else {
        dd.sigma = spec.reference_sigmas[i - 1];
        dd.periodic = false;
        label = "sigma=" + std::to_string(dd.sigma).substr(0, 4);
        rs.name = name + "-sigma-" + std::to_string(dd.sigma).substr(0, 4);
      }
      TunePoint& p = refs[i];
      p.label = label;
      p.design = dd;
      // The scenario with only these keys changed (etsdre simulate --set reproduces it).
      rs.controller.sigma = dd.sigma;
      rs.controller.trigger = dd.periodic ? "periodic" : "event";
      p.yaml = ScenarioToYaml(rs);
      p.eval = EvaluateScenarioText(p.yaml, ev, opt.plants);
      board.Record(p.eval);
    }));
    result.references = std::move(refs);
  }
  const double ref_objective = result.references[0].eval.objective;
  const double scale = std::isfinite(ref_objective) && ref_objective > 0 ? ref_objective : 1.0;

  // ---- explore ----
  board.Phase("explore");
  std::vector<std::vector<double>> zs{space.Encode(space.base())};
  if (d > 0)
    for (auto& z : LatinHypercube(spec.explore, d, spec.seed)) zs.push_back(std::move(z));
  Archive archive(zs.size());
  {
    Batch explore = SlotBatch("tune.explore", archive, threads, board, [&](int i) {
      Sample& a = archive[i];
      a.z = zs[i];
      a.design = space.Decode(zs[i]);
      a.eval = ev.Evaluate(a.design);
      board.Record(a.eval);
    });
    explore.shardable = true;
    RunBatch(explore);
  }

  // ---- epsilon-constraint sweeps ----
  // Budgets span the part of [min_rate, max_rate] where the trade-off is: from a little below
  // the least feasible rate found so far to the rate of the least-cost feasible design (a larger
  // budget cannot buy a lower cost). Recomputed from the archive before every sweep.
  std::vector<double> budgets(K);
  auto place_budgets = [&] {
    double lo = kInf, hi = spec.max_rate, best = kInf;
    for (const Sample& a : archive)
      if (a.eval.feasible()) {
        lo = std::min(lo, a.eval.rate);
        if (a.eval.objective < best) best = a.eval.objective, hi = a.eval.rate;
      }
    lo = std::isfinite(lo) ? std::max(spec.min_rate, 0.85 * lo) : spec.min_rate;
    hi = std::min(std::max(hi, lo), spec.max_rate);
    for (int k = 0; k < K; ++k) budgets[k] = K == 1 ? spec.max_rate : lo + (hi - lo) * k / (K - 1);
  };
  place_budgets();
  for (int round = 0; round < spec.rounds && d > 0; ++round) {
    board.Phase("sweep " + std::to_string(round + 1) + "/" + std::to_string(spec.rounds));
    std::vector<Archive> local(K);
    const double step = 0.1 / (1 << round);
    auto recorder = [&](Archive& into) {
      return [&](const std::vector<double>& z) {
        Sample a{z, space.Decode(z), {}};
        a.eval = ev.Evaluate(a.design);
        board.Record(a.eval);
        into.push_back(a);
        return a.eval;
      };
    };
    if (spec.method == "nlopt") {
      Batch sweep;
      sweep.name = "tune.sweep" + std::to_string(round + 1);
      sweep.size = K;
      sweep.threads = threads;
      sweep.progress = board.Callback();
      sweep.save = [&](int k, ByteWriter& w) {
        w.Put(static_cast<std::uint64_t>(local[k].size()));
        for (const Sample& a : local[k]) Put(w, a);
      };
      sweep.load = [&](int k, ByteReader& r) {
        local[k].resize(r.Take<std::uint64_t>());
        for (Sample& a : local[k]) {
          Get(r, &a);
          board.Record(a.eval);
        }
      };
      sweep.run = [&](int k) {
        // Multi-start: when the local method converges early, the rest of the subproblem's
        // evaluations restart it from the next warm start.
        LocalPolishOptions o;
        o.method = spec.local;
        o.budget = budgets[k];
        o.cost_scale = scale;
        o.step = step;
        const auto f = recorder(local[k]);
        int used = 0;
        for (int start : StartOrder(archive, budgets[k], scale, 8)) {
          if (used >= spec.local_evaluations) break;
          o.max_evaluations = spec.local_evaluations - used;
          used += std::max(1, NloptPolish(f, archive[start].z, o));
        }
      };
      RunBatch(sweep);
    } else {
      for (int k = 0; k < K; ++k) {
        const std::vector<double> z0 = archive[StartOrder(archive, budgets[k], scale, 1)[0]].z;
        SmoothProblem p;
        p.dimension = d;
        p.constraints = 2;
        p.batch = [&, k](const std::vector<std::vector<double>>& batch) {
          std::vector<Sample> out(batch.size());
          RunBatch(SlotBatch("tune.ipopt", out, threads, board, [&](int i) {
            out[i].z = batch[i];
            out[i].design = space.Decode(batch[i]);
            out[i].eval = ev.Evaluate(out[i].design);
            board.Record(out[i].eval);
          }));
          std::vector<std::vector<double>> v;
          for (Sample& a : out) {
            const Evaluation& e = a.eval;
            v.push_back(
                {std::min(e.objective / scale, 1e3), e.smooth_rate - budgets[k], e.violation});
            local[k].push_back(std::move(a));
          }
          return v;
        };
        IpoptSearchOptions io;
        io.max_iterations = std::max(1, spec.local_evaluations / (d + 1));
        IpoptMinimize(p, z0, io);
      }
    }
    for (Archive& a : local)
      for (Sample& x : a) archive.push_back(std::move(x));
    place_budgets();
  }

  // ---- epsilon-solutions, written and re-evaluated from their text, filtered ----
  board.Phase("front");
  std::vector<int> idx;
  const std::vector<ObjectivePoint> fp = FeasiblePoints(archive, &idx);
  std::vector<int> chosen;
  {
    std::set<int> seen;
    for (int k = 0; k < K; ++k) {
      const int b = BestWithinBudget(fp, budgets[k]);
      if (b >= 0 && seen.insert(idx[b]).second) chosen.push_back(idx[b]);
    }
  }
  std::vector<TunePoint> cand(chosen.size());
  RunBatch(SlotBatch("tune.front", cand, threads, board, [&](int i) {
    TunePoint& p = cand[i];
    p.design = archive[chosen[i]].design;
    p.yaml = DesignScenarioYaml(s, ev, p.design, name + "-pareto");
    p.eval = EvaluateScenarioText(p.yaml, ev, opt.plants);
    board.Record(p.eval);
  }));
  std::vector<ObjectivePoint> cp;
  std::vector<int> cidx;
  for (int i = 0; i < static_cast<int>(cand.size()); ++i)
    if (cand[i].eval.feasible()) {
      cp.push_back({cand[i].eval.rate, cand[i].eval.objective});
      cidx.push_back(i);
    }
  for (int j : ParetoFront(cp)) {
    TunePoint p = cand[cidx[j]];
    char label[32];
    std::snprintf(label, sizeof label, "pareto-%02d", static_cast<int>(result.front.size()) + 1);
    p.label = label;
    p.yaml = DesignScenarioYaml(s, ev, p.design, name + "-" + label);
    result.front.push_back(std::move(p));
  }
  board.Report();
  result.evaluations = board.evaluations();
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace etsdre
