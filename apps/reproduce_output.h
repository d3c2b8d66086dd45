// Files of `etsdre reproduce-paper`, written from the typed results of ReproducePaper
// (benchmarks/paper/reproduce.h): one run folder per design (table3/*, fig7/, beyond/*), the gamma
// CSVs, table3.csv, the Fig. 6 Monte Carlo folders, Figs. 3-5 and 7 (shipped scripts
// apps/plots/*.gp) and report.md. Every number comes from the results; nothing here runs a
// simulation.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "etsdre/benchmarks/paper/reproduce.h"

namespace etsdre::cli {

/// gamma/paper_coordinates_x0.csv: (8) at X(0) in the paper's coordinates, one row per gamma.
std::string PaperCoordinatesCsv(const paper::GammaFinding& g);
/// gamma/gamma_sweep.csv: the periodic baseline at fixed gammas.
std::string GammaSweepCsv(const paper::GammaFinding& g);
/// table3/table3.csv: one row per design with the paper's numbers beside ours.
std::string Table3Csv(const paper::PaperReproduction& r);

/// beyond/beyond.csv: the "Beyond the paper" designs against the paper-form periodic SDRE.
std::string BeyondCsv(const paper::PaperReproduction& r);

/// Writes every file but report.md into dir (`threads` workers for the run folders).
/// Returns the warnings (failed plots); the files are written regardless.
std::vector<std::string> WriteReproduceFiles(const std::filesystem::path& dir,
                                             const paper::PaperReproduction& r, int threads);

/// What report.md says about how it was produced.
struct ReportContext {
  std::filesystem::path dir;  ///< the output folder
  std::uint64_t seed = 0;     ///< Monte Carlo base seed
  int runs = 0;               ///< Monte Carlo runs
  double seconds = 0;         ///< wall time until the report
};

/// report.md: every number the paper states beside ours, with the reading and deviations.
std::string ReportMarkdown(const paper::PaperReproduction& r, const ReportContext& c);

}  // namespace etsdre::cli
