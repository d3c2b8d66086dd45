// etsdre/benchmarks/paper/reproduce.h — the paper's experiments as one library call.
//
// ReproducePaper runs every table and figure of the paper (ROV depth control) from the shipped
// scenarios and returns typed results: the Table III designs (looked up by name), the gamma
// finding (gamma = 1 is infeasible), the check of (8) in the paper's own coordinates, the Fig. 6
// Monte Carlo (independent and W/B0-coupled draws) and the Fig. 7 run, with the paper's printed
// numbers (paper_values.h) beside them; and, when ReproduceOptions names them, "Beyond the paper"
// (BeyondThePaper): the shipped offset-free designs with model-based holds against the
// paper-form periodic SDRE, with the zero-order-hold bound (loop_hold_analysis.h). It writes no
// file and prints nothing: progress goes to a callback; `etsdre reproduce-paper`
// (apps/cmd_reproduce.cc) writes the files and report.md.
//
//   const etsdre::paper::PaperReproduction r = etsdre::paper::ReproducePaper(options);
//   r.table3.Row("sigma = 0.35").result.transmissions;
//   r.beyond.Row(etsdre::paper::BeyondThePaper::kGenerator).CostRatio();
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "etsdre/benchmarks/paper/paper_values.h"
#include "etsdre/synthesis/riccati/game_riccati.h"
#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/synthesis/simulation/loop_hold_analysis.h"
#include "etsdre/synthesis/simulation/simulation.h"
#include "etsdre/verify/montecarlo/monte_carlo.h"

namespace etsdre::paper {

/// Inputs of the reproduction: the shipped files and the Monte Carlo settings.
struct ReproduceOptions {
  std::filesystem::path paper_scenario;  ///< scenarios/rov-paper.yaml
  std::filesystem::path fig7_scenario;   ///< scenarios/rov-fig7.yaml
  std::filesystem::path paper_values;    ///< benchmarks/paper/paper_values.yaml
  /// "Beyond the paper": the offset-free designs (all empty: the section is not run).
  std::filesystem::path generator_scenario;          ///< scenarios/rov-generator.yaml
  std::filesystem::path packet_scenario;             ///< scenarios/rov-packet.yaml
  std::filesystem::path generator_settled_scenario;  ///< scenarios/rov-generator-settled.yaml
  std::filesystem::path offset_free_scenario;        ///< scenarios/rov-offset-free.yaml (zoh)
  std::filesystem::path fig7_packet_scenario;        ///< scenarios/rov-fig7-packet.yaml
  int runs = 100;                                    ///< Monte Carlo runs for Fig. 6
  std::uint64_t seed = 2019;                         ///< Monte Carlo base seed
  int threads = 0;                                   ///< worker threads (0: all cores)
};

/// Progress of a stage: `done` of `total` steps (total 1 for a stage that is one step).
struct ReproduceProgress {
  std::string stage;  ///< "Table III and Fig. 7", "gamma finding", "Monte Carlo", ...
  int done = 0;
  int total = 0;
};
/// Called from the calling thread.
using ReproduceProgressFn = std::function<void(const ReproduceProgress&)>;

/// One closed-loop run of a named design.
struct DesignRun {
  std::string name;    ///< "sigma = 0.35", "periodic SDRE", "Fig. 7"
  std::string folder;  ///< where its files go: "table3/sigma_0.35", "fig7"
  double sigma = 0;    ///< trigger parameter (0 for the periodic baseline)
  bool periodic = false;
  Scenario scenario;
  BuiltLoop loop;
  RunResult result;
  /// Largest applied fin angle in degrees (NaN when the run kept no input).
  double MaxFinDegrees() const;
};

/// Table III: the four sigma designs and the periodic SDRE baseline.
struct Table3 {
  std::vector<DesignRun> rows;  ///< sigma = 1, 0.9, 0.5, 0.35, then "periodic SDRE"
  /// The row named `name`; throws std::out_of_range when there is none.
  const DesignRun& Row(std::string_view name) const;
  const DesignRun& Periodic() const { return Row(kPeriodic); }
  /// The design the robustness studies and the gamma finding use (sigma = 0.35).
  const DesignRun& Base() const { return Row(kBase); }
  static constexpr std::string_view kPeriodic = "periodic SDRE";
  static constexpr std::string_view kBase = "sigma = 0.35";
};

/// (8) at X(0) in the paper's 9-state coordinates (25), for one gamma.
struct PaperCoordinatesCheck {
  double gamma = 0;
  GameRiccatiSummary summary;
};

/// One periodic run at a fixed gamma (`on_infeasible: hold`).
struct GammaSweepRow {
  std::string gamma;  ///< as given to the scenario ("inf" for LQR)
  RunStatus status = RunStatus::kOk;
  double cost = 0, mse = 0, max_fin_deg = 0;
  std::size_t infeasible = 0;
};

/// Why every run uses gamma = (1 + margin) gamma*(X0) and not the printed gamma.
struct GammaFinding {
  double gamma_star_initial = 0;  ///< gamma*(X0) of the base design
  double gamma_star_max = 0;      ///< largest gamma*(X(iT)) along the periodic run
  double gamma_used = 0;          ///< the base design's resolved gamma
  double gamma_margin = 0;        ///< controller.gamma_margin of the base design
  std::vector<PaperCoordinatesCheck> paper_coordinates;  ///< printed gamma first
  std::vector<GammaSweepRow> sweep;
};

/// A Monte Carlo study of the base design (Fig. 6).
struct MonteCarloStudy {
  MonteCarloOptions options;
  std::vector<MonteCarloRun> runs;
  MonteCarloSummary summary;
};

/// Transmissions in the settled windows before each step of the base run (t in [10, 15),
/// [25, 30), [40, 45)): the offset-equilibrium effect on the reductions.
struct SteadyWindows {
  int transmitted = 0;
  int samples = 0;
};

/// Settled-window figures of one run: the mean |S - ref_S| over the trajectory rows with
/// a <= t < b (every tracked state S with a column ref_S, all windows together) and the
/// transmissions at the samples with a <= t < b (scripts/settled_windows.py computes the same
/// from the files).
struct SettledWindows {
  double mean_abs_error = 0;  ///< NaN when no trajectory row falls in a window
  int rows = 0;               ///< trajectory rows counted (times tracked states)
  int transmitted = 0;
  int samples = 0;
};

/// The settled windows [10, 15), [25, 30), [40, 45) of the paper's step reference.
std::vector<std::pair<double, double>> PaperSettledWindows();
/// SettledWindows of `r` over `windows` (needs r.columns "t" first, as RunClosedLoop writes).
SettledWindows ComputeSettledWindows(const RunResult& r,
                                     const std::vector<std::pair<double, double>>& windows);

/// One design of "Beyond the paper", against its paper-form periodic baseline.
struct BeyondRow {
  DesignRun run;
  std::string hold;          ///< controller.hold of the scenario (zoh, generator, packet)
  double cost_periodic = 0;  ///< J of the paper-form periodic SDRE on the same reference
  int samples_periodic = 0;  ///< its messages (every sample)
  SettledWindows settled;    ///< empty (samples 0) for a reference without settled windows
  double CostRatio() const { return run.result.cost / cost_periodic; }
  /// 100 (1 - messages / periodic messages).
  double FewerMessagesPercent() const {
    return 100.0 * (1.0 - double(run.result.messages()) / samples_periodic);
  }
};

/// Offset-free designs with model-based holds (issue 12), with the zero-order-hold bound.
struct BeyondThePaper {
  std::vector<BeyondRow> rows;      ///< generator, packet, generator (settled), zoh, Fig. 7 packet
  DesignRun fig7_periodic;          ///< rov-fig7.yaml with controller.trigger=periodic
  SettledWindows periodic_settled;  ///< of Table III's periodic SDRE
  LoopHoldAnalysis zoh_bound;       ///< the offset-free zoh design at its last set-point
  bool ran() const { return !rows.empty(); }
  /// The row named `name`; throws std::out_of_range when there is none.
  const BeyondRow& Row(std::string_view name) const;
  static constexpr std::string_view kGenerator = "generator";
  static constexpr std::string_view kPacket = "packet";
  static constexpr std::string_view kSettled = "generator, R = 0.5";
  static constexpr std::string_view kZoh = "offset-free zoh";
  static constexpr std::string_view kFig7Packet = "Fig. 7, packet";
};

/// Everything ReproducePaper found, with the paper's numbers beside it.
struct PaperReproduction {
  PaperValues paper;
  Table3 table3;
  GammaFinding gamma;
  MonteCarloStudy fig6;          ///< every parameter drawn independently
  MonteCarloStudy fig6_coupled;  ///< W and B0 drawn with one common factor
  DesignRun fig7;
  SteadyWindows steady;
  BeyondThePaper beyond;  ///< empty unless ReproduceOptions names its scenarios
};

/// Runs the whole reproduction. Throws ScenarioError for bad scenario input,
/// PaperValuesError for a bad paper-values file and std::runtime_error (naming the scenario)
/// when a design has no admissible gamma at X(0).
PaperReproduction ReproducePaper(const ReproduceOptions& options,
                                 const ReproduceProgressFn& progress = {});

}  // namespace etsdre::paper
