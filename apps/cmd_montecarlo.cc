// `etsdre montecarlo SCENARIO.yaml --runs N --spread S --seed K --out DIR`: robustness runs.
#include <iostream>
#include <set>
#include <sstream>

#include "cli_common.h"
#include "montecarlo_output.h"
#include "output_files.h"
#include "run_output.h"
#include "scenario_checks.h"

namespace etsdre::cli {

Action RegisterMontecarlo(CLI::App& app) {
  auto* sub = app.add_subcommand(
      "montecarlo",
      "Robustness runs: the design keeps the nominal parameters, each plant draws "
      "every parameter uniformly in [(1-S) p, (1+S) p]");
  struct Opts {
    std::string scenario, out;
    std::vector<std::string> sets, groups;
    MonteCarloOptions mc;
    bool progress = false;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("scenario", o->scenario, "Scenario YAML file")->required();
  sub->add_option("--runs", o->mc.runs, "Number of runs")
      ->check(IntegerIn(1, kMaxRuns))
      ->capture_default_str();
  sub->add_option("--spread", o->mc.spread, "Relative half-width S of the uniform draws")
      ->check(FiniteIn(0.0, 0.999))
      ->capture_default_str();
  sub->add_option("--seed", o->mc.seed, "Base seed (run i uses SplitMix64(seed + i))")
      ->check(Uint64())
      ->capture_default_str();
  sub->add_option("--threads", o->mc.threads, "Worker threads (0: all cores)")
      ->check(IntegerIn(0, kMaxThreads))
      ->capture_default_str();
  sub->add_option("--common-factor", o->groups,
                  "Parameters drawn with one common factor, comma separated (repeatable): "
                  "--common-factor W,B0")
      ->type_name("P1,P2,...");
  sub->add_option("--set", o->sets, "Override a scenario key")->type_name("KEY=VALUE");
  sub->add_option("--out", o->out, "Output folder");
  AddForceFlag(sub);
  AddProgressFlag(sub, &o->progress);
  return [o]() -> int {
    const Scenario s = LoadScenarioChecked(o->scenario, o->sets);
    const BuiltLoop b = BuildLoopOrVerdict(s);
    std::set<std::string> grouped;
    for (const std::string& g : o->groups) {
      std::vector<std::string> names;
      std::stringstream ss(g);
      for (std::string p; std::getline(ss, p, ',');) {
        if (!b.plant->parameters().Has(p))
          throw InputError("--common-factor '" + g + "': '" + p +
                           "' is not a parameter of model '" + b.plant->name() + "'");
        if (!grouped.insert(p).second)
          throw InputError("--common-factor '" + g + "': parameter '" + p +
                           "' is already in a group (expected each parameter in at most one)");
        names.push_back(p);
      }
      if (names.empty() || g.back() == ',')
        throw InputError("--common-factor '" + g +
                         "': expected parameter names separated by commas");
      o->mc.common_factor_groups.push_back(names);
    }
    const RunResult nominal = RunClosedLoop(b.spec);
    // Each run keeps its per-sample records and its trajectory rows (every mc.output_dt s).
    const double rows = b.spec.simulation.t_final / o->mc.output_dt + 1;
    const double per_run = RecordBytes(nominal, rows);
    RequireMemory("montecarlo: --runs " + std::to_string(o->mc.runs), o->mc.runs * per_run,
                  std::to_string(o->mc.runs) + " runs x " + FormatBytes(per_run) + " per run");
    const auto dir = ResolveOutDir(o->out, "montecarlo");
    ProgressReporter progress("montecarlo", o->progress);
    const auto runs = RunMonteCarlo(b, o->mc, CountProgress(&progress, "runs"));
    progress.Finish();
    std::string plot_error;
    const MonteCarloSummary sum =
        WriteMonteCarloOutputs(dir, s, b, nominal, runs, o->mc, &plot_error);
    if (!plot_error.empty()) std::cerr << "etsdre: warning: " << plot_error << "\n";
    std::cout << "montecarlo: tracked " << sum.tracked << " of " << sum.runs << " runs (" << sum.ok
              << " reached t_f, " << sum.with_infeasible
              << " met an infeasible SDRE sample); the inputs can hold " << sum.can_hold
              << " of the plants (" << sum.can_hold_tracked << " of those tracked), not "
              << sum.cannot_hold << " (" << sum.cannot_hold_tracked << " tracked)";
    if (sum.hold_unknown > 0) std::cout << ", undecided " << sum.hold_unknown;
    std::cout << "; mean MSE " << sum.mean_mse << " (nominal " << nominal.mse << "); outputs in "
              << dir.string() << "\n";
    return kExitOk;
  };
}

static const SubcommandRegistration kRegistration{60, &RegisterMontecarlo};

}  // namespace etsdre::cli
