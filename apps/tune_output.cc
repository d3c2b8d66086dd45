#include "tune_output.h"

#include <sstream>

#include "cli_common.h"
#include "etsdre/synthesis/tuning/pareto.h"
#include "gnuplot.h"
#include "run_output.h"

namespace etsdre::cli {
namespace {

const char* kParameterColumns[] = {"sigma", "gamma_ratio", "alpha", "Q", "R", "sampling_time"};

std::vector<std::pair<std::string, double>> Parameters(const TunePoint& p) {
  std::vector<std::pair<std::string, double>> v{
      {"sigma", p.design.sigma}, {"gamma_ratio", p.design.gamma_ratio},
      {"alpha", p.design.alpha}, {"Q", p.design.q},
      {"R", p.design.r},         {"sampling_time", p.design.sampling_time}};
  for (size_t k = 0; k < p.design.weights.size(); ++k)
    v.push_back({"w" + std::to_string(k), p.design.weights[k]});
  return v;
}

// The offset-free, hold and trigger-rule knobs (pareto.csv's columns after `scenario`).
std::vector<std::pair<std::string, double>> Knobs(const TunePoint& p) {
  return {{"disturbance_observer_gain", p.design.observer_gain},
          {"trigger_floor", p.design.trigger_floor},
          {"trigger_rate", p.design.trigger_rate},
          {"packet_length", p.design.packet_length}};
}

double Reduction(const TunePoint& p) { return 100.0 * (1.0 - p.eval.rate); }

std::string File(const TunePoint& p, bool reference) {
  std::string f = p.label;
  for (char& c : f)
    if (c == '=') c = '-';
  return (reference ? "references/" : "points/") + f + ".yaml";
}

nlohmann::json PointJson(const TunePoint& p, bool reference) {
  nlohmann::json j;
  j["label"] = p.label;
  nlohmann::json par;
  for (const auto& [k, v] : Parameters(p)) par[k] = Number(v);
  j["parameters"] = par;
  for (const auto& [k, v] : Knobs(p)) par[k] = Number(v);
  j["trigger"] = p.design.periodic ? "periodic" : "event";
  j["hold"] = p.design.hold;
  j["trigger_rule"] = p.design.trigger_rule;
  j["message_size"] = p.eval.message_size;
  j["payload"] = p.eval.payload();
  j["gamma"] = Number(p.eval.gamma);
  j["objective"] = Number(p.eval.objective);
  j["cost"] = Number(p.eval.cost);
  j["cost_design"] = Number(p.eval.cost_design);
  j["mse"] = Number(p.eval.mse);
  j["transmissions"] = p.eval.transmissions;
  j["samples"] = p.eval.samples;
  j["rate"] = Number(p.eval.rate);
  j["reduction_percent"] = Number(Reduction(p));
  j["infeasible_samples"] = p.eval.infeasible;
  j["feasible"] = p.eval.feasible();
  j["status"] = p.eval.status;
  j["scenario"] = File(p, reference);
  return j;
}

}  // namespace

std::vector<std::string> DominatingPoints(const TuneResult& r, const TunePoint& ref) {
  std::vector<std::string> out;
  for (const TunePoint& p : r.front)
    if (Dominates({p.eval.rate, p.eval.objective}, {ref.eval.rate, ref.eval.objective}))
      out.push_back(p.label);
  return out;
}

std::string TuneCsv(const TuneResult& r, bool references) {
  std::ostringstream os;
  os << "label";
  for (const char* c : kParameterColumns) os << "," << c;
  const size_t nw = r.references.empty() ? 0 : r.references[0].design.weights.size();
  for (size_t k = 0; k < nw; ++k) os << ",w" << k;
  os << ",gamma,objective,cost,cost_design,mse,transmissions,samples,rate,reduction_percent,"
        "scenario,hold,trigger_rule,disturbance_observer_gain,trigger_floor,trigger_rate,"
        "packet_length,message_size,payload\n";
  for (const TunePoint& p : references ? r.references : r.front) {
    os << p.label;
    for (const auto& [k, v] : Parameters(p)) os << "," << Csv(v);
    os << "," << Csv(p.eval.gamma) << "," << Csv(p.eval.objective) << "," << Csv(p.eval.cost) << ","
       << Csv(p.eval.cost_design) << "," << Csv(p.eval.mse) << "," << p.eval.transmissions << ","
       << p.eval.samples << "," << Csv(p.eval.rate) << "," << Csv(Reduction(p)) << ","
       << File(p, references) << "," << p.design.hold << "," << p.design.trigger_rule;
    for (const auto& [k, v] : Knobs(p)) os << "," << Csv(v);
    os << "," << p.eval.message_size << "," << p.eval.payload() << "\n";
  }
  return os.str();
}

nlohmann::json TuneJson(const Scenario& s, const TuneSpec& spec, const TuneResult& r) {
  nlohmann::json j;
  j["scenario"] = s.source;
  j["objective"] = spec.objective;
  j["method"] = r.method;
  j["threads"] = r.threads;
  j["seed"] = spec.seed;
  j["evaluations"] = r.evaluations;
  j["seconds"] = Number(r.seconds);
  j["searched"] = r.parameter_names;
  j["robust_plants"] = spec.robust_plants;
  j["cost_weights"] =
      "J with the scenario's Q, R (cost_design: with the design's own, as simulate reports)";
  j["front"] = nlohmann::json::array();
  for (const TunePoint& p : r.front) j["front"].push_back(PointJson(p, false));
  j["references"] = nlohmann::json::array();
  for (const TunePoint& p : r.references) {
    nlohmann::json q = PointJson(p, true);
    q["dominated_by"] = DominatingPoints(r, p);
    j["references"].push_back(q);
  }
  if (!r.references.empty()) {
    const double base = r.references[0].eval.objective;
    // The design with the most reduction whose objective is within 10 % of the periodic one.
    const TunePoint* best = nullptr;
    for (const TunePoint& p : r.front)
      if (p.eval.objective <= 1.1 * base && (!best || p.eval.rate < best->eval.rate)) best = &p;
    if (best)
      j["best_within_10_percent_of_periodic"] = {
          {"label", best->label},
          {"reduction_percent", Number(Reduction(*best))},
          {"objective_ratio", Number(best->eval.objective / base)}};
  }
  return j;
}

bool WriteTuneOutputs(const std::filesystem::path& dir, const Scenario& s, const TuneSpec& spec,
                      const TuneResult& r, std::string* plot_error) {
  std::filesystem::create_directories(dir / "points");
  std::filesystem::create_directories(dir / "references");
  for (const TunePoint& p : r.front) WriteFileAtomic(dir / File(p, false), p.yaml);
  for (const TunePoint& p : r.references) WriteFileAtomic(dir / File(p, true), p.yaml);
  WriteFileAtomic(dir / "pareto.csv", TuneCsv(r, false));
  WriteFileAtomic(dir / "references.csv", TuneCsv(r, true));
  WriteFileAtomic(dir / "pareto.json", TuneJson(s, spec, r).dump(2) + "\n");
  // Plot: reduction (x) against the objective (y).
  const size_t nw = r.references.empty() ? 0 : r.references[0].design.weights.size();
  const int c_obj =
      1 + 6 + static_cast<int>(nw) + 2;  // label, 6 parameters, weights, gamma, objective
  const int c_red = c_obj + 7;
  // references.csv rows: 1 periodic, 2.. the reference sigmas, then (for a design that is not
  // the paper's) periodic-paper-form.
  const bool paper_form =
      !r.references.empty() && r.references.back().label == "periodic-paper-form";
  const int last_sigma = static_cast<int>(r.references.size()) - (paper_form ? 1 : 0);
  std::ostringstream gp;
  const std::string ylabel = spec.objective == "mse" ? "MSE [m²]" : "cost J (scenario Q, R)";
  // The legend below the axes (it covers no data); every front point labelled with its number
  // (pareto-NN: points/pareto-NN.yaml), every reference with its label.
  gp << GnuplotTerminal(900, 640) << "set output outfile\n"
     << "set datafile separator ','\nset key outside top center horizontal\nset grid\nset offsets "
        "graph "
        "0.05, graph 0.05, graph 0.08, graph 0.05\n"
     << "set title "
     << GnuplotQuote("Pareto front: " + s.resolved["name"].as<std::string>() + " (" +
                     std::to_string(r.front.size()) + " designs, " + std::to_string(r.evaluations) +
                     " simulations)")
     << " noenhanced\n"
     << "set xlabel 'transmission reduction vs periodic [%]'\nset ylabel '" << ylabel << "'\n"
     << "plot 'pareto.csv' every ::1 using " << c_red << ":" << c_obj
     << " with linespoints pt 7 lc rgb '#1f77b4' title 'tuned front (NN: points/pareto-NN.yaml)', "
     << "'pareto.csv' every ::1 using " << c_red << ":" << c_obj
     << ":(strcol(1)[8:]) with labels offset 1.2,0.9 tc rgb '#1f77b4' notitle, "
     << "'references.csv' every ::1::1 using " << c_red << ":" << c_obj
     << " with points pt 5 ps 1.8 lc rgb '#000000' title 'periodic SDRE baseline', "
     << "'references.csv' every ::2::" << last_sigma << " using " << c_red << ":" << c_obj
     << " with points pt 9 ps 1.8 lc rgb '#d62728' title 'paper Table III sigmas (simulated "
        "here)', ";
  if (paper_form)  // the last reference row: the paper's periodic SDRE beside this design's
    gp << "'references.csv' every ::" << last_sigma + 1 << "::" << last_sigma + 1 << " using "
       << c_red << ":" << c_obj
       << " with points pt 4 ps 1.8 lw 2 lc rgb '#000000' title 'paper-form periodic SDRE', ";
  gp << "'references.csv' every ::1 using " << c_red << ":" << c_obj
     << ":1 with labels offset 0,1.2 notitle\n";
  return RunGnuplot(dir, "pareto", gp.str(), plot_error);
}

}  // namespace etsdre::cli
