// etsdre/synthesis/scenario/scenario.h — YAML scenarios: strict validation, defaults, --set
// overrides.
//
// A scenario names the model (built-in or plugin), its SDC factorization, the plant's initial
// state and parameters, the reference, the controller and the simulation (docs/scenarios.md
// lists every key). Loading is strict: an unknown key, a wrong type, an out-of-range value or
// a wrong dimension throws ScenarioError with "<file>: key '<dotted.key>': <expectation>".
//
//   Scenario s = LoadScenario("scenarios/rov-paper.yaml", {"controller.sigma=0.5"});
//   BuiltLoop loop = BuildLoop(s);          // creates the models, resolves gamma: auto
//   RunResult r = RunClosedLoop(loop.spec);
#pragma once

#include <yaml-cpp/yaml.h>

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "etsdre/models/model.h"
#include "etsdre/synthesis/scenario/scenario_spec.h"
#include "etsdre/synthesis/simulation/simulation.h"

namespace etsdre {

/// Bad scenario input (the CLI exits 2 with the message).
struct ScenarioError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

struct Scenario {
  std::string source;    ///< file it came from ("<string>" for text)
  std::string base_dir;  ///< folder of the file, for relative plugin paths
  /// The scenario with every default filled in (what summary.json records and what a
  /// rerun needs); overrides already applied.
  YAML::Node resolved;
  /// The same, typed (resolved == SpecToYaml(spec) after loading); what BuildLoop reads.
  ScenarioSpec spec;
  /// The models, built once while validating: design (model.*) and truth (plant.parameters).
  std::shared_ptr<const Model> design, plant;
};

/// Validates a raw scenario tree (overrides applied) into spec, models and resolved.
Scenario ResolveScenario(const YAML::Node& raw, const std::string& source,
                         const std::string& base_dir);

/// Design-state names: the model's states, then its inputs when augmented.
std::vector<std::string> DesignStateNames(const Model& m, bool augment);

/// Reads and validates a scenario file; `overrides` are "dotted.key=value" strings whose
/// value is parsed as YAML (so lists and numbers work: plant.initial_state=[0,0,-1,0]).
Scenario LoadScenario(const std::string& path, const std::vector<std::string>& overrides = {});
/// Same, from YAML text (`source` names it in messages).
Scenario LoadScenarioText(const std::string& yaml, const std::string& source,
                          const std::vector<std::string>& overrides = {},
                          const std::string& base_dir = ".");
/// Applies one "dotted.key=value" override to a YAML tree (creates missing maps).
void ApplyOverride(YAML::Node& root, const std::string& assignment, const std::string& source);

/// Models built from a scenario, and the loop spec borrowing them.
struct BuiltLoop {
  std::shared_ptr<const Model> design;
  std::shared_ptr<const Model> plant;
  LoopSpec spec;
  /// gamma as resolved ("auto" becomes (1 + margin) gamma*(X0)); gamma*(X0) when computed.
  double gamma = 0;
  double gamma_star_initial = std::numeric_limits<double>::quiet_NaN();
  bool gamma_auto = false;
};

/// Creates the models and the LoopSpec. Throws ScenarioError for bad input and
/// std::runtime_error for "gamma: auto" when no admissible gamma exists at X0.
BuiltLoop BuildLoop(const Scenario& s);

/// Same with other plant (truth) parameters, for Monte Carlo draws; the design is shared.
BuiltLoop BuildLoopWithPlant(const Scenario& s, const BuiltLoop& base,
                             std::shared_ptr<const Model> plant);

/// Emits the resolved scenario as YAML text (block style, keys in schema order).
std::string ScenarioToYaml(const Scenario& s);

}  // namespace etsdre
