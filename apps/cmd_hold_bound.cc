// `etsdre hold-bound SCENARIO.yaml [--set-point V] [--max-period L] --out DIR`: the lowest
// transmission rate at which the zero-order-held, linearized loop at a set-point contracts
// (synthesis/simulation/loop_hold_analysis.h): the bound no trigger rule of this hold can beat
// within periodic schedules. Writes hold_bound.json, rho.csv and rho.png.
#include <cmath>
#include <iostream>
#include <limits>
#include <sstream>

#include "cli_common.h"
#include "etsdre/synthesis/simulation/loop_hold_analysis.h"
#include "gnuplot.h"
#include "output_files.h"
#include "run_output.h"
#include "scenario_checks.h"

namespace etsdre::cli {
namespace {

nlohmann::json Vector(const Eigen::VectorXd& v) {
  nlohmann::json j = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) j.push_back(Number(v(i)));
  return j;
}

nlohmann::json Pattern(const HoldPattern& p) {
  return {{"spacings", p.spacings},
          {"rate", Number(p.rate)},
          {"spectral_radius", Number(p.spectral_radius)}};
}

nlohmann::json Bound(const HoldBoundResult& b, const HoldBoundOptions& o) {
  nlohmann::json j;
  j["status"] = ToString(b.status);
  j["message"] = b.message;
  j["found"] = b.found;
  j["proven"] = b.proven;
  j["class"] = {{"max_period", o.max_period}, {"max_spacing", o.max_spacing}};
  if (b.found) {
    j["rate"] = Number(b.best.rate);
    j["reduction_limit_percent"] = Number(100 * (1 - b.best.rate));
    j["pattern"] = Pattern(b.best);
  }
  if (!b.closest_below.spacings.empty()) j["closest_below"] = Pattern(b.closest_below);
  nlohmann::json rho = nlohmann::json::array();
  for (double r : b.rho_single) rho.push_back(Number(r));
  j["rho_single"] = rho;
  j["leaves"] = b.leaves;
  j["pruned"] = b.pruned;
  return j;
}

nlohmann::json Trim(const TrimResult& t) {
  nlohmann::json eig = nlohmann::json::array();
  for (const auto& e : t.open_loop_eigenvalues) eig.push_back({Number(e.real()), Number(e.imag())});
  return {{"status", ToString(t.status)},
          {"x", Vector(t.x)},
          {"u", Vector(t.u)},
          {"residual_inf", Number(t.residual_norm)},
          {"open_loop_eigenvalues", eig}};
}

std::string RhoCsv(const LoopHoldAnalysis& a) {
  std::ostringstream os;
  os << "k,rho_frozen,rho_law\n";
  for (size_t k = 0; k < a.frozen.rho_single.size(); ++k)
    os << k + 1 << "," << Csv(a.frozen.rho_single[k]) << ","
       << (k < a.law_bound.rho_single.size() ? Csv(a.law_bound.rho_single[k]) : "nan") << "\n";
  return os.str();
}

std::string RhoPlot(const std::string& title) {
  std::ostringstream gp;
  gp << "set terminal pngcairo size 900,500 enhanced font 'Sans,10'\nset output outfile\n"
     << "set datafile separator ','\nset datafile missing 'nan'\nset grid\nset logscale y\n"
     << "set key left top\nset xlabel 'hold length k [samples]'\n"
     << "set ylabel 'spectral radius of the held transition Phi_k' noenhanced\n"
     << "set title " << GnuplotQuote(title) << " noenhanced\n"
     << "plot 'rho.csv' skip 1 using 1:2 with linespoints pt 7 lw 2 title 'SDRE gain frozen at "
        "the trim', '' skip 1 using 1:3 with linespoints pt 6 lw 2 dt 2 title 'SDRE law at its "
        "equilibrium', 1 with lines lc rgb 'black' dt 3 title 'contraction (rho = 1)'\n";
  return gp.str();
}

void Print(const char* what, const HoldBoundResult& b) {
  std::cout << "hold-bound: " << what << ": ";
  if (!b.found) {
    std::cout << "no pattern of the class contracts\n";
    return;
  }
  std::cout << "lowest contracting rate " << b.best.rate << " (at most " << 100 * (1 - b.best.rate)
            << " % fewer transmissions), pattern";
  for (int k : b.best.spacings) std::cout << " " << k;
  std::cout << ", rho " << b.best.spectral_radius << (b.proven ? ", proven in the class" : "")
            << "\n";
}

}  // namespace

Action RegisterHoldBound(CLI::App& app) {
  auto* sub = app.add_subcommand(
      "hold-bound",
      "The lowest transmission rate at which the zero-order-held linearized loop at a set-point "
      "contracts: the bound no trigger rule of this hold can beat (periodic schedules)");
  struct Opts {
    std::string scenario, out;
    std::vector<std::string> sets;
    double set_point = NAN;
    LoopHoldOptions analysis;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("scenario", o->scenario, "Scenario YAML file")->required();
  sub->add_option("--set", o->sets, "Override a scenario key")->type_name("KEY=VALUE");
  sub->add_option("--set-point", o->set_point,
                  "Set-point of the tracked state (default: the reference at t = 0)")
      ->check(FiniteIn(-std::numeric_limits<double>::max(), std::numeric_limits<double>::max()));
  sub->add_option("--max-period", o->analysis.bound.max_period,
                  "Largest period L_max of a spacing pattern, in samples")
      ->check(IntegerIn(1, 40))
      ->capture_default_str();
  sub->add_option("--max-spacing", o->analysis.bound.max_spacing,
                  "Largest spacing between two transmissions, in samples")
      ->check(IntegerIn(1, 40))
      ->capture_default_str();
  sub->add_option("--out", o->out, "Output folder");
  AddForceFlag(sub);
  return [o]() -> int {
    const Scenario s = LoadScenarioChecked(o->scenario, o->sets);
    const BuiltLoop b = BuildLoopOrVerdict(s);
    const LoopSpec& L = b.spec;
    const std::vector<int> tracked = L.reference.TrackedStates();
    if (tracked.size() != 1)
      throw InputError(s.source + ": hold-bound needs exactly one tracked state");
    const double set_point =
        std::isfinite(o->set_point) ? o->set_point : L.reference.OutputAt(tracked[0], 0.0);
    LoopHoldAnalysis a;
    try {
      a = AnalyzeLoopHold(L, set_point, o->analysis);
    } catch (const std::invalid_argument& e) {
      throw InputError(s.source + ": " + e.what());
    }
    const auto dir = ResolveOutDir(o->out, "hold-bound");
    HoldBoundOptions bo = o->analysis.bound;
    bo.sampling_time = L.simulation.sampling_time;
    nlohmann::json j;
    j["status"] = ToString(a.status);
    j["message"] = a.message;
    j["model"] = b.design->name();
    j["tracked_state"] = b.design->state_names()[tracked[0]];
    j["set_point"] = set_point;
    j["sampling_time"] = bo.sampling_time;
    j["gamma"] = Number(a.gamma_scenario);
    j["covers"] =
        "periodic transmission schedules of the linearized loop with the command held (zero-order "
        "hold of u~) between transmissions, period <= class.max_period samples; not aperiodic "
        "schedules, longer periods, nor the nonlinear loop away from the set-point";
    j["trim"] = Trim(a.trim);
    j["frozen_gain"] = {{"K", Vector(a.gain.K.size() ? Eigen::VectorXd(a.gain.K.row(0).transpose())
                                                     : Eigen::VectorXd())},
                        {"gamma_used", Number(a.gain.gamma)},
                        {"raised_gamma", a.gain.raised_gamma},
                        {"candidate_at_trim", Vector(a.gain.candidate)}};
    j["bound_frozen_gain"] = Bound(a.frozen, bo);
    if (a.equilibrium.x.size()) {
      j["sdre_equilibrium"] = Trim(a.equilibrium);
      j["sdre_equilibrium"]["offset_of_tracked_state"] =
          Number(a.equilibrium.x(tracked[0]) - set_point);
    }
    j["bound_sdre_law"] = Bound(a.law_bound, bo);
    j["scenario"] = YamlToJson(s.resolved);
    WriteFileAtomic(dir / "rho.csv", RhoCsv(a));
    std::string plot_error;
    std::ostringstream title;
    title << s.resolved["name"].as<std::string>() << ": held transitions at "
          << j["tracked_state"].get<std::string>() << " = " << set_point;
    if (a.frozen.found)
      title << "; lowest contracting rate " << a.frozen.best.spacings.size() << "/"
            << std::lround(a.frozen.best.spacings.size() / a.frozen.best.rate)
            << " (frozen gain, periods <= " << bo.max_period << ")";
    if (!RunGnuplot(dir, "rho", RhoPlot(title.str()), &plot_error)) {
      j["plot_error"] = plot_error;
      std::cerr << "etsdre: warning: " << plot_error << "\n";
    }
    WriteFileAtomic(dir / "hold_bound.json", j.dump(2) + "\n");
    if (!a.ok()) throw VerdictError(s.source + ": hold analysis: " + a.message);
    std::cout << "hold-bound: " << j["tracked_state"].get<std::string>() << " = " << set_point
              << ", open-loop eigenvalues at the trim:";
    for (const auto& e : a.trim.open_loop_eigenvalues) std::cout << " " << e.real();
    std::cout << "\n";
    Print("SDRE gain frozen at the trim", a.frozen);
    if (o->analysis.law_at_equilibrium) Print("SDRE law at its equilibrium", a.law_bound);
    std::cout << "hold-bound: wrote " << (dir / "hold_bound.json").string() << "\n";
    return kExitOk;
  };
}

static const SubcommandRegistration kRegistration{55, &RegisterHoldBound};

}  // namespace etsdre::cli
