#include "reproduce.h"

#include <cmath>
#include <future>
#include <iterator>
#include <sstream>
#include <stdexcept>

#include "etsdre/synthesis/common/parallel.h"
#include "etsdre/synthesis/control/tracking_form.h"

namespace etsdre::paper {
namespace {

// The experiment's own settings (not the paper's numbers, which are in paper_values.yaml).
// Extra gammas checked at X(0) beside the printed one, and the periodic gamma sweep.
constexpr double kCheckedGammas[] = {2.0, 5.0};
const char* const kSweepGammas[] = {"5.5", "6", "7", "8", "10", "15", "20", "50", "inf"};
// Fig. 6: parameters drawn uniformly in [(1 - spread) p, (1 + spread) p].
constexpr double kMonteCarloSpread = 0.5;
// Settled windows before each step of the Table III reference.
constexpr double kSteadyWindows[][2] = {{10, 15}, {25, 30}, {40, 45}};
// A time t counts in [a, b) when a <= t + slack < b, so that a grid time one rounding below a
// window edge (i T summed in floating point) falls where it is meant (as
// scripts/settled_windows.py).
constexpr double kWindowSlack = 1e-9;

/// BuildLoop, with the scenario named in a numerical failure.
BuiltLoop BuildNamed(const Scenario& s) {
  try {
    return BuildLoop(s);
  } catch (const ScenarioError&) {
    throw;
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(s.source + ": " + e.what());
  }
}

/// What to run for one design.
struct Job {
  std::filesystem::path file;
  std::vector<std::string> sets;
  std::string name, folder;
  double sigma = 0;
  bool periodic = false;
};

DesignRun Run(const Job& job) {
  DesignRun n;
  n.name = job.name;
  n.folder = job.folder;
  n.sigma = job.sigma;
  n.periodic = job.periodic;
  n.scenario = LoadScenario(job.file.string(), job.sets);
  n.loop = BuildNamed(n.scenario);
  n.result = RunClosedLoop(n.loop.spec);
  return n;
}

std::string SigmaText(double sigma) {
  std::ostringstream os;
  os << sigma;
  return os.str();
}

/// The Table III designs (one per printed sigma, then the periodic baseline) and Fig. 7.
std::vector<Job> DesignJobs(const ReproduceOptions& o, const PaperValues& paper) {
  std::vector<Job> jobs;
  for (const PaperTable3Row& row : paper.table3) {
    const std::string s = SigmaText(row.sigma);
    jobs.push_back({o.paper_scenario,
                    {"controller.sigma=" + s},
                    "sigma = " + s,
                    "table3/sigma_" + s,
                    row.sigma,
                    false});
  }
  jobs.push_back({o.paper_scenario,
                  {"controller.trigger=periodic", "controller.report_gamma_star=true"},
                  std::string(Table3::kPeriodic),
                  "table3/periodic",
                  0,
                  true});
  jobs.push_back({o.fig7_scenario, {}, "Fig. 7", "fig7", 0.35, false});
  return jobs;
}

/// Whether ReproduceOptions names the "Beyond the paper" scenarios.
bool HasBeyond(const ReproduceOptions& o) {
  return !o.generator_scenario.empty() || !o.packet_scenario.empty() ||
         !o.generator_settled_scenario.empty() || !o.offset_free_scenario.empty() ||
         !o.fig7_packet_scenario.empty();
}

/// The "Beyond the paper" designs (BeyondThePaper::rows order), then the Fig. 7 periodic
/// baseline.
std::vector<Job> BeyondJobs(const ReproduceOptions& o) {
  const auto need = [](const std::filesystem::path& p, const char* what) {
    if (p.empty())
      throw std::invalid_argument(std::string("ReproduceOptions: ") + what +
                                  " is empty while other Beyond-the-paper scenarios are set");
    return p;
  };
  return {
      {need(o.generator_scenario, "generator_scenario"),
       {},
       std::string(BeyondThePaper::kGenerator),
       "beyond/generator"},
      {need(o.packet_scenario, "packet_scenario"),
       {},
       std::string(BeyondThePaper::kPacket),
       "beyond/packet"},
      {need(o.generator_settled_scenario, "generator_settled_scenario"),
       {},
       std::string(BeyondThePaper::kSettled),
       "beyond/generator_settled"},
      {need(o.offset_free_scenario, "offset_free_scenario"),
       {},
       std::string(BeyondThePaper::kZoh),
       "beyond/offset_free_zoh"},
      {need(o.fig7_packet_scenario, "fig7_packet_scenario"),
       {},
       std::string(BeyondThePaper::kFig7Packet),
       "beyond/fig7_packet"},
      {o.fig7_scenario,
       {"controller.trigger=periodic"},
       "Fig. 7 periodic",
       "beyond/fig7_periodic",
       0,
       true},
  };
}

/// The zero-order-hold bound of the offset-free zoh design at its last set-point.
LoopHoldAnalysis ZohBound(const ReproduceOptions& o) {
  const Scenario s = LoadScenario(o.offset_free_scenario.string(), {});
  const BuiltLoop b = BuildNamed(s);
  const std::vector<int> tracked = b.spec.reference.TrackedStates();
  if (tracked.size() != 1)
    throw std::runtime_error(s.source + ": the zoh bound needs exactly one tracked state");
  const double set_point = b.spec.reference.OutputAt(tracked[0], b.spec.simulation.t_final);
  try {
    return AnalyzeLoopHold(b.spec, set_point, {});
  } catch (const ScenarioError&) {
    throw;
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(s.source + ": zoh bound: " + e.what());
  }
}

BeyondThePaper CollectBeyond(std::vector<DesignRun> runs, LoopHoldAnalysis bound, const Table3& t) {
  BeyondThePaper b;
  b.fig7_periodic = std::move(runs.back());
  runs.pop_back();
  b.zoh_bound = std::move(bound);
  const auto windows = PaperSettledWindows();
  b.periodic_settled = ComputeSettledWindows(t.Periodic().result, windows);
  for (DesignRun& d : runs) {
    BeyondRow row;
    const bool fig7 = d.name == BeyondThePaper::kFig7Packet;
    const DesignRun& periodic = fig7 ? b.fig7_periodic : t.Periodic();
    row.hold = ToString(d.loop.spec.controller.hold);
    row.cost_periodic = periodic.result.cost;
    row.samples_periodic = periodic.result.messages();
    if (!fig7) row.settled = ComputeSettledWindows(d.result, windows);
    row.run = std::move(d);
    b.rows.push_back(std::move(row));
  }
  return b;
}

// Equation (8) at X(0) in the paper's own coordinates (25): X = [x; z_d; u] in R^9 with the
// 4-dimensional z_d = [0, 0, beta, 0], Qtilde = Q c c^T, c = e3 - e7, solved by the robust
// (Hamiltonian Schur) path on the full matrix, as a reader of the paper would.
GameRiccatiProblem PaperCoordinatesProblem(const BuiltLoop& b) {
  const Model& m = *b.design;
  const int n = m.num_states();
  const LoopSpec& L = b.spec;
  Eigen::MatrixXd F = Eigen::MatrixXd::Zero(n, n), Fk(n, n), b1(n, 1), b2(n, 2);
  for (int k = 0; k < m.num_factorizations(); ++k)
    if (L.sdc_weights[k] > 0) {
      m.Sdc(k, L.x0, Fk);
      F += L.sdc_weights[k] * Fk;
    }
  m.InputMatrix(L.x0, b1);
  m.DisturbanceMatrix(L.x0, b2);
  const double u0 = L.u0(0);
  const InputBound bound = m.input_bounds()[0];
  const double S = std::abs(u0) > 0 ? Saturate(u0, bound) / u0 : 1.0;
  const int N = 2 * n + 1;  // x (4), z_d (4), u (1)
  GameRiccatiProblem p;
  p.A = -L.alpha * Eigen::MatrixXd::Identity(N, N);
  p.A.topLeftCorner(n, n) += F;
  p.A.block(0, 2 * n, n, 1) = S * b1;
  p.B1 = Eigen::MatrixXd::Zero(N, 1);
  p.B1(N - 1, 0) = 1.0;
  p.B2 = Eigen::MatrixXd::Zero(N, 2);
  p.B2.topRows(n) = b2;
  Eigen::VectorXd c = Eigen::VectorXd::Zero(N);
  c(2) = 1.0;
  c(n + 2) = -1.0;
  const double Qz = L.Qa(2, 2);
  p.Q = Qz * c * c.transpose();
  p.R = L.R;
  return p;
}

std::vector<PaperCoordinatesCheck> CheckPaperCoordinates(const BuiltLoop& b,
                                                         const std::vector<double>& gammas) {
  GameRiccatiProblem p = PaperCoordinatesProblem(b);
  std::vector<PaperCoordinatesCheck> out;
  for (double g : gammas) {
    p.gamma = g;
    Eigen::MatrixXd P;
    GameRiccatiOptions o = b.spec.controller.riccati;
    out.push_back({g, SolveGameRiccati(p, o, &P)});
  }
  return out;
}

/// The printed gamma, the extra ones, and gamma* on either side when it exists, then the one used.
std::vector<double> CheckedGammas(const PaperValues& paper, const BuiltLoop& base) {
  std::vector<double> gammas = {paper.gamma};
  gammas.insert(gammas.end(), std::begin(kCheckedGammas), std::end(kCheckedGammas));
  const double gstar0 = base.gamma_star_initial;
  if (std::isfinite(gstar0)) {
    gammas.push_back(gstar0 * 0.999);
    gammas.push_back(gstar0 * 1.001);
  }
  gammas.push_back(base.gamma);
  return gammas;
}

/// The periodic baseline at each fixed gamma of kSweepGammas.
std::vector<GammaSweepRow> GammaSweep(const ReproduceOptions& o) {
  const int n = static_cast<int>(std::size(kSweepGammas));
  std::vector<GammaSweepRow> rows(n);
  ParallelFor(n, o.threads, [&](int i) {
    const std::string g = kSweepGammas[i];
    const Job job{o.paper_scenario,
                  {"controller.trigger=periodic", "controller.gamma=" + g,
                   "controller.on_infeasible=hold", "simulation.output_dt=0"},
                  "gamma = " + g,
                  ""};
    const DesignRun r = Run(job);
    rows[i] = {g,
               r.result.status,
               r.result.cost,
               r.result.mse,
               r.MaxFinDegrees(),
               r.result.infeasible.size()};
  });
  return rows;
}

GammaFinding FindGamma(const ReproduceOptions& o, const PaperValues& paper, const Table3& t) {
  const BuiltLoop& base = t.Base().loop;
  GammaFinding g;
  g.gamma_star_initial = base.gamma_star_initial;
  g.gamma_star_max = t.Periodic().result.gamma_star_max;
  g.gamma_used = base.gamma;
  g.gamma_margin = base.spec.controller.gamma_margin;
  g.paper_coordinates = CheckPaperCoordinates(base, CheckedGammas(paper, base));
  g.sweep = GammaSweep(o);
  return g;
}

MonteCarloStudy RunStudy(const BuiltLoop& base, const MonteCarloOptions& mo,
                         const std::string& stage, const ReproduceProgressFn& progress) {
  MonteCarloStudy s;
  s.options = mo;
  std::function<void(int, int)> cb;
  if (progress) cb = [&](int done, int total) { progress({stage, done, total}); };
  s.runs = RunMonteCarlo(base, mo, cb);
  s.summary = Summarize(s.runs);
  return s;
}

SteadyWindows CountSteadyWindows(const RunResult& r) {
  SteadyWindows w;
  for (size_t i = 0; i < r.sample_time.size(); ++i) {
    const double t = r.sample_time[i];
    for (const auto& win : kSteadyWindows)
      if (t >= win[0] && t < win[1]) {
        ++w.samples;
        w.transmitted += r.transmitted[i];
      }
  }
  return w;
}

}  // namespace

double DesignRun::MaxFinDegrees() const {
  return result.max_abs_input.empty() ? NAN : result.max_abs_input[0] * 180 / M_PI;
}

std::vector<std::pair<double, double>> PaperSettledWindows() {
  std::vector<std::pair<double, double>> w;
  for (const auto& win : kSteadyWindows) w.emplace_back(win[0], win[1]);
  return w;
}

SettledWindows ComputeSettledWindows(const RunResult& r,
                                     const std::vector<std::pair<double, double>>& windows) {
  // Column pairs (S, ref_S) of the trajectory, as scripts/settled_windows.py pairs them.
  std::vector<std::pair<size_t, size_t>> pairs;
  for (size_t j = 0; j < r.columns.size(); ++j) {
    const std::string& c = r.columns[j];
    if (c.rfind("ref_", 0) != 0) continue;
    for (size_t k = 0; k < r.columns.size(); ++k)
      if (r.columns[k] == c.substr(4)) pairs.emplace_back(k, j);
  }
  const auto inside = [&](double t) {
    for (const auto& [a, b] : windows)
      if (t >= a && t < b) return true;
    return false;
  };
  SettledWindows s;
  double sum = 0;
  for (const std::vector<double>& row : r.rows)
    if (!row.empty() && inside(row[0] + kWindowSlack))
      for (const auto& [k, j] : pairs) {
        sum += std::abs(row[k] - row[j]);
        ++s.rows;
      }
  s.mean_abs_error = s.rows ? sum / s.rows : NAN;
  for (size_t i = 0; i < r.sample_time.size(); ++i)
    if (inside(r.sample_time[i] + kWindowSlack)) {
      ++s.samples;
      s.transmitted += r.transmitted[i];
    }
  return s;
}

const BeyondRow& BeyondThePaper::Row(std::string_view name) const {
  for (const BeyondRow& r : rows)
    if (r.run.name == name) return r;
  throw std::out_of_range("Beyond the paper has no row '" + std::string(name) + "'");
}

const DesignRun& Table3::Row(std::string_view name) const {
  for (const DesignRun& r : rows)
    if (r.name == name) return r;
  throw std::out_of_range("Table III has no row '" + std::string(name) + "'");
}

PaperReproduction ReproducePaper(const ReproduceOptions& o, const ReproduceProgressFn& progress) {
  auto report = [&](const std::string& stage) {
    if (progress) progress({stage, 1, 1});
  };
  PaperReproduction out;
  out.paper = LoadPaperValues(o.paper_values);

  // Table III, Fig. 7 and "Beyond the paper": independent runs, on all cores. The zoh bound
  // (the longest single task) runs beside this batch and the studies below, on a thread of its
  // own unless one worker is asked for.
  std::vector<Job> jobs = DesignJobs(o, out.paper);
  const int paper_jobs = static_cast<int>(jobs.size());
  const bool beyond = HasBeyond(o);
  std::future<LoopHoldAnalysis> bound;
  if (beyond) {
    for (Job& j : BeyondJobs(o)) jobs.push_back(std::move(j));
    bound = std::async(o.threads == 1 ? std::launch::deferred : std::launch::async,
                       [&o] { return ZohBound(o); });
  }
  std::vector<DesignRun> runs(jobs.size());
  ParallelFor(static_cast<int>(jobs.size()), o.threads, [&](int i) { runs[i] = Run(jobs[i]); });
  std::vector<DesignRun> beyond_runs(std::make_move_iterator(runs.begin() + paper_jobs),
                                     std::make_move_iterator(runs.end()));
  runs.resize(paper_jobs);
  out.fig7 = std::move(runs.back());
  runs.pop_back();
  out.table3.rows = std::move(runs);
  report(beyond ? "Table III, Fig. 7 and beyond the paper" : "Table III and Fig. 7");

  out.gamma = FindGamma(o, out.paper, out.table3);
  report("gamma finding");

  const BuiltLoop& base = out.table3.Base().loop;
  MonteCarloOptions mo;
  mo.runs = o.runs;
  mo.spread = kMonteCarloSpread;
  mo.seed = o.seed;
  mo.threads = o.threads;
  out.fig6 = RunStudy(base, mo, "Monte Carlo", progress);
  // The same draws with weight and buoyancy sharing one factor (net buoyancy keeps its sign
  // and scale): the reading under which Fig. 6's "all runs track" can hold.
  mo.common_factor_groups = {{"W", "B0"}};
  out.fig6_coupled = RunStudy(base, mo, "Monte Carlo (W, B0 coupled)", progress);
  report("Fig. 6");

  out.steady = CountSteadyWindows(out.table3.Base().result);
  if (beyond) out.beyond = CollectBeyond(std::move(beyond_runs), bound.get(), out.table3);
  return out;
}

}  // namespace etsdre::paper
