#include "montecarlo_output.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

#include "cli_common.h"
#include "gnuplot.h"
#include "run_output.h"

namespace etsdre::cli {

std::vector<std::vector<std::string>> CommonFactorGroups(const Model& plant,
                                                         const std::vector<std::string>& groups) {
  std::vector<std::vector<std::string>> out;
  std::set<std::string> grouped;
  for (const std::string& g : groups) {
    std::vector<std::string> names;
    std::stringstream ss(g);
    for (std::string p; std::getline(ss, p, ',');) {
      if (!plant.parameters().Has(p))
        throw InputError("--common-factor '" + g + "': '" + p + "' is not a parameter of model '" +
                         plant.name() + "'");
      if (!grouped.insert(p).second)
        throw InputError("--common-factor '" + g + "': parameter '" + p +
                         "' is already in a group (expected each parameter in at most one)");
      names.push_back(p);
    }
    if (names.empty() || g.back() == ',')
      throw InputError("--common-factor '" + g + "': expected parameter names separated by commas");
    out.push_back(names);
  }
  return out;
}

void RequireMonteCarloMemory(const BuiltLoop& b, const RunResult& nominal,
                             const MonteCarloOptions& o) {
  // Each run keeps its per-sample records and its trajectory rows (every o.output_dt s).
  const double rows = b.spec.simulation.t_final / o.output_dt + 1;
  const double per_run = RecordBytes(nominal, rows);
  RequireMemory("montecarlo: --runs " + std::to_string(o.runs), o.runs * per_run,
                std::to_string(o.runs) + " runs x " + FormatBytes(per_run) + " per run");
}

nlohmann::json MonteCarloSummaryJson(const Scenario& s, const BuiltLoop& b,
                                     const RunResult& nominal, const MonteCarloSummary& sum,
                                     const MonteCarloOptions& o) {
  nlohmann::json j;
  j["runs"] = sum.runs;
  j["ok"] = sum.ok;
  j["tracked"] = sum.tracked;
  j["with_infeasible"] = sum.with_infeasible;
  j["can_hold"] = sum.can_hold;
  j["can_hold_tracked"] = sum.can_hold_tracked;
  j["cannot_hold"] = sum.cannot_hold;
  j["cannot_hold_tracked"] = sum.cannot_hold_tracked;
  j["hold_unknown"] = sum.hold_unknown;
  j["can_hold_rule"] =
      "a trim (plant at rest with the tracked states at each set-point of the reference) found by "
      "Newton with every input inside its bounds: for the ROV the heave and pitch force balance "
      "with the fin at most at its limit";
  if (o.witness_runs > 0) {
    nlohmann::json w = {{"checked", sum.witness_checked},
                        {"reachable", sum.witness_reachable},
                        {"no_witness_found", sum.witness_none},
                        {"not_applicable", sum.witness_not_applicable},
                        {"unchecked", sum.witness_unchecked},
                        {"max_runs", o.witness_runs},
                        {"max_evaluations", o.witness.max_evaluations},
                        {"starts", o.witness.starts},
                        {"from", ToString(o.witness.from)}};
    const char* last_step =
        "for each holdable run that did not track: from the law's state at the last set-point "
        "change before the tracking window, a local search (NLopt SLSQP from the best 'input at a "
        "bound, then the trim' histories) over input histories within the bounds for one that "
        "keeps the tracked states inside the band over the window; the best history is "
        "re-simulated with the loop's integrator: reachable (witness) when inside the band, "
        "otherwise no_witness_found (local search: evidence, not a proof)";
    const char* rest =
        "for each holdable run that did not track: from rest at the trim of the set-point before "
        "the last set-point change before the tracking window (not_applicable when that trim "
        "needs an input beyond its bounds), a local search (NLopt SLSQP from the best of the law "
        "started at that rest and the 'input at a bound, then the trim' histories) over input "
        "histories within the bounds for one that keeps the tracked states inside the band over "
        "the window; the best history is re-simulated with the loop's integrator: reachable "
        "(witness) when inside the band, otherwise no_witness_found (local search: evidence, not "
        "a proof)";
    const char* start =
        "for each holdable run that did not track: from t = 0, a local search (NLopt SLSQP from "
        "the best of the trim of each set-point, the law's own history and per segment 'input at "
        "a bound, then the trim') over input histories within the bounds for one that keeps the "
        "tracked states inside the band over every settled window (the last tracking_window "
        "seconds before each set-point change and before t_f), non-anticipative (for each "
        "change, a branch that shares the history before it and holds the previous set-point over "
        "the later windows); the best history is re-simulated with the loop's integrator: "
        "reachable (witness) when every branch is inside the band, otherwise no_witness_found "
        "(local search: evidence, not a proof)";
    w["rule"] = o.witness.from == WitnessFrom::kStart  ? start
                : o.witness.from == WitnessFrom::kRest ? rest
                                                       : last_step;
    j["witness"] = w;
  }
  j["mean_mse"] = Number(sum.mean_mse);
  j["nominal_mse"] = Number(nominal.mse);
  j["nominal_status"] = ToString(nominal.status);
  j["mean_reduction_percent"] = Number(sum.mean_reduction_percent);
  j["mean_cost"] = Number(sum.mean_cost);
  j["spread"] = o.spread;
  j["seed"] = o.seed;
  j["gamma_used"] = Number(b.gamma);
  j["fixed_parameters"] = b.plant->fixed_parameters();
  j["common_factor_groups"] = o.common_factor_groups;
  j["status"] = "ok";
  j["scenario"] = YamlToJson(s.resolved);
  return j;
}

MonteCarloSummary WriteMonteCarloOutputs(const std::filesystem::path& dir, const Scenario& s,
                                         const BuiltLoop& b, const RunResult& nominal,
                                         const std::vector<MonteCarloRun>& runs,
                                         const MonteCarloOptions& o, std::string* plot_error) {
  const MonteCarloSummary sum = Summarize(runs);
  // runs.csv: one row per run.
  std::ostringstream csv;
  csv << "run,seed";
  if (!runs.empty())
    for (const auto& [name, v] : runs.front().parameters.values()) csv << "," << name;
  csv << ",mse,cost,transmissions,reduction_percent,tracked,infeasible_samples,status,can_hold";
  for (const std::string& in : b.plant->input_names()) csv << ",trim_" << in;
  const bool witness = o.witness_runs > 0;
  if (witness) csv << ",witness,witness_error";
  csv << "\n";
  for (const MonteCarloRun& r : runs) {
    csv << r.index << "," << r.seed;
    for (const auto& [name, v] : r.parameters.values()) csv << "," << Csv(v);
    csv << "," << Csv(r.result.mse) << "," << Csv(r.result.cost) << "," << r.result.transmissions
        << "," << Csv(r.result.reduction_percent) << "," << (r.result.tracked_at_end ? 1 : 0) << ","
        << r.result.infeasible.size() << "," << r.result.status << "," << ToString(r.can_hold);
    for (int k = 0; k < b.plant->num_inputs(); ++k)
      csv << "," << (k < r.trim_input.size() ? Csv(r.trim_input(k)) : std::string());
    if (witness)
      csv << "," << ToString(r.witness.verdict) << ","
          << (std::isnan(r.witness.witness_error) ? std::string() : Csv(r.witness.witness_error));
    csv << "\n";
  }
  WriteFileAtomic(dir / "runs.csv", csv.str());
  // Tracked-state overlay: one data block per run (gnuplot 'index').
  bool plotted = false;
  if (!runs.empty() && !runs.front().result.rows.empty()) {
    const auto& cols = runs.front().result.columns;
    int state_col = -1, ref_col = -1;
    for (size_t i = 0; i < cols.size(); ++i)
      if (cols[i].rfind("ref_", 0) == 0) {
        ref_col = static_cast<int>(i);
        for (size_t k = 0; k < cols.size(); ++k)
          if (cols[k] == cols[i].substr(4)) state_col = static_cast<int>(k);
        break;
      }
    if (state_col >= 0) {
      // One data block per run (gnuplot 'index'), in two files by outcome, and the nominal run.
      std::ostringstream tracked, failed;
      int n_tracked = 0, n_failed = 0;
      for (const MonteCarloRun& r : runs) {
        const bool ok = r.result.status == RunStatus::kOk && r.result.tracked_at_end;
        std::ostringstream& data = ok ? tracked : failed;
        (ok ? n_tracked : n_failed) += 1;
        for (const auto& row : r.result.rows)
          data << Csv(row[0]) << " " << Csv(row[state_col]) << "\n";
        data << "\n\n";
      }
      WriteFileAtomic(dir / "overlay_tracked.dat", tracked.str());
      WriteFileAtomic(dir / "overlay_failed.dat", failed.str());
      std::ostringstream ref;
      for (const auto& row : runs.front().result.rows)
        ref << Csv(row[0]) << " " << Csv(row[ref_col]) << "\n";
      WriteFileAtomic(dir / "reference.dat", ref.str());
      std::ostringstream nom;
      if (nominal.columns == cols)
        for (const auto& row : nominal.rows)
          nom << Csv(row[0]) << " " << Csv(row[state_col]) << "\n";
      WriteFileAtomic(dir / "nominal.dat", nom.str());
      const bool rov = b.design->name() == "rov";
      std::string unit;
      const std::vector<std::string> names = b.plant->state_names(), units = b.plant->state_units();
      for (size_t k = 0; k < names.size() && k < units.size(); ++k)
        if (names[k] == cols[state_col]) unit = units[k];
      // The y range of the reference, the nominal and the tracked runs (widened by half their
      // spread): runs that leave it are clipped by the frame, and the title says how many.
      double lo = INFINITY, hi = -INFINITY;
      auto extend = [&](const RunResult& x, int col) {
        for (const auto& row : x.rows)
          if (std::isfinite(row[col])) lo = std::min(lo, row[col]), hi = std::max(hi, row[col]);
      };
      extend(runs.front().result, ref_col);
      if (nominal.columns == cols) extend(nominal, state_col);
      for (const MonteCarloRun& r : runs)
        if (r.result.status == RunStatus::kOk && r.result.tracked_at_end)
          extend(r.result, state_col);
      const double spread = std::max(hi - lo, 1e-9 + 1e-3 * std::max(std::abs(lo), std::abs(hi)));
      lo -= 0.5 * spread;
      hi += 0.5 * spread;
      int outside = 0;
      for (const MonteCarloRun& r : runs) {
        bool out = false;
        for (const auto& row : r.result.rows)
          out = out || row[state_col] < lo || row[state_col] > hi;
        outside += out;
      }
      std::ostringstream gp;
      gp << GnuplotTerminal(900, 540) << "set output outfile\n"
         << "set grid\nset key outside right top\nset xlabel 't [s]'\nset ylabel "
         << GnuplotQuote(rov && cols[state_col] == "z" ? "depth z [m]"
                                                       : WithUnit(cols[state_col], unit))
         << " noenhanced\n"
         << "set title "
         << GnuplotQuote(std::to_string(n_tracked) + " of " + std::to_string(runs.size()) +
                         " plants tracked, parameters uniform in [" + Csv(1 - o.spread) + " p, " +
                         Csv(1 + o.spread) + " p] (seed " + std::to_string(o.seed) + ")");
      const bool clip = outside > 0 && std::isfinite(lo) && std::isfinite(hi);
      if (clip)
        gp << " . \"\\n\" . '" << outside
           << " runs leave the range of the reference and the tracked runs (clipped)'";
      gp << " noenhanced\n";
      if (clip) gp << "set yrange [" << Csv(lo) << ":" << Csv(hi) << "]\n";
      gp << "plot ";
      // The failed runs first (underneath), then the tracked ones, the reference and the nominal
      // run on top.
      if (n_failed > 0)
        gp << "for [i=0:" << n_failed - 1
           << "] 'overlay_failed.dat' index i using 1:2 with lines lw 1 lc rgb '#60D62728' "
              "title (i == 0 ? 'did not track ("
           << n_failed << ")' : ''), ";
      if (n_tracked > 0)
        gp << "for [i=0:" << n_tracked - 1
           << "] 'overlay_tracked.dat' index i using 1:2 with lines lw 1.5 lc rgb '#401F77B4' "
              "title (i == 0 ? 'tracked ("
           << n_tracked << ")' : ''), ";
      gp << "'reference.dat' using 1:2 with lines dt 2 lw 2 lc rgb 'black' title 'reference'";
      if (!nominal.rows.empty() && nominal.columns == cols)
        gp << ", 'nominal.dat' using 1:2 with lines lw 2.5 lc rgb '#E08000' title 'nominal plant'";
      gp << "\n";
      plotted = RunGnuplot(dir, "montecarlo", gp.str(), plot_error);
    }
  }
  nlohmann::json j = MonteCarloSummaryJson(s, b, nominal, sum, o);
  j["plot"] = plotted ? "montecarlo.png" : "";
  WriteFileAtomic(dir / "summary.json", j.dump(2) + "\n");
  return sum;
}

}  // namespace etsdre::cli
