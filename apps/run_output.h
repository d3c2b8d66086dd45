// What `etsdre simulate` (and the commands built on it) write for one run:
// summary.json, trajectory.csv, samples.csv and the PNG plots, all via atomic writes.
#pragma once

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/synthesis/simulation/simulation.h"

namespace etsdre::cli {

/// BuildLoop with the command line's error contract: bad input stays a ScenarioError (exit 2);
/// `gamma: auto` without an admissible gamma at X(0) becomes a VerdictError (exit 3) naming
/// the scenario file.
BuiltLoop BuildLoopOrVerdict(const Scenario& s);

/// The bytes a run's records take in memory: its per-sample records and `rows` trajectory rows
/// of r.columns (the memory estimate of a batch of runs like r).
double RecordBytes(const RunResult& r, double rows);

/// YAML tree to JSON (numbers stay numbers, "inf" stays a string).
nlohmann::json YamlToJson(const YAML::Node& node);

/// A finite double, or null for NaN/inf (JSON has neither).
nlohmann::json Number(double v);

/// summary.json content: metrics, status, gamma bookkeeping, the resolved scenario.
nlohmann::json SummaryJson(const Scenario& s, const BuiltLoop& b, const RunResult& r);

/// trajectory.csv text (header + one row per output instant).
std::string TrajectoryCsv(const RunResult& r);
/// samples.csv text: t, eta, transmitted, candidate(s), gamma*.
std::string SamplesCsv(const RunResult& r);

/// Which of the run plots WriteRunOutputs draws.
struct RunPlotOptions {
  bool tracking = true;  ///< tracking.png (false: the caller draws its own, e.g. Fig. 7)
};

/// Writes summary.json, trajectory.csv, samples.csv and the plots into dir.
/// The scenario name labels the plots. Returns false (and a reason) if plotting failed.
bool WriteRunOutputs(const std::filesystem::path& dir, const Scenario& s, const BuiltLoop& b,
                     const RunResult& r, std::string* plot_error, const RunPlotOptions& plots = {});

/// Value formatted for CSV with full precision.
std::string Csv(double v);

}  // namespace etsdre::cli
