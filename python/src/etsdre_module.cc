// python/src/etsdre_module.cc — the compiled part of the Python package etsdre (etsdre._etsdre):
// the toolkit's own entry points on numpy arrays and scenarios, with the command line's error
// contract. etsdre/__init__.py wraps these into result objects (docs/python.md).
//
// Every function releases the GIL while the toolkit computes (its batch layer runs threads of its
// own) and touches no Python object meanwhile, except a `progress` callable, which is called
// with the GIL taken (class Progress). Errors: cli::InputError, ScenarioError and every
// std::invalid_argument become etsdre.InputError (the CLI's exit 2), cli::VerdictError becomes
// etsdre.NumericalError (exit 3), with the CLI's message. The summaries are the JSON the CLI
// writes (SummaryJson, MonteCarloSummaryJson, TuneJson, RoaJson), parsed by Python's json module.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "care_input.h"
#include "cli_common.h"
#include "etsdre/synthesis/riccati/game_riccati.h"
#include "etsdre/synthesis/riccati/gamma_star.h"
#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/synthesis/tuning/tuner.h"
#include "etsdre/verify/montecarlo/monte_carlo.h"
#include "etsdre/verify/roa/roa_analysis.h"
#include "etsdre/version.h"
#include "montecarlo_output.h"
#include "roa_output.h"
#include "run_output.h"
#include "scenario_checks.h"
#include "tune_output.h"

namespace py = pybind11;

namespace etsdre::python {
namespace {

using cli::InputError;
using cli::VerdictError;

py::object Json(const nlohmann::json& j) {
  return py::module_::import("json").attr("loads")(
      j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
}

// ---- care and gamma* ----

/// The solver settings `tolerances` names: the keys and checks of `etsdre care`'s "tolerances"
/// object (care_input.h), with `who` in place of the file name.
GameRiccatiOptions Options(const std::string& who, const std::map<std::string, double>& tol) {
  nlohmann::json doc;
  doc["tolerances"] = nlohmann::json::object();
  for (const auto& [key, value] : tol) doc["tolerances"][key] = value;
  GameRiccatiOptions o;
  cli::ReadCareTolerances(doc, &o, who);
  std::string error;
  if (!o.IsValid(&error)) throw InputError(who + ": tolerances: " + error);
  return o;
}

GameRiccatiProblem Problem(const std::string& who, const Eigen::MatrixXd& A,
                           const Eigen::MatrixXd& B1, const Eigen::MatrixXd& B2,
                           const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R, double gamma,
                           const SchurRiccatiOptions& o) {
  GameRiccatiProblem p{A, B1, B2, Q, R, gamma};
  if (p.B2.size() == 0) p.B2.resize(p.A.rows(), 0);
  std::string error;
  if (!ValidateGameRiccatiProblem(p, o, &error)) throw InputError(who + ": " + error);
  return p;
}

/// Everything `etsdre care` prints, plus the residual matrix and the worst-case disturbance gain.
py::dict CareDict(const GameRiccatiProblem& p, const GameRiccatiSummary& s,
                  const Eigen::MatrixXd& P) {
  py::dict d;
  d["status"] = ToString(s.status);
  d["message"] = s.message;
  d["method"] = ToString(s.method);
  d["gamma"] = p.gamma;
  d["residual_rel"] = s.residual_rel;
  d["min_eig_P"] = s.min_eig_P;
  d["max_real_closed_loop"] = s.max_real_closed_loop;
  d["iterations"] = s.iterations;
  d["seconds"] = s.seconds;
  d["fell_back"] = s.fell_back;
  d["rcond_u11"] = s.rcond_u11;
  d["axis_margin"] = s.axis_margin;
  if (P.size() == 0) {
    for (const char* k : {"P", "K", "L", "closed_loop_eigs", "residual"}) d[k] = py::none();
    return d;
  }
  const Eigen::MatrixXd G = GameRiccatiG(p);
  d["P"] = P;
  d["K"] = Eigen::MatrixXd(p.R.llt().solve(p.B1.transpose() * P));
  d["L"] = HasDisturbanceTerm(p) ? Eigen::MatrixXd(p.B2.transpose() * P / (p.gamma * p.gamma))
                                 : Eigen::MatrixXd::Zero(p.B2.cols(), p.A.rows()).eval();
  d["closed_loop_eigs"] =
      Eigen::VectorXcd(Eigen::EigenSolver<Eigen::MatrixXd>(p.A - G * P, false).eigenvalues());
  d["residual"] = Eigen::MatrixXd(p.A.transpose() * P + P * p.A - P * G * P + p.Q);
  return d;
}

py::dict Care(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B1, const Eigen::MatrixXd& B2,
              const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R, double gamma,
              const std::string& method, const Eigen::MatrixXd& P0,
              const std::map<std::string, double>& tolerances) {
  const GameRiccatiOptions o = Options("care", tolerances);
  if (!(gamma > 0))  // NaN too
    throw InputError("care: key 'gamma': expected a number > 0 (or inf), got " +
                     std::to_string(gamma));
  const GameRiccatiProblem p = Problem("care", A, B1, B2, Q, R, gamma, o);
  if (method != "schur" && method != "newton")
    throw InputError("care: method: expected 'schur' or 'newton', got '" + method + "'");
  if (P0.size() && (P0.rows() != A.rows() || P0.cols() != A.rows()))
    throw InputError("care: key 'P0': expected a " + std::to_string(A.rows()) + " x " +
                     std::to_string(A.rows()) + " matrix");
  Eigen::MatrixXd P;
  GameRiccatiSummary s;
  {
    py::gil_scoped_release release;
    if (method == "newton")
      s = SolveGameRiccatiNewton(p, P0.size() ? P0 : Eigen::MatrixXd::Zero(A.rows(), A.rows()), o,
                                 &P);
    else
      s = SolveGameRiccati(p, o, &P);
  }
  if (s.status == RiccatiStatus::kInvalidInput) throw InputError("care: " + s.message);
  return CareDict(p, s, P);
}

py::dict GammaStar(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B1, const Eigen::MatrixXd& B2,
                   const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R, double relative_tolerance,
                   double gamma_min, double gamma_max, int max_iterations, double hint,
                   const std::map<std::string, double>& tolerances) {
  const GameRiccatiOptions o = Options("gamma_star", tolerances);
  GammaStarOptions go;
  go.relative_tolerance = relative_tolerance;
  go.gamma_min = gamma_min;
  go.gamma_max = gamma_max;
  go.max_iterations = max_iterations;
  std::string error;
  if (!go.IsValid(&error)) throw InputError("gamma_star: " + error);
  const GameRiccatiProblem p0 =
      Problem("gamma_star", A, B1, B2, Q, R, std::numeric_limits<double>::infinity(), o);
  GammaStarResult g;
  GameRiccatiProblem p = p0;
  Eigen::MatrixXd P;
  GameRiccatiSummary s;
  {
    py::gil_scoped_release release;
    g = FindGammaStar(p0, go, o, hint);
    if (g.found) {
      // The solution at gamma*: the admissible end of the bracket (+inf without a B2 term).
      p.gamma = g.gamma_star > 0 ? g.gamma_star : std::numeric_limits<double>::infinity();
      s = SolveGameRiccati(p, o, &P);
    }
  }
  py::dict d;
  d["found"] = g.found;
  d["gamma_star"] = g.gamma_star;
  d["solves"] = g.solves;
  d["message"] = g.message;
  d["solution"] = g.found ? py::object(CareDict(p, s, P)) : py::object(py::none());
  return d;
}

// ---- progress ----

/// A Python callable progress(phase, done, total) fed from the toolkit's threads (total 0:
/// unknown). Calls are serialized, at most one every `kInterval` per phase plus the first of a
/// phase and its last (done == total); each takes the GIL. When the callable raises, it is not
/// called again, the computation runs to its end (it cannot be interrupted from a worker
/// thread) and Rethrow() raises the exception in the caller's thread.
class Progress {
 public:
  explicit Progress(py::object fn) : fn_(std::move(fn)) {}
  bool active() const { return !fn_.is_none(); }
  void operator()(const std::string& phase, long done, long total) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (error_) return;
    const auto now = std::chrono::steady_clock::now();
    const bool due = phase != phase_ || (total > 0 && done >= total) || now - last_ >= kInterval;
    if (!due) return;
    phase_ = phase;
    last_ = now;
    py::gil_scoped_acquire gil;
    try {
      fn_(phase, done, total);
    } catch (py::error_already_set& e) {
      error_ = std::make_unique<py::error_already_set>(std::move(e));
    }
  }
  std::function<void(int, int)> Counts(const std::string& phase) {
    if (!active()) return {};
    return [this, phase](int done, int total) { (*this)(phase, done, total); };
  }
  /// With the GIL held, after the computation.
  void Rethrow() {
    if (error_) {
      py::error_already_set e = std::move(*error_);
      error_.reset();
      throw e;
    }
  }

 private:
  static constexpr std::chrono::milliseconds kInterval{200};
  py::object fn_;
  std::mutex mutex_;
  std::string phase_;
  std::chrono::steady_clock::time_point last_{};
  std::unique_ptr<py::error_already_set> error_;
};

// ---- scenarios ----

/// Runs f() with the GIL released (f touches no Python object) and returns its value.
template <class F>
auto WithoutGil(F&& f) {
  py::gil_scoped_release release;
  return f();
}

/// kind "file": `value` is a path; "text": YAML (or JSON) text named `source` in messages, whose
/// relative plugin paths resolve against base_dir. Then the sections the CLI checks.
Scenario Load(const std::string& kind, const std::string& value, const std::string& source,
              const std::vector<std::string>& sets, const std::string& base_dir) {
  if (kind == "file") return cli::LoadScenarioChecked(value, sets);
  Scenario s = LoadScenarioText(value, source, sets, base_dir);
  cli::CheckKeptSections(s);
  return s;
}

/// A run's arrays: the trajectory rows and the per-sample records.
py::dict RunArrays(const RunResult& r) {
  py::dict d;
  Eigen::MatrixXd traj(r.rows.size(), r.columns.size());
  for (size_t i = 0; i < r.rows.size(); ++i)
    for (size_t k = 0; k < r.columns.size() && k < r.rows[i].size(); ++k) traj(i, k) = r.rows[i][k];
  d["columns"] = r.columns;
  d["trajectory"] = traj;
  const auto vec = [](const std::vector<double>& v) {
    return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(v.data(), v.size()));
  };
  py::dict s;
  s["t"] = vec(r.sample_time);
  s["eta"] = vec(r.eta);
  s["gamma_star"] = vec(r.gamma_star);
  Eigen::VectorXd tx(r.transmitted.size());
  for (size_t i = 0; i < r.transmitted.size(); ++i) tx(i) = r.transmitted[i];
  s["transmitted"] = tx;
  s["candidates"] = Eigen::MatrixXd(r.candidates.transpose());
  s["commands"] = Eigen::MatrixXd(r.commands.transpose());
  if (r.disturbance_estimates.size())
    s["d_hat"] = Eigen::MatrixXd(r.disturbance_estimates.transpose());
  if (!r.input_gain_estimates.empty()) s["theta_hat"] = vec(r.input_gain_estimates);
  if (r.integrator_states.size()) {
    s["integrator_states"] = Eigen::MatrixXd(r.integrator_states.transpose());
    s["integrator_names"] = r.integrator_names;
  }
  d["samples"] = s;
  return d;
}

py::dict Simulate(const std::string& kind, const std::string& value, const std::string& source,
                  const std::vector<std::string>& sets, const std::string& base_dir) {
  struct Out {
    RunResult run;
    nlohmann::json summary;
  };
  const Out o = WithoutGil([&] {
    const Scenario s = Load(kind, value, source, sets, base_dir);
    const BuiltLoop b = cli::BuildLoopOrVerdict(s);
    const RunResult r = RunClosedLoop(b.spec);
    return Out{r, cli::SummaryJson(s, b, r)};
  });
  py::dict d = RunArrays(o.run);
  d["summary"] = Json(o.summary);
  return d;
}

py::dict MonteCarlo(const std::string& kind, const std::string& value, const std::string& source,
                    const std::vector<std::string>& sets, const std::string& base_dir, int runs,
                    double spread, std::uint64_t seed, int threads,
                    const std::vector<std::string>& common_factor, int witness_runs,
                    int witness_evaluations, const std::string& witness_from,
                    py::object progress_fn) {
  Progress progress(std::move(progress_fn));
  MonteCarloOptions mc;
  if (!ParseWitnessFrom(witness_from, &mc.witness.from))
    throw InputError("montecarlo: witness_from: expected last_step, rest or start, got " +
                     witness_from);
  mc.witness_runs = witness_runs;
  mc.witness.max_evaluations = witness_evaluations;
  mc.runs = runs;
  mc.spread = spread;
  mc.seed = seed;
  mc.threads = threads;
  // The command line's ranges (cmd_montecarlo.cc).
  if (runs < 1 || runs > cli::kMaxRuns)
    throw InputError("montecarlo: runs: expected an integer in [1, " +
                     std::to_string(cli::kMaxRuns) + "], got " + std::to_string(runs));
  if (!(spread >= 0 && spread <= 0.999))
    throw InputError("montecarlo: spread: expected a finite number in [0, 0.999], got " +
                     std::to_string(spread));
  if (threads < 0 || threads > cli::kMaxThreads)
    throw InputError("montecarlo: threads: expected an integer in [0, " +
                     std::to_string(cli::kMaxThreads) + "], got " + std::to_string(threads));
  if (witness_runs < 0 || witness_runs > cli::kMaxRuns)
    throw InputError("montecarlo: witness_runs: expected an integer in [0, " +
                     std::to_string(cli::kMaxRuns) + "], got " + std::to_string(witness_runs));
  if (witness_evaluations < 1 || witness_evaluations > 100000)
    throw InputError("montecarlo: witness_evaluations: expected an integer in [1, 100000], got " +
                     std::to_string(witness_evaluations));
  struct Out {
    RunResult nominal;
    std::vector<MonteCarloRun> runs;
    nlohmann::json summary;
    int inputs = 0;
  };
  const Out o = WithoutGil([&] {
    const Scenario s = Load(kind, value, source, sets, base_dir);
    const BuiltLoop b = cli::BuildLoopOrVerdict(s);
    mc.common_factor_groups = cli::CommonFactorGroups(*b.plant, common_factor);
    const RunResult nominal = RunClosedLoop(b.spec);
    cli::RequireMonteCarloMemory(b, nominal, mc);
    std::vector<MonteCarloRun> runs = RunMonteCarlo(b, mc, progress.Counts("runs"));
    CheckHoldableMisses(b, mc, &runs);
    nlohmann::json summary = cli::MonteCarloSummaryJson(s, b, nominal, Summarize(runs), mc);
    return Out{nominal, std::move(runs), std::move(summary), b.plant->num_inputs()};
  });
  progress.Rethrow();
  const std::vector<MonteCarloRun>& all = o.runs;
  py::dict d;
  d["summary"] = Json(o.summary);
  d["nominal"] = RunArrays(o.nominal);
  std::vector<std::string> names;
  if (!all.empty())
    for (const auto& [name, v] : all.front().parameters.values()) names.push_back(name);
  const Eigen::Index n = static_cast<Eigen::Index>(all.size());
  Eigen::MatrixXd par(n, names.size()), trim(n, o.inputs);
  Eigen::VectorXd mse(n), cost(n), tx(n), red(n), tracked(n), infeasible(n), index(n);
  Eigen::VectorXd witness_error(n);
  std::vector<std::uint64_t> seeds;
  std::vector<std::string> status, can_hold, witness;
  py::list trajectories;
  for (Eigen::Index i = 0; i < n; ++i) {
    const MonteCarloRun& r = all[i];
    Eigen::Index k = 0;
    for (const auto& [name, v] : r.parameters.values()) par(i, k++) = v;
    for (Eigen::Index j = 0; j < trim.cols(); ++j)
      trim(i, j) = j < r.trim_input.size() ? r.trim_input(j) : std::nan("");
    index(i) = r.index;
    seeds.push_back(r.seed);
    mse(i) = r.result.mse;
    cost(i) = r.result.cost;
    tx(i) = r.result.transmissions;
    red(i) = r.result.reduction_percent;
    tracked(i) = r.result.tracked_at_end;
    infeasible(i) = static_cast<double>(r.result.infeasible.size());
    status.push_back(ToString(r.result.status));
    can_hold.push_back(ToString(r.can_hold));
    witness.push_back(ToString(r.witness.verdict));
    witness_error(i) = r.witness.witness_error;
    trajectories.append(RunArrays(r.result)["trajectory"]);
  }
  py::dict t;
  t["run"] = index;
  t["seed"] = seeds;
  t["parameter_names"] = names;
  t["parameters"] = par;
  t["mse"] = mse;
  t["cost"] = cost;
  t["transmissions"] = tx;
  t["reduction_percent"] = red;
  t["tracked"] = tracked;
  t["infeasible_samples"] = infeasible;
  t["status"] = status;
  t["can_hold"] = can_hold;
  t["trim_input"] = trim;
  t["witness"] = witness;
  t["witness_error"] = witness_error;
  d["runs"] = t;
  d["trajectories"] = trajectories;
  d["columns"] = all.empty() ? std::vector<std::string>{} : all.front().result.columns;
  return d;
}

py::dict Tune(const std::string& kind, const std::string& value, const std::string& source,
              const std::vector<std::string>& sets, const std::string& base_dir, int threads,
              py::object progress_fn) {
  Progress progress(std::move(progress_fn));
  if (threads < -1 || threads > cli::kMaxThreads)
    throw InputError("tune: threads: expected an integer in [0, " +
                     std::to_string(cli::kMaxThreads) + "], got " + std::to_string(threads));
  struct Out {
    TuneResult result;
    nlohmann::json summary;
  };
  const Out o = WithoutGil([&] {
    const Scenario s = Load(kind, value, source, sets, base_dir);
    // As cmd_tune.cc: a tune: section is required; a failed base design is a verdict.
    if (!s.resolved["tune"])
      throw InputError(s.source +
                       ": key 'tune': is required: expected a mapping naming the "
                       "searched parameters (docs/tuning.md)");
    const TuneSpec spec = ParseTuneSpec(s.resolved["tune"], s.source);
    TuneOptions opt;
    opt.threads = threads;
    if (progress.active())
      opt.progress = [&progress](const TuneProgress& t) {
        progress(t.phase + " evaluations", t.evaluations, t.planned);
      };
    TuneResult r;
    try {
      if (spec.robust_plants > 0) opt.plants = RobustPlants(BuildLoop(s), spec);
      r = etsdre::Tune(s, spec, opt);
    } catch (const ScenarioError&) {
      throw;
    } catch (const std::runtime_error& e) {
      throw VerdictError(s.source + ": " + e.what());
    }
    nlohmann::json summary = cli::TuneJson(s, spec, r);
    return Out{std::move(r), std::move(summary)};
  });
  progress.Rethrow();
  py::dict d;
  d["summary"] = Json(o.summary);
  py::list yaml;
  for (const TunePoint& p : o.result.front) yaml.append(p.yaml);
  d["front_yaml"] = yaml;
  return d;
}

py::dict Roa(const std::string& kind, const std::string& value, const std::string& source,
             const std::vector<std::string>& sets, const std::string& base_dir,
             py::object progress_fn) {
  Progress progress(std::move(progress_fn));
  struct Out {
    std::vector<std::string> names;
    RoaReport report;
    nlohmann::json summary;
  };
  const Out o = WithoutGil([&] {
    const Scenario s = Load(kind, value, source, sets, base_dir);
    // As cmd_roa.cc: bad problem input exits 2, a failed construction or run is a verdict.
    RoaProblem p;
    RoaReport r;
    try {
      p = BuildRoaProblem(s);
    } catch (const ScenarioError&) {
      throw;
    } catch (const std::invalid_argument& e) {
      throw InputError(s.source + ": " + e.what());
    } catch (const std::runtime_error& e) {
      throw VerdictError(e.what());
    }
    try {
      CertificateProgress certificate;
      std::function<void(const LevelSetResult&)> on_level;
      if (progress.active()) {
        progress("level set", 0, 1);
        on_level = [&progress](const LevelSetResult&) { progress("level set", 1, 1); };
        certificate = [&progress](double, long boxes) { progress("certificate", boxes, 0); };
      }
      r = RunRoa(p, progress.Counts("validation runs"), certificate, on_level);
    } catch (const std::invalid_argument& e) {
      throw InputError(s.source + ": " + e.what());
    } catch (const std::runtime_error& e) {
      throw VerdictError(s.source + ": " + e.what());
    }
    nlohmann::json summary = cli::RoaJson(p, r);
    return Out{p.names, std::move(r), std::move(summary)};
  });
  progress.Rethrow();
  const RoaReport& r = o.report;
  const auto rows = [](const std::vector<Eigen::VectorXd>& v, Eigen::Index n) {
    Eigen::MatrixXd M(v.size(), n);
    for (size_t i = 0; i < v.size(); ++i) M.row(i) = v[i].transpose();
    return M;
  };
  const Eigen::Index n = static_cast<Eigen::Index>(o.names.size());
  py::dict d;
  d["summary"] = Json(o.summary);
  d["coordinates"] = o.names;
  d["samples"] = rows(r.validation.final_states, n);
  Eigen::VectorXd conv(r.validation.final_converged.size());
  for (size_t i = 0; i < r.validation.final_converged.size(); ++i)
    conv(i) = r.validation.final_converged[i];
  d["converged"] = conv;
  d["failures"] = rows(r.validation.failures, n);
  d["boundary"] = rows(r.boundary.points, n);
  return d;
}

}  // namespace
}  // namespace etsdre::python

PYBIND11_MODULE(_etsdre, m) {
  using namespace etsdre::python;
  m.doc() = "The compiled part of etsdre (use the etsdre package; docs/python.md)";
  m.attr("__version__") = ETSDRE_VERSION;
  // The exception classes live in etsdre/_errors.py (imported before this module).
  const py::module_ errors = py::module_::import("etsdre._errors");
  // Kept for the life of the process (never destroyed after the interpreter).
  static const py::handle input_error = py::object(errors.attr("InputError")).release();
  static const py::handle numerical_error = py::object(errors.attr("NumericalError")).release();
  py::register_exception_translator([](std::exception_ptr e) {
    try {
      if (e) std::rethrow_exception(e);
    } catch (const etsdre::cli::VerdictError& x) {
      PyErr_SetString(numerical_error.ptr(), x.what());
    } catch (const etsdre::cli::InputError& x) {
      PyErr_SetString(input_error.ptr(), x.what());
    } catch (const std::invalid_argument& x) {  // ScenarioError and the libraries' bad input
      PyErr_SetString(input_error.ptr(), x.what());
    }
  });
  using namespace py::literals;
  m.def("care", &Care, "A"_a, "B1"_a, "B2"_a, "Q"_a, "R"_a, "gamma"_a, "method"_a, "P0"_a,
        "tolerances"_a);
  m.def("gamma_star", &GammaStar, "A"_a, "B1"_a, "B2"_a, "Q"_a, "R"_a, "relative_tolerance"_a,
        "gamma_min"_a, "gamma_max"_a, "max_iterations"_a, "hint"_a, "tolerances"_a);
  m.def("simulate", &Simulate, "kind"_a, "value"_a, "source"_a, "sets"_a, "base_dir"_a);
  m.def("montecarlo", &MonteCarlo, "kind"_a, "value"_a, "source"_a, "sets"_a, "base_dir"_a,
        "runs"_a, "spread"_a, "seed"_a, "threads"_a, "common_factor"_a, "witness_runs"_a,
        "witness_evaluations"_a, "witness_from"_a, "progress"_a);
  m.def("tune", &Tune, "kind"_a, "value"_a, "source"_a, "sets"_a, "base_dir"_a, "threads"_a,
        "progress"_a);
  m.def("roa", &Roa, "kind"_a, "value"_a, "source"_a, "sets"_a, "base_dir"_a, "progress"_a);
}
