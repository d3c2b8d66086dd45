// Files of `etsdre montecarlo`: runs.csv, summary.json and the overlay plot (Fig. 6).
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/verify/montecarlo/monte_carlo.h"

namespace etsdre::cli {

/// The --common-factor groups ("W,B0" each) as parameter names of `plant`.
/// @throws InputError naming the group when a name is not a parameter, is in two groups, or the
/// group is empty.
std::vector<std::vector<std::string>> CommonFactorGroups(const Model& plant,
                                                         const std::vector<std::string>& groups);

/// Throws InputError before the runs when `o.runs` runs like `nominal` (records and trajectory
/// rows every o.output_dt) would need more than kMaxMemoryBytes.
void RequireMonteCarloMemory(const BuiltLoop& b, const RunResult& nominal,
                             const MonteCarloOptions& o);

/// summary.json of `etsdre montecarlo` without the "plot" key (WriteMonteCarloOutputs adds it).
nlohmann::json MonteCarloSummaryJson(const Scenario& s, const BuiltLoop& b,
                                     const RunResult& nominal, const MonteCarloSummary& sum,
                                     const MonteCarloOptions& o);

MonteCarloSummary WriteMonteCarloOutputs(const std::filesystem::path& dir, const Scenario& s,
                                         const BuiltLoop& b, const RunResult& nominal,
                                         const std::vector<MonteCarloRun>& runs,
                                         const MonteCarloOptions& o, std::string* plot_error);

}  // namespace etsdre::cli
