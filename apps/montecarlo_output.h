// Files of `etsdre montecarlo`: runs.csv, summary.json and the overlay plot (Fig. 6).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/verify/montecarlo/monte_carlo.h"

namespace etsdre::cli {

MonteCarloSummary WriteMonteCarloOutputs(const std::filesystem::path& dir, const Scenario& s,
                                         const BuiltLoop& b, const RunResult& nominal,
                                         const std::vector<MonteCarloRun>& runs,
                                         const MonteCarloOptions& o, std::string* plot_error);

}  // namespace etsdre::cli
