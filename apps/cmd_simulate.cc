// `etsdre simulate SCENARIO.yaml [--set key=value]... --out DIR`: one closed-loop run.
#include <iostream>

#include "cli_common.h"
#include "output_files.h"
#include "run_output.h"
#include "scenario_checks.h"

namespace etsdre::cli {

Action RegisterSimulate(CLI::App& app) {
  auto* sub = app.add_subcommand("simulate",
                                 "One closed-loop run of a scenario: summary.json, "
                                 "trajectory.csv, samples.csv and plots");
  struct Opts {
    std::string scenario, out;
    std::vector<std::string> sets;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("scenario", o->scenario, "Scenario YAML file")->required();
  sub->add_option("--set", o->sets, "Override a scenario key: --set controller.sigma=0.5")
      ->type_name("KEY=VALUE");
  sub->add_option("--out", o->out, "Output folder (default ./etsdre-out/simulate-<timestamp>/)");
  AddForceFlag(sub);
  return [o]() -> int {
    const Scenario s = LoadScenarioChecked(o->scenario, o->sets);
    const BuiltLoop b = BuildLoopOrVerdict(s);
    const RunResult r = RunClosedLoop(b.spec);
    const auto dir = ResolveOutDir(o->out, "simulate");
    std::string plot_error;
    if (!WriteRunOutputs(dir, s, b, r, &plot_error))
      std::cerr << "etsdre: warning: " << plot_error << "\n";
    std::cout << "simulate: " << s.resolved["name"].as<std::string>() << ": " << r.status << ": "
              << r.message << "\n"
              << "simulate: hold " << ToString(b.spec.controller.hold) << ": " << r.messages()
              << " messages of " << r.message_size << " numbers, payload " << r.payload()
              << " numbers\n"
              << "simulate: gamma used " << b.gamma
              << (b.gamma_auto ? " (auto: (1 + margin) gamma*(X0))" : "") << "; outputs in "
              << dir.string() << "\n";
    if (r.status != RunStatus::kOk) {
      std::cerr << "etsdre: verdict: " << r.status << ": " << r.message << "\n";
      return kExitVerdict;
    }
    return kExitOk;
  };
}

static const SubcommandRegistration kRegistration{20, &RegisterSimulate};

}  // namespace etsdre::cli
