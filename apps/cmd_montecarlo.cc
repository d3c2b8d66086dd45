// `etsdre montecarlo SCENARIO.yaml --runs N --spread S --seed K --out DIR`: robustness runs.
#include <iostream>

#include "batch_cli.h"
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
    std::string witness_from = ToString(WitnessFrom::kLastStep);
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
  o->mc.witness_runs = 16;
  sub->add_option("--witness-runs", o->mc.witness_runs,
                  "Holdable runs that miss searched for a fin history that tracks (the first K, "
                  "in run order; 0: no check)")
      ->check(IntegerIn(0, kMaxRuns))
      ->capture_default_str();
  sub->add_option("--witness-evaluations", o->mc.witness.max_evaluations,
                  "Search-model evaluations per SLSQP start of that check")
      ->check(IntegerIn(1, 100000))
      ->capture_default_str();
  sub->add_option("--witness-starts", o->mc.witness.starts,
                  "SLSQP starts of that check (its best initial fin histories)")
      ->check(IntegerIn(1, 100))
      ->capture_default_str();
  sub->add_option("--witness-substeps", o->mc.witness.substeps,
                  "RK4 steps per sampling interval of that check's search model")
      ->check(IntegerIn(1, 1000))
      ->capture_default_str();
  sub->add_option("--witness-from", o->witness_from,
                  "Where that check's search begins: last_step (from the law's state at the "
                  "last set-point change before the window), rest (from rest at the trim of the "
                  "set-point before it) or start (from t = 0 over every settled window, "
                  "non-anticipative)")
      ->check(CLI::IsMember(std::vector<std::string>{ToString(WitnessFrom::kLastStep),
                                                     ToString(WitnessFrom::kRest),
                                                     ToString(WitnessFrom::kStart)}))
      ->capture_default_str();
  sub->add_option("--set", o->sets, "Override a scenario key")->type_name("KEY=VALUE");
  sub->add_option("--out", o->out, "Output folder");
  AddForceFlag(sub);
  AddProgressFlag(sub, &o->progress);
  return BatchAction(sub, [o]() -> int {
    ParseWitnessFrom(o->witness_from, &o->mc.witness.from);  // checked by IsMember
    const Scenario s = LoadScenarioChecked(o->scenario, o->sets);
    NoteBatchContext(YAML::Dump(s.resolved));
    const BuiltLoop b = BuildLoopOrVerdict(s);
    o->mc.common_factor_groups = CommonFactorGroups(*b.plant, o->groups);
    const RunResult nominal = RunClosedLoop(b.spec);
    RequireMonteCarloMemory(b, nominal, o->mc);
    const auto dir =
        WritesOutputs() ? ResolveOutDir(o->out, "montecarlo") : std::filesystem::path();
    ProgressReporter progress("montecarlo", o->progress);
    auto runs = RunMonteCarlo(b, o->mc, CountProgress(&progress, "runs"));
    progress.Finish();
    if (!WritesOutputs()) return kExitOk;
    CheckHoldableMisses(b, o->mc, &runs);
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
    if (o->mc.witness_runs > 0 && sum.can_hold > sum.can_hold_tracked) {
      std::cout << "; of the holdable misses, a fin history within the bounds tracks (witness) "
                << sum.witness_reachable << ", no witness found (local search) "
                << sum.witness_none;
      if (sum.witness_not_applicable > 0)
        std::cout << ", not applicable " << sum.witness_not_applicable;
      if (sum.witness_unchecked > 0) std::cout << ", unchecked " << sum.witness_unchecked;
    }
    std::cout << "; mean MSE " << sum.mean_mse << " (nominal " << nominal.mse << "); outputs in "
              << dir.string() << "\n";
    return kExitOk;
  });
}

static const SubcommandRegistration kRegistration{60, &RegisterMontecarlo};

}  // namespace etsdre::cli
