#include "etsdre/verify/montecarlo/monte_carlo.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <stdexcept>

#include "etsdre/synthesis/common/batch.h"
#include "etsdre/synthesis/common/parallel.h"
#include "etsdre/synthesis/common/random.h"
#include "etsdre/synthesis/control/hold_analysis.h"

namespace etsdre {

bool MonteCarloOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (runs < 1) return fail("runs: expected a positive integer");
  if (!(spread >= 0 && spread < 1)) return fail("spread: expected a number in [0, 1)");
  if (!(output_dt >= 0)) return fail("output_dt: expected a number >= 0");
  if (witness_runs < 0) return fail("witness_runs: expected an integer >= 0");
  std::string werr;
  if (!witness.IsValid(&werr)) return fail("witness." + werr);
  return true;
}

const char* ToString(HoldVerdict v) {
  switch (v) {
    case HoldVerdict::kCanHold:
      return "yes";
    case HoldVerdict::kCannotHold:
      return "no";
    case HoldVerdict::kUnknown:
      return "unknown";
    case HoldVerdict::kNotApplicable:
      return "not_applicable";
  }
  return "?";
}

HoldVerdict CanHold(const Model& plant, const ReferenceExosystem& reference, double t_final,
                    const VecRef& x_guess, const VecRef& u_guess, const VecRef& d,
                    Eigen::VectorXd* trim_input) {
  if (trim_input) trim_input->resize(0);
  const std::vector<int> tracked = reference.TrackedStates();
  if (tracked.empty() || reference.size() == 0 || !reference.Fd().isZero(0))
    return HoldVerdict::kNotApplicable;
  // The set-points: the reference at t = 0 and right after each jump before t_final.
  std::vector<double> times{0.0};
  for (const ReferenceJump& j : reference.Jumps())
    if (j.t < t_final) times.push_back(j.t);
  const std::vector<InputBound> bounds = plant.input_bounds();
  HoldVerdict verdict = HoldVerdict::kCanHold;
  double worst = -1;
  Eigen::VectorXd values(tracked.size());
  for (double t : times) {
    for (size_t k = 0; k < tracked.size(); ++k) values(k) = reference.OutputAt(tracked[k], t);
    const TrimResult trim = FindTrim(plant, tracked, values, x_guess, u_guess, d);
    if (!trim.ok() || !trim.u.allFinite()) return HoldVerdict::kUnknown;
    // The trim must lie inside every input's bounds; the kept trim input is the one of the
    // set-point that needs the largest input magnitude.
    bool inside = true;
    for (int j = 0; j < trim.u.size(); ++j)
      inside = inside && trim.u(j) >= bounds[j].lower && trim.u(j) <= bounds[j].upper;
    if (!inside) verdict = HoldVerdict::kCannotHold;
    const double magnitude = trim.u.cwiseAbs().maxCoeff();
    if (trim_input && magnitude > worst) {
      worst = magnitude;
      *trim_input = trim.u;
    }
  }
  return verdict;
}

namespace {

void PutVector(ByteWriter& w, const Eigen::VectorXd& v) {
  w.Put(static_cast<std::uint64_t>(v.size()));
  for (Eigen::Index k = 0; k < v.size(); ++k) w.Put(v(k));
}

void GetVector(ByteReader& r, Eigen::VectorXd* v) {
  v->resize(static_cast<Eigen::Index>(r.Take<std::uint64_t>()));
  for (Eigen::Index k = 0; k < v->size(); ++k) r.Get((*v)(k));
}

// The loop of one run: base's loop on the drawn plant.
LoopSpec RunSpec(const BuiltLoop& base, const Model* plant, const MonteCarloOptions& o) {
  LoopSpec spec = base.spec;
  spec.plant = plant;
  spec.design = base.design.get();
  spec.simulation.record_trajectory = o.output_dt > 0;
  if (o.output_dt > 0) spec.simulation.output_dt = o.output_dt;
  return spec;
}

}  // namespace

void SaveRun(const MonteCarloRun& run, ByteWriter& w) {
  w.Put(run.index);
  w.Put(run.seed);
  w.Put(run.parameters.values());
  w.Put(run.can_hold);
  PutVector(w, run.trim_input);
  const RunResult& x = run.result;
  w.Put(x.status);
  w.Put(x.message);
  w.Put(x.samples);
  w.Put(x.transmissions);
  w.Put(x.message_size);
  for (double v : {x.reduction_percent, x.cost, x.cost_u, x.mse, x.t_end, x.gamma_nominal,
                   x.gamma_max_used, x.gamma_star_max, x.max_tracking_error_window, x.seconds})
    w.Put(v);
  w.Put(x.max_abs_input);
  w.Put(static_cast<std::uint64_t>(x.infeasible.size()));
  for (const InfeasibleSample& f : x.infeasible) {
    w.Put(f.t);
    w.Put(f.status);
    w.Put(f.action);
    w.Put(f.gamma);
  }
  w.Put(x.tracked_at_end);
  w.Put(x.columns);
  w.Put(x.rows);
  w.Put(x.rhs_evaluations);
  w.Put(x.integrator_steps);
}

void LoadRun(ByteReader& r, MonteCarloRun* run) {
  r.Get(run->index);
  r.Get(run->seed);
  std::vector<std::pair<std::string, double>> values;
  r.Get(values);
  run->parameters = ParameterSet();
  for (const auto& [name, v] : values) run->parameters.Set(name, v);
  r.Get(run->can_hold);
  GetVector(r, &run->trim_input);
  RunResult& x = run->result;
  x = RunResult();
  r.Get(x.status);
  r.Get(x.message);
  r.Get(x.samples);
  r.Get(x.transmissions);
  r.Get(x.message_size);
  for (double* v : {&x.reduction_percent, &x.cost, &x.cost_u, &x.mse, &x.t_end, &x.gamma_nominal,
                    &x.gamma_max_used, &x.gamma_star_max, &x.max_tracking_error_window, &x.seconds})
    r.Get(*v);
  r.Get(x.max_abs_input);
  x.infeasible.resize(r.Take<std::uint64_t>());
  for (InfeasibleSample& f : x.infeasible) {
    r.Get(f.t);
    r.Get(f.status);
    r.Get(f.action);
    r.Get(f.gamma);
  }
  r.Get(x.tracked_at_end);
  r.Get(x.columns);
  r.Get(x.rows);
  r.Get(x.rhs_evaluations);
  r.Get(x.integrator_steps);
}

std::vector<MonteCarloRun> RunMonteCarlo(const BuiltLoop& base, const MonteCarloOptions& o,
                                         const std::function<void(int, int)>& progress) {
  std::string err;
  if (!o.IsValid(&err)) throw std::invalid_argument("montecarlo: " + err);
  std::vector<MonteCarloRun> runs(o.runs);
  const Model& nominal = *base.plant;  // draws are around the scenario's plant parameters
  const std::vector<std::string> fixed = nominal.fixed_parameters();
  Batch batch;
  batch.name = "montecarlo.runs";
  batch.size = o.runs;
  batch.threads = o.threads;
  batch.shardable = true;
  batch.results_everywhere = false;
  batch.progress = progress;
  batch.save = [&](int i, ByteWriter& w) { SaveRun(runs[i], w); };
  batch.load = [&](int i, ByteReader& r) { LoadRun(r, &runs[i]); };
  batch.run = [&](int i) {
    MonteCarloRun& run = runs[i];
    run.index = i;
    run.seed = SplitMix64(o.seed + static_cast<std::uint64_t>(i));
    run.parameters =
        DrawParameters(nominal.parameters(), fixed, o.spread, run.seed, o.common_factor_groups);
    std::shared_ptr<const Model> plant(nominal.WithParameters(run.parameters));
    const LoopSpec spec = RunSpec(base, plant.get(), o);
    if (o.check_hold) {
      const int m = plant->num_inputs();
      const Eigen::VectorXd u0 = spec.u0.size() == m ? spec.u0 : Eigen::VectorXd::Zero(m);
      run.can_hold = CanHold(*plant, spec.reference, spec.simulation.t_final, spec.x0, u0,
                             spec.disturbance, &run.trim_input);
    }
    run.result = RunClosedLoop(spec);
  };
  RunBatch(batch);
  return runs;
}

bool IsHoldableMiss(const MonteCarloRun& r) {
  return r.can_hold == HoldVerdict::kCanHold &&
         !(r.result.status == RunStatus::kOk && r.result.tracked_at_end);
}

void CheckHoldableMisses(const BuiltLoop& base, const MonteCarloOptions& o,
                         std::vector<MonteCarloRun>* runs) {
  std::string err;
  if (!o.IsValid(&err)) throw std::invalid_argument("montecarlo: " + err);
  std::vector<int> misses;
  for (size_t i = 0; i < runs->size(); ++i)
    if (IsHoldableMiss((*runs)[i]) && static_cast<int>(misses.size()) < o.witness_runs)
      misses.push_back(static_cast<int>(i));
  ParallelFor(static_cast<int>(misses.size()), o.threads, [&](int k) {
    MonteCarloRun& run = (*runs)[misses[k]];
    std::shared_ptr<const Model> plant(base.plant->WithParameters(run.parameters));
    run.witness = SearchTrackingWitness(RunSpec(base, plant.get(), o), o.witness);
  });
}

MonteCarloSummary Summarize(const std::vector<MonteCarloRun>& runs) {
  MonteCarloSummary s;
  s.runs = static_cast<int>(runs.size());
  for (const MonteCarloRun& r : runs) {
    s.seconds += r.result.seconds;
    if (!r.result.infeasible.empty()) ++s.with_infeasible;
    const bool tracked = r.result.status == RunStatus::kOk && r.result.tracked_at_end;
    switch (r.can_hold) {
      case HoldVerdict::kCanHold:
        ++s.can_hold;
        s.can_hold_tracked += tracked;
        break;
      case HoldVerdict::kCannotHold:
        ++s.cannot_hold;
        s.cannot_hold_tracked += tracked;
        break;
      default:
        ++s.hold_unknown;
    }
    switch (r.witness.verdict) {
      case WitnessVerdict::kReachable:
        ++s.witness_reachable;
        break;
      case WitnessVerdict::kNoWitness:
        ++s.witness_none;
        break;
      case WitnessVerdict::kNotApplicable:
        ++s.witness_not_applicable;
        break;
      case WitnessVerdict::kNotChecked:
        if (IsHoldableMiss(r)) ++s.witness_unchecked;
        break;
    }
    if (r.result.status != RunStatus::kOk) continue;
    ++s.ok;
    if (r.result.tracked_at_end) ++s.tracked;
    s.mean_mse += r.result.mse;
    s.mean_reduction_percent += r.result.reduction_percent;
    s.mean_cost += r.result.cost;
  }
  s.witness_checked = s.witness_reachable + s.witness_none + s.witness_not_applicable;
  if (s.ok > 0) {
    s.mean_mse /= s.ok;
    s.mean_reduction_percent /= s.ok;
    s.mean_cost /= s.ok;
  }
  return s;
}

}  // namespace etsdre
