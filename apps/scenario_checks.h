// etsdre/apps/scenario_checks.h — the scenario as every subcommand loads it: LoadScenario, then
// the sections another subcommand reads (tune:, roa:, montecarlo:) validated too, so that a
// misspelt key is refused whichever subcommand reads the file.
#pragma once

#include <string>
#include <vector>

#include "etsdre/synthesis/scenario/scenario.h"

namespace etsdre::cli {

/// LoadScenario(path, sets) and CheckKeptSections.
Scenario LoadScenarioChecked(const std::string& path, const std::vector<std::string>& sets);

/// Validates tune: (ParseTuneSpec), roa: (ParseRoaSpec on the loop's or the model's
/// coordinates, and the size of a run of roa.horizon) and montecarlo: (reserved: no keys).
/// @throws ScenarioError "<file>: key '<section.key>': <expectation>".
void CheckKeptSections(const Scenario& s);

}  // namespace etsdre::cli
