// What `etsdre tune` writes: pareto.csv, pareto.json (docs/interfaces: one row per
// non-dominated design with every tuned parameter, cost, reduction_percent, mse), the scenario
// of every front point under points/, the reference designs under references/, and
// pareto.png (the front with the periodic SDRE baseline and the reference sigma designs).
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "etsdre/synthesis/tuning/tuner.h"

namespace etsdre::cli {

/// Labels of the front points that dominate `ref` (no higher rate and cost, one strictly lower).
std::vector<std::string> DominatingPoints(const TuneResult& r, const TunePoint& ref);

nlohmann::json TuneJson(const Scenario& s, const TuneSpec& spec, const TuneResult& r);
std::string TuneCsv(const TuneResult& r, bool references);

/// Writes every file into dir. Returns false (with the reason) if only the plot failed.
bool WriteTuneOutputs(const std::filesystem::path& dir, const Scenario& s, const TuneSpec& spec,
                      const TuneResult& r, std::string* plot_error);

}  // namespace etsdre::cli
