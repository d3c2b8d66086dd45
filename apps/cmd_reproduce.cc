// `etsdre reproduce-paper --out DIR`: every table and figure of the paper, plus report.md.
//
// Runs the shipped scenarios (scenarios/rov-paper.yaml, rov-fig7.yaml) through the library:
//   gamma/      the gamma finding: (8) at X(0) in the paper's own 9-state coordinates for the
//               printed gamma = 1 and for 2 and 5, gamma*(X0), gamma* along a run, a gamma sweep
//   table3/     sigma = 1, 0.9, 0.5, 0.35 and the periodic SDRE baseline, one run folder each
//   fig3_depth.png, fig4_fin.png, fig5_eta.png   (from the table3 runs)
//   fig6/       the Monte Carlo (100 seeded plants, +-50 %, sigma = 0.35, both cores)
//   fig7/       steps and damped sinusoids
//   report.md   every number the paper states beside ours, with the reading and deviations
#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "cli_common.h"
#include "gnuplot.h"
#include "etsdre/synthesis/riccati/game_riccati.h"
#include "etsdre/synthesis/riccati/gamma_star.h"
#include "etsdre/synthesis/common/parallel.h"
#include "etsdre/synthesis/control/tracking_form.h"
#include "etsdre/verify/montecarlo/monte_carlo.h"
#include "etsdre/version.h"
#include "montecarlo_output.h"
#include "run_output.h"

namespace etsdre::cli {
namespace {

std::string Fixed(double v, int digits) {
  if (!std::isfinite(v)) return "n/a";
  std::ostringstream os;
  os << std::fixed << std::setprecision(digits) << v;
  return os.str();
}

struct NamedRun {
  std::string label, folder;
  double sigma = 0;
  bool periodic = false;
  Scenario scenario;
  BuiltLoop loop;
  RunResult result;
};

NamedRun RunScenario(const std::filesystem::path& file, const std::vector<std::string>& sets,
                     const std::string& label, const std::filesystem::path& dir) {
  NamedRun n;
  n.label = label;
  n.folder = dir.filename().string();
  n.scenario = LoadScenario(file.string(), sets);
  n.loop = BuildLoopOrVerdict(n.scenario);
  n.result = RunClosedLoop(n.loop.spec);
  std::filesystem::create_directories(dir);
  std::string err;
  if (!WriteRunOutputs(dir, n.scenario, n.loop, n.result, &err))
    std::cerr << "etsdre: warning: " << err << "\n";
  return n;
}

// Equation (8) at X(0) in the paper's own coordinates (25): X = [x; z_d; u] in R^9 with the
// 4-dimensional z_d = [0, 0, beta, 0], Qtilde = Q c c^T, c = e3 - e7, solved by the robust
// (Hamiltonian Schur) path on the full matrix, as a reader of the paper would.
struct PaperCheck {
  double gamma;
  GameRiccatiSummary summary;
};

std::vector<PaperCheck> PaperCoordinatesCheck(const BuiltLoop& b,
                                              const std::vector<double>& gammas) {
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
  std::vector<PaperCheck> out;
  for (double g : gammas) {
    p.gamma = g;
    Eigen::MatrixXd P;
    GameRiccatiOptions o = L.controller.riccati;
    out.push_back({g, SolveGameRiccati(p, o, &P)});
  }
  return out;
}

std::string TrajectoryColumn(const RunResult& r, const std::string& name) {
  for (size_t i = 0; i < r.columns.size(); ++i)
    if (r.columns[i] == name) return std::to_string(i + 1);
  return "0";
}

}  // namespace

Action RegisterReproduce(CLI::App& app) {
  auto* sub = app.add_subcommand("reproduce-paper",
                                 "Every table and figure of the paper (ROV depth control) with a "
                                 "report comparing each number");
  struct Opts {
    std::string out;
    int runs = 100;
    std::uint64_t seed = 2019;
    int threads = 0;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("--out", o->out, "Output folder (default ./etsdre-out/reproduce-paper-<time>/)");
  sub->add_option("--runs", o->runs, "Monte Carlo runs for Fig. 6")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub->add_option("--seed", o->seed, "Monte Carlo base seed")->capture_default_str();
  sub->add_option("--threads", o->threads, "Worker threads (0: all cores)")->capture_default_str();
  return [o]() -> int {
    const auto t_start = std::chrono::steady_clock::now();
    auto elapsed = [&] {
      std::ostringstream os;
      os << " ("
         << Fixed(std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count(),
                  2)
         << " s)";
      return os.str();
    };
    const auto dir = ResolveOutDir(o->out, "reproduce-paper");
    const auto paper = FindDataFile("scenarios/rov-paper.yaml");
    const auto fig7 = FindDataFile("scenarios/rov-fig7.yaml");
    std::cerr << "reproduce-paper: writing into " << dir.string() << "\n";

    // ---- Table III and Figs. 3-5 ----
    // The four sigma designs, the periodic baseline and Fig. 7: independent runs, on all cores.
    struct Job {
      std::filesystem::path file;
      std::vector<std::string> sets;
      std::string label, folder;
      double sigma;
      bool periodic;
    };
    std::vector<Job> jobs;
    for (double sigma : {1.0, 0.9, 0.5, 0.35}) {
      std::ostringstream lab;
      lab << sigma;
      jobs.push_back({paper,
                      {"controller.sigma=" + lab.str()},
                      "sigma = " + lab.str(),
                      "table3/sigma_" + lab.str(),
                      sigma,
                      false});
    }
    jobs.push_back({paper,
                    {"controller.trigger=periodic", "controller.report_gamma_star=true"},
                    "periodic SDRE",
                    "table3/periodic",
                    0,
                    true});
    jobs.push_back({fig7, {}, "Fig. 7", "fig7", 0.35, false});
    std::vector<NamedRun> runs(jobs.size());
    std::filesystem::create_directories(dir / "table3");  // the shared parent, before the workers
    ParallelFor(static_cast<int>(jobs.size()), o->threads, [&](int i) {
      runs[i] = RunScenario(jobs[i].file, jobs[i].sets, jobs[i].label, dir / jobs[i].folder);
      runs[i].sigma = jobs[i].sigma;
      runs[i].periodic = jobs[i].periodic;
    });
    NamedRun f7 = std::move(runs.back());
    runs.pop_back();
    std::vector<NamedRun> table = std::move(runs);
    std::cerr << "reproduce-paper: Table III and Fig. 7 done" << elapsed() << "\n";
    const NamedRun& periodic = table.back();
    const BuiltLoop& base = table[3].loop;  // sigma = 0.35

    // ---- the gamma finding ----
    std::filesystem::create_directories(dir / "gamma");
    const double gstar0 = base.gamma_star_initial;
    std::vector<double> gammas = {1.0, 2.0, 5.0};
    if (std::isfinite(gstar0)) {
      gammas.push_back(gstar0 * 0.999);
      gammas.push_back(gstar0 * 1.001);
    }
    gammas.push_back(base.gamma);
    const auto checks = PaperCoordinatesCheck(base, gammas);
    std::ostringstream gcsv;
    gcsv << "gamma,status,min_eig_P,max_real_closed_loop,residual_rel,message\n";
    for (const auto& c : checks)
      gcsv << Csv(c.gamma) << "," << ToString(c.summary.status) << "," << Csv(c.summary.min_eig_P)
           << "," << Csv(c.summary.max_real_closed_loop) << "," << Csv(c.summary.residual_rel)
           << ",\"" << c.summary.message << "\"\n";
    WriteFileAtomic(dir / "gamma" / "paper_coordinates_x0.csv", gcsv.str());
    // A gamma sweep of the periodic baseline: cost against gamma, with fixed gamma per run.
    std::vector<std::string> sweep_g = {"5.5", "6", "7", "8", "10", "15", "20", "50", "inf"};
    std::ostringstream sweep;
    sweep << "gamma,status,cost,mse,max_abs_fin_deg,infeasible_samples\n";
    struct SweepRow {
      std::string g, status;
      double cost, mse, fin;
      size_t inf;
    };
    std::vector<SweepRow> sweep_rows;
    sweep_rows.resize(sweep_g.size());
    ParallelFor(static_cast<int>(sweep_g.size()), o->threads, [&](int i) {
      const std::string& g = sweep_g[i];
      const Scenario s =
          LoadScenario(paper.string(), {"controller.trigger=periodic", "controller.gamma=" + g,
                                        "controller.on_infeasible=hold", "simulation.output_dt=0"});
      const BuiltLoop b = BuildLoopOrVerdict(s);
      const RunResult r = RunClosedLoop(b.spec);
      const double fin = r.max_abs_input.empty() ? NAN : r.max_abs_input[0] * 180 / M_PI;
      sweep_rows[i] = {g, ToString(r.status), r.cost, r.mse, fin, r.infeasible.size()};
    });
    for (const auto& w : sweep_rows)
      sweep << w.g << "," << w.status << "," << Csv(w.cost) << "," << Csv(w.mse) << ","
            << Csv(w.fin) << "," << w.inf << "\n";
    WriteFileAtomic(dir / "gamma" / "gamma_sweep.csv", sweep.str());
    std::cerr << "reproduce-paper: gamma finding done" << elapsed() << "\n";

    // ---- Figs. 3-5 from the Table III runs ----
    {
      const RunResult& r1 = table[0].result;
      const std::string tz = TrajectoryColumn(r1, "z"), tref = TrajectoryColumn(r1, "ref_z"),
                        tfin = TrajectoryColumn(r1, "applied_fin_angle");
      const std::string head =
          "set terminal pngcairo size 900,500 enhanced font 'Sans,10'\n"
          "set datafile separator ','\nset grid\nset key outside right top\n"
          "set xlabel 't [s]'\n";
      std::ostringstream f3;
      f3 << head
         << "set output 'fig3_depth.png'\nset title 'Fig. 3: ROV depth and its desired "
            "trajectory'\n"
         << "set ylabel 'depth z [m]'\n"
         << "plot 'table3/sigma_1/trajectory.csv' using 1:" << tz
         << " skip 1 with lines lw 2 title 'sigma = 1', "
         << "'table3/sigma_0.35/trajectory.csv' using 1:" << tz
         << " skip 1 with lines lw 2 title 'sigma = 0.35', "
         << "'table3/periodic/trajectory.csv' using 1:" << tz
         << " skip 1 with lines lw 2 dt 3 lc rgb 'gray40' title 'periodic', "
         << "'table3/sigma_1/trajectory.csv' using 1:" << tref
         << " skip 1 with lines dt 2 lw 2 lc rgb 'black' title 'reference'\n";
      std::string err;
      if (!RunGnuplot(dir, "fig3_depth", f3.str(), &err))
        std::cerr << "etsdre: warning: " << err << "\n";
      std::ostringstream f4;
      f4 << head
         << "set output 'fig4_fin.png'\nset title 'Fig. 4: fin angle sat(u)'\nset ylabel 'fin "
            "angle [deg]'\n"
         << "set yrange [-50:50]\n"
         << "plot 'table3/sigma_1/trajectory.csv' using 1:($" << tfin
         << "*180/pi) skip 1 with lines lw 2 title 'sigma = 1', "
         << "'table3/sigma_0.35/trajectory.csv' using 1:($" << tfin
         << "*180/pi) skip 1 with lines lw 2 title 'sigma = 0.35', "
         << "45 with lines dt 2 lc rgb 'black' title '+-45 deg', -45 with lines dt 2 lc rgb "
            "'black' notitle\n";
      if (!RunGnuplot(dir, "fig4_fin", f4.str(), &err))
        std::cerr << "etsdre: warning: " << err << "\n";
      std::ostringstream f5;
      f5 << head
         << "set output 'fig5_eta.png'\nset title 'Fig. 5: triggering condition eta (11), sigma = "
            "0.35; transmissions marked'\n"
         << "set ylabel 'eta'\nset yrange [-0.5:0.5]\n"
         << "plot 'table3/sigma_0.35/samples.csv' using 1:2 skip 1 with impulses lw 1 title "
            "'eta(iT)', "
         << "'' using 1:($3 > 0 ? $2 : 1/0) skip 1 with points pt 7 ps 0.6 lc rgb 'red' title "
            "'transmitted (eta >= 0)'\n";
      if (!RunGnuplot(dir, "fig5_eta", f5.str(), &err))
        std::cerr << "etsdre: warning: " << err << "\n";
    }

    // ---- Fig. 7 ----

    // ---- Fig. 6 Monte Carlo ----
    MonteCarloOptions mo;
    mo.runs = o->runs;
    mo.spread = 0.5;
    mo.seed = o->seed;
    mo.threads = o->threads;
    const auto mc = RunMonteCarlo(base, mo, TerminalProgress("reproduce-paper: Monte Carlo"));
    std::filesystem::create_directories(dir / "fig6");
    std::string mc_err;
    const MonteCarloSummary ms = WriteMonteCarloOutputs(dir / "fig6", table[3].scenario, base,
                                                        table[3].result, mc, mo, &mc_err);
    if (!mc_err.empty()) std::cerr << "etsdre: warning: " << mc_err << "\n";
    // The same draws with weight and buoyancy sharing one factor (net buoyancy keeps its sign
    // and scale): the reading under which Fig. 6's "all runs track" can hold.
    MonteCarloOptions mo2 = mo;
    mo2.common_factor_groups = {{"W", "B0"}};
    const auto mc2 =
        RunMonteCarlo(base, mo2, TerminalProgress("reproduce-paper: Monte Carlo (W, B0 coupled)"));
    std::filesystem::create_directories(dir / "fig6_coupled");
    const MonteCarloSummary ms2 = WriteMonteCarloOutputs(dir / "fig6_coupled", table[3].scenario,
                                                         base, table[3].result, mc2, mo2, &mc_err);
    std::cerr << "reproduce-paper: Fig. 6 done" << elapsed() << "\n";

    // ---- Table III files ----
    const double paper_red[] = {0, 70, 74.4, 76};
    const double paper_J[] = {32.16, 35.49, 37.16, 38.54};
    std::ostringstream t3;
    t3 << "design,sigma,samples,transmissions,reduction_percent,cost,cost_u,mse,max_abs_fin_deg,"
          "infeasible_samples,status,paper_reduction_percent,paper_cost\n";
    for (size_t i = 0; i < table.size(); ++i) {
      const RunResult& r = table[i].result;
      t3 << (table[i].periodic ? "periodic" : "event") << ","
         << (table[i].periodic ? "" : Csv(table[i].sigma)) << "," << r.samples << ","
         << r.transmissions << "," << Csv(r.reduction_percent) << "," << Csv(r.cost) << ","
         << Csv(r.cost_u) << "," << Csv(r.mse) << "," << Csv(r.max_abs_input[0] * 180 / M_PI) << ","
         << r.infeasible.size() << "," << r.status << "," << (i < 4 ? Csv(paper_red[i]) : "") << ","
         << (i < 4 ? Csv(paper_J[i]) : "") << "\n";
    }
    WriteFileAtomic(dir / "table3" / "table3.csv", t3.str());

    // Transmissions in the settled windows before each step (the offset-equilibrium effect).
    int steady_tx = 0, steady_n = 0;
    {
      const RunResult& r = table[3].result;
      for (size_t i = 0; i < r.sample_time.size(); ++i) {
        const double t = r.sample_time[i];
        if ((t >= 10 && t < 15) || (t >= 25 && t < 30) || (t >= 40 && t < 45)) {
          ++steady_n;
          steady_tx += r.transmitted[i];
        }
      }
    }

    // ---- report.md ----
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
    std::ostringstream md;
    md << "# etsdre reproduction of the paper: event-triggered H-infinity depth control of an "
          "ROV\n\n"
       << "Produced by `etsdre reproduce-paper --out " << dir.string() << "` (etsdre "
       << ETSDRE_VERSION << ", Monte Carlo seed " << o->seed << ", " << o->runs << " runs) in "
       << Fixed(seconds, 2)
       << " s. Every number below comes from the files beside this report; the scenario files are "
          "`scenarios/rov-paper.yaml` and `scenarios/rov-fig7.yaml`, and the reading of the paper "
          "is the one pinned in `shared/spec/rov-paper-scenario.md` (deviations in "
          "`docs/paper-notes.md`).\n\n";
    // gamma
    md << "## 1. The attenuation level gamma: the printed gamma = 1 is infeasible\n\n"
       << "Equation (8) at the initial state X(0), in the paper's own 9-state coordinates (25) "
          "(X = [x; z_d; u], z_d = [0, 0, beta, 0], Qtilde = Q c c^T with c = e3 - e7), solved by "
          "the robust Hamiltonian-Schur path (`gamma/paper_coordinates_x0.csv`):\n\n"
       << "| gamma | verdict | min eig P | max Re eig(A - G P) |\n|---|---|---|---|\n";
    for (const auto& c : checks)
      md << "| " << Fixed(c.gamma, 4) << " | " << ToString(c.summary.status) << " | "
         << (c.summary.status == RiccatiStatus::kOk ||
                     c.summary.status == RiccatiStatus::kIndefinite
                 ? Fixed(c.summary.min_eig_P, 4)
                 : std::string("-"))
         << " | "
         << (c.summary.status == RiccatiStatus::kOk ||
                     c.summary.status == RiccatiStatus::kIndefinite
                 ? Fixed(c.summary.max_real_closed_loop, 5)
                 : std::string("-"))
         << " |\n";
    md << "\nThe smallest admissible gamma at X(0) (stabilizing and P >= 0, bisection to 1e-3 "
          "relative, structured solve) is **gamma*(X0) = "
       << Fixed(gstar0, 4) << "**; the largest gamma*(X(iT)) along the periodic run is "
       << Fixed(periodic.result.gamma_star_max, 4)
       << ". With gamma = 1 the controller cannot be "
          "formed at all, so every run below uses **gamma = "
       << Fixed(base.gamma, 4) << "** = (1 + gamma_margin) gamma*(X0) with gamma_margin = "
       << base.spec.controller.gamma_margin
       << " (`controller.gamma: auto`), and `on_infeasible: raise_gamma` for any sample where "
          "that gamma is not admissible (counted below). Why not closer to gamma*: the central "
          "H-infinity gain grows without bound as gamma -> gamma*, and the sampled loop "
          "(T = 0.2 s, held fin rate) does not survive it; the periodic baseline against gamma "
          "(`gamma/gamma_sweep.csv`, fixed gamma, `on_infeasible: hold`):\n\n"
       << "| gamma | status | J | MSE | max fin [deg] | infeasible samples "
          "|\n|---|---|---|---|---|---|\n";
    for (const auto& s : sweep_rows)
      md << "| " << s.g << " | " << s.status << " | " << Fixed(s.cost, 2) << " | "
         << Fixed(s.mse, 4) << " | " << Fixed(s.fin, 1) << " | " << s.inf << " |\n";
    // Table III
    md << "\n## 2. Table III: transmissions and cost against sigma\n\n"
       << "225 samples (T = 0.2 s, t_f = 45 s), x(0) = [0.5, 0, -1, 0], u(0) = 0. J = int e^{-2 "
          "alpha t} "
          "(Q (z - beta)^2 + R u~^2) dt on the continuous trajectory, J_u with R sat(u)^2 in place "
          "of "
          "R u~^2, MSE = (1/t_f) int (z - beta)^2 dt (`table3/table3.csv`).\n\n"
       << "| design | transmissions | reduction % (paper) | J (paper) | J_u | MSE | max fin [deg] "
          "| infeasible samples |\n"
       << "|---|---|---|---|---|---|---|---|\n";
    for (size_t i = 0; i < table.size(); ++i) {
      const RunResult& r = table[i].result;
      md << "| " << table[i].label << " | " << r.transmissions << " / " << r.samples << " | "
         << Fixed(r.reduction_percent, 1) << " (" << (i < 4 ? Fixed(paper_red[i], 1) : "0")
         << ") | " << Fixed(r.cost, 2) << " (" << (i < 4 ? Fixed(paper_J[i], 2) : "-") << ") | "
         << Fixed(r.cost_u, 2) << " | " << Fixed(r.mse, 4) << " | "
         << Fixed(r.max_abs_input[0] * 180 / M_PI, 1) << " | " << r.infeasible.size() << " |\n";
    }
    md << "\nThe paper calls sigma = 1 periodic (0 % reduction), but (10)-(12) with sigma = 1 make "
          "Psi11 = 0 and eta = 2 X^T P E = 2 u~_c R (u~_c - u~_held), which is negative whenever "
          "the "
          "held command overshoots the candidate: sigma = 1 is *not* periodic. Both rows are "
          "shown.\n\n"
       << "![Fig. 3](fig3_depth.png)\n\n![Fig. 4](fig4_fin.png)\n\n![Fig. 5](fig5_eta.png)\n\n";
    // Fig 6
    md << "## 3. Fig. 6: robustness to +-50 % parameter uncertainty\n\n"
       << ms.runs
       << " plants, every Table I-II parameter drawn uniformly in [0.5 p, 1.5 p] (zeros stay "
          "zero, forward speed v fixed), seed "
       << o->seed
       << ", controller on the nominal parameters, "
          "sigma = 0.35 (`fig6/runs.csv`, `fig6/summary.json`).\n\n"
       << "| quantity | paper | etsdre, independent draws | etsdre, W and B0 one factor "
          "|\n|---|---|---|---|\n"
       << "| mean MSE over the runs that ended ok | 0.0094 | " << Fixed(ms.mean_mse, 4) << " | "
       << Fixed(ms2.mean_mse, 4) << " |\n"
       << "| nominal MSE | 0.0091 | " << Fixed(table[3].result.mse, 4) << " | "
       << Fixed(table[3].result.mse, 4) << " |\n"
       << "| runs that tracked (abs(z - beta) < 0.1 m over the last 5 s) | all (from the figure) | "
       << ms.tracked << " / " << ms.runs << " | " << ms2.tracked << " / " << ms2.runs << " |\n"
       << "| runs that ended ok | - | " << ms.ok << " / " << ms.runs << " | " << ms2.ok << " / "
       << ms2.runs << " |\n"
       << "| runs meeting an infeasible SDRE sample | - | " << ms.with_infeasible << " | "
       << ms2.with_infeasible << " |\n"
       << "| mean reduction % | - | " << Fixed(ms.mean_reduction_percent, 1) << " | "
       << Fixed(ms2.mean_reduction_percent, 1) << " |\n\n"
       << "With every parameter drawn independently (the spec's reading), the weight W and the "
          "buoyancy "
          "B0 move apart by up to +-150 N while the nominal net buoyancy is -7 N; the fins "
          "(v^2 Z_vv sat(u) <= 19 N) and the pitch cannot hold depth against that, and the "
          "vehicles "
          "sink or rise at their terminal heave speed (`fig6/runs.csv`: tracking fails in step "
          "with "
          "|W - B0|). Drawing W and B0 with one common factor keeps the net buoyancy within +-50 % "
          "of nominal (`fig6_coupled/`). The H-infinity SDRE has no integral action, so even the "
          "nominal run keeps a steady depth offset from the net buoyancy d1 of (19) (Fig. 3).\n\n"
       << "![Fig. 6](fig6/montecarlo.png)\n\n![Fig. 6, W and B0 "
          "coupled](fig6_coupled/montecarlo.png)\n\n";
    // Fig 7
    md << "## 4. Fig. 7: steps and damped sinusoids\n\n"
       << "beta(t) = -1.5 - 1(t >= 15) + 0.5 e^{-0.1 (t - 30)} sin(0.8 (t - 30)) 1(t >= 30) (the "
          "paper "
          "gives no formula; this one is ours), realised as a reference exosystem with a step "
          "state and a "
          "damped-oscillator pair, through the tracking form (5)-(6); sigma = 0.35, t_f = 60 s.\n\n"
       << "| quantity | paper | etsdre |\n|---|---|---|\n"
       << "| reduction % | 67.86 | " << Fixed(f7.result.reduction_percent, 2) << " |\n"
       << "| transmissions | - | " << f7.result.transmissions << " / " << f7.result.samples
       << " |\n"
       << "| J | - | " << Fixed(f7.result.cost, 2) << " |\n| MSE | - | " << Fixed(f7.result.mse, 4)
       << " |\n"
       << "| status | - | " << f7.result.status << " |\n\n![Fig. 7](fig7/tracking.png)\n\n";
    // deviations
    md << "## 5. Reading and deviations\n\n"
       << "- **gamma**: printed 1, infeasible (section 1); we use gamma = " << Fixed(base.gamma, 3)
       << " and say so in every summary.json (`gamma_used`).\n"
       << "- **The SDC form (18)** has typos (F1 without M^-1, f_{4,12} without v, a + sign on "
          "m (x_G v + z_G w)); we use the form derived from (17) (docs/models.md) and test "
          "F(x) x + b1 u + b2 d1 = f(x, u) to machine precision.\n"
       << "- **Coordinates**: the controller works in the error coordinates of (5)-(6), "
          "X = e^{-alpha t} [x - x_d; z_d]; (25) uses [x; z_d; u] with Qtilde = Q c c^T. The two "
          "are "
          "related by a constant similarity, so P, K, eta and every run are the same; the error "
          "form "
          "is block triangular and lets the solver skip the reference block whose modes sit at "
          "-alpha.\n"
       << "- **Held command**: the actuator holds the physical fin-rate command u~ (zero-order "
          "hold); "
          "E in (11) is B1 (U_held - U_c) with U_held = e^{-alpha t} u~_held.\n"
       << "- **sigma = 1 is not periodic** (section 2).\n"
       << "- **Magnitudes**: our J and MSE are larger than the paper's for every design. With 1 m "
          "depth steps at v = 2 m/s and fins within +-45 deg the error integral cannot be as small "
          "as an MSE of 0.0091 implies (that needs a response time near 0.4 s for a 1 m step); the "
          "paper "
          "does not say how it computed J and the MSE (sampled, discounted, over which interval), "
          "so the "
          "comparison is of trends, not of digits.\n"
       << "- **Transmission reductions** are smaller than the paper's 70-76 % at sigma <= 0.9. At "
          "the "
          "steady offset the decrease term X^T M X is negative (the net buoyancy holds X away from "
          "0), "
          "so eta > 0 and every steady-state sample transmits: in the sigma = 0.35 run, "
       << steady_tx << " of the " << steady_n
       << " samples in the last 5 s before each step (t in [10, 15), "
          "[25, 30), [40, 45)) transmit (docs/paper-notes.md, section 11). `etsdre tune` searches "
          "designs that reach further (docs/tuning.md).\n";
    WriteFileAtomic(dir / "report.md", md.str());
    std::cout << "reproduce-paper: report " << (dir / "report.md").string() << " ("
              << Fixed(seconds, 2) << " s)\n";
    return kExitOk;
  };
}

static const SubcommandRegistration kRegistration{30, &RegisterReproduce};

}  // namespace etsdre::cli
