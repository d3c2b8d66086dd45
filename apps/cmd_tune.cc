// `etsdre tune SCENARIO.yaml [--set key=value]... --out DIR`: searches the controller
// parameters named in the scenario's `tune:` section and writes the Pareto front
// (transmission rate against cost), docs/tuning.md.
#include <cstdio>
#include <iostream>

#include "batch_cli.h"
#include "cli_common.h"
#include "etsdre/synthesis/tuning/tuner.h"
#include "output_files.h"
#include "scenario_checks.h"
#include "tune_output.h"

namespace etsdre::cli {
namespace {

/// Tune's progress: evaluations of the phase's plan, the front size and the best cost so far.
std::function<void(const TuneProgress&)> TuneProgressLine(ProgressReporter* reporter,
                                                          const std::string& objective) {
  if (!reporter->enabled()) return {};
  return [reporter, objective](const TuneProgress& p) {
    char best[96];
    std::snprintf(best, sizeof best, "front %d, best %s %.6g", p.front_size, objective.c_str(),
                  p.best_objective);
    reporter->Update(p.phase + " evaluations", p.evaluations, p.planned, best);
  };
}

}  // namespace

Action RegisterTune(CLI::App& app) {
  auto* sub = app.add_subcommand(
      "tune",
      "Search sigma, gamma, alpha, Q, R, SDC weights and T (the scenario's tune: section) "
      "and write the Pareto front of transmission rate against cost");
  struct Opts {
    std::string scenario, out;
    std::vector<std::string> sets;
    int threads = -1;
    bool progress = false;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("scenario", o->scenario, "Scenario YAML file with a tune: section")->required();
  sub->add_option("--set", o->sets, "Override a scenario key: --set tune.search.seed=3")
      ->type_name("KEY=VALUE");
  sub->add_option("--out", o->out, "Output folder (default ./etsdre-out/tune-<timestamp>/)");
  AddForceFlag(sub);
  AddProgressFlag(sub, &o->progress);
  sub->add_option("--threads", o->threads,
                  "Worker threads (0: all cores; default: tune.search.threads)")
      ->check(IntegerIn(0, kMaxThreads));
  return BatchAction(sub, [o]() -> int {
    const Scenario s = LoadScenarioChecked(o->scenario, o->sets);
    NoteBatchContext(YAML::Dump(s.resolved));
    if (!s.resolved["tune"])
      throw InputError(o->scenario +
                       ": key 'tune': is required: expected a mapping naming the "
                       "searched parameters (docs/tuning.md)");
    const TuneSpec spec = ParseTuneSpec(s.resolved["tune"], o->scenario);
    TuneOptions opt;
    opt.threads = o->threads;
    if (spec.robust_plants > 0) opt.plants = RobustPlants(BuildLoop(s), spec, o->scenario);
    ProgressReporter progress("tune", o->progress);
    opt.progress = TuneProgressLine(&progress, spec.objective);
    TuneResult r;
    try {
      r = Tune(s, spec, opt);
    } catch (const ScenarioError&) {
      throw;
    } catch (const std::runtime_error& e) {
      throw VerdictError(o->scenario + ": " + e.what());
    }
    progress.Finish();
    if (!WritesOutputs()) return r.front.empty() ? kExitVerdict : kExitOk;
    const auto dir = ResolveOutDir(o->out, "tune");
    std::string plot_error;
    if (!WriteTuneOutputs(dir, s, spec, r, &plot_error))
      std::cerr << "etsdre: warning: " << plot_error << "\n";
    std::printf(
        "tune: %s: %zu non-dominated designs from %ld simulations in %.1f s on %d threads (%s)\n",
        s.resolved["name"].as<std::string>().c_str(), r.front.size(), r.evaluations, r.seconds,
        r.threads, r.method.c_str());
    std::printf("tune: %-12s %10s %12s %12s %8s\n", "design", "reduction%", spec.objective.c_str(),
                "mse", "tx");
    auto row = [](const TunePoint& p) {
      std::printf("tune: %-12s %10.2f %12.6g %12.6g %8d%s\n", p.label.c_str(),
                  100 * (1 - p.eval.rate), p.eval.objective, p.eval.mse, p.eval.transmissions,
                  p.eval.feasible() ? "" : "  (violates a constraint)");
    };
    for (const TunePoint& p : r.references) row(p);
    for (const TunePoint& p : r.front) row(p);
    for (const TunePoint& p : r.references) {
      const auto dom = DominatingPoints(r, p);
      std::string list;
      for (const auto& l : dom) list += (list.empty() ? "" : " ") + l;
      std::printf("tune: %s is dominated by %zu front designs%s%s\n", p.label.c_str(), dom.size(),
                  dom.empty() ? "" : ": ", list.c_str());
    }
    std::printf("tune: outputs in %s\n", dir.string().c_str());
    if (r.front.empty()) {
      std::cerr << "etsdre: verdict: no design met the constraints\n";
      return kExitVerdict;
    }
    return kExitOk;
  });
}

static const SubcommandRegistration kRegistration{40, &RegisterTune};

}  // namespace etsdre::cli
