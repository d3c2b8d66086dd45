// etsdre/verify/roa/roa_analysis.h — the whole region-of-attraction analysis of a scenario: what
// `etsdre roa` and the benchmark run.
//
//   Scenario s = LoadScenario("scenarios/roa/vanderpol-reversed.yaml");
//   RoaProblem p = BuildRoaProblem(s);      // field, candidate V (fitted if asked), oracle
//   RoaReport r = RunRoa(p);                // c* (Ipopt + NLopt), validation by simulation
//
// Coordinates. An autonomous model (no inputs) is analysed in its own state x around the
// origin (an equilibrium by the model contract). A controlled scenario is analysed as the
// closed loop of its controller with the reference held at z_d(reference_time): coordinates
// e = xi - H_d z_d - e_eq, xi = [x; u] the design state (u the actuator position when the input
// is augmented), e_eq the equilibrium of the continuous-time SDRE loop (SdreLoopField), which
// absorbs the steady offset a constant plant bias leaves (the ROV's net buoyancy). c* is
// computed for that continuous-time loop; the validation runs the sampled-data,
// event-triggered loop of the scenario (RunClosedLoop) from e + e_eq + H_d z_d.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/verify/roa/certificate.h"
#include "etsdre/verify/roa/level_set.h"
#include "etsdre/verify/roa/lyapunov_candidate.h"
#include "etsdre/verify/roa/lyapunov_fit.h"
#include "etsdre/verify/roa/roa_spec.h"
#include "etsdre/verify/roa/roa_validation.h"
#include "etsdre/verify/roa/sdre_loop_field.h"

namespace etsdre {

/// One round of roa.fit.rounds: c* of the fit at its start, the area of {V < c*} (2-D), the
/// states added after it, whether its fit is the one kept.
struct FitRoundReport {
  double c_star = 0, optimized_area = 0, seconds_fit = 0;
  int states_added = 0;
  bool kept = false;
};

struct RoaProblem {
  Scenario scenario;
  RoaSpec spec;
  bool loop = false;
  std::shared_ptr<const Model> model;  ///< autonomous case
  std::unique_ptr<BuiltLoop> built;    ///< loop case
  std::unique_ptr<VectorField> field;
  std::unique_ptr<LyapunovCandidate> V;
  std::unique_ptr<ConvergenceOracle> oracle;
  /// The fit (candidate: fitted) and its checks on training / held-out states.
  std::optional<LyapunovFitResult> fit;
  FitCheck fit_train, fit_held_out;
  /// c* of the Lyapunov-equation candidate that seeded the fit's training region.
  double fit_seed_c_star = 0;
  /// P0 of that seed candidate V0 = x^T P0 x (the quadratic the fit starts from; empty without
  /// a fit).
  Eigen::MatrixXd fit_seed_P;
  std::vector<FitRoundReport> fit_round_reports;  ///< roa.fit.rounds > 0
  std::vector<std::string> names;
  /// Loop case: the equilibrium e_eq (unshifted error coordinates) and the reference xi_d.
  Eigen::VectorXd equilibrium, design_reference;
};

/// @throws ScenarioError for bad input (the `roa` section, an oscillating reference, a model
///         without an equilibrium); std::runtime_error for a numerical verdict (the linearization
///         is not Hurwitz, no loop equilibrium, no admissible Riccati solution at it).
RoaProblem BuildRoaProblem(const Scenario& s);

/// A closed curve (for plots): the true region boundary where it is computable.
struct RegionBoundary {
  bool computed = false;
  std::string method;
  std::vector<Eigen::VectorXd> points;
};

/// A region's volume estimated by uniform samples in a box: volume = box volume x converged /
/// samples, standard_error = box volume x sqrt(p (1 - p) / samples) (binomial, p the converged
/// fraction; 0 when every or no sample converged). NaN / 0 when not sampled.
struct SampledVolume {
  double volume = std::numeric_limits<double>::quiet_NaN();
  double standard_error = std::numeric_limits<double>::quiet_NaN();
  int samples = 0, converged = 0;
  std::uint64_t seed = 0;
};

/// The volume of {x in [lo, hi] : oracle.Run(x) converges} from `samples` initial states drawn
/// uniformly in the box, sample i from std::mt19937_64(SplitMix64(seed + i)) (the same result
/// on any number of threads).
SampledVolume SampleRegionVolume(const ConvergenceOracle& oracle, const std::vector<double>& lo,
                                 const std::vector<double>& hi, int samples, std::uint64_t seed,
                                 int threads);

/// The volume (any dimension n >= 1) of the connected component of the origin's cell of
/// {V < c} within the box [lo, hi], counted on a grid of `cells_per_axis`^n cell centres, then
/// recounted on the component's bounding box (one cell of margin, up to three times while it
/// shrinks by a quarter or more), so that a set much smaller than the box still gets many cells.
/// With `within`, only cell centres inside its boxes count (the certified box-component).
double SublevelComponentVolume(const LyapunovCandidate& V, double c, const std::vector<double>& lo,
                               const std::vector<double>& hi, int cells_per_axis,
                               const BoxIndex* within = nullptr);

/// The sampled level of the origin's component (roa.certificate.region: component): on a grid
/// of cell centres in the domain box, the cells are flooded from the origin's cell in the order
/// of the smallest level at which each joins the origin's component of {V <= c} (the largest V
/// on its best path); c is that level at the first cell with Vdot >= 0 or on the edge of the
/// box (where the flood stops). Sampled: a pocket between grid points is missed.
struct ComponentLevel {
  bool found = false;
  double c = std::numeric_limits<double>::quiet_NaN();
  Eigen::VectorXd point;  ///< the cell centre that stopped the flood
  std::string stop;       ///< "Vdot >= 0" or "domain boundary"
  int cells_per_axis = 0;
  /// The flood's level of every cell (the smallest c at which it joins the origin's component
  /// of {V <= c} on the grid), cell (i_1, ..., i_n) at sum_k i_k N^k; and the box.
  std::vector<double> join;
  std::vector<double> lo, hi;
  /// join of the cell holding x (+inf outside the box).
  double JoinAt(const std::vector<double>& x) const;
};

/// ComponentLevel on `cells_per_axis`^n cells of [lo, hi]; cells within `r_min` of 0 do not
/// stop it. V at the cell centres is evaluated on `threads` threads (same result for any count).
ComponentLevel FindComponentLevel(const LyapunovCandidate& V, const VectorField& g,
                                  const std::vector<double>& lo, const std::vector<double>& hi,
                                  int cells_per_axis, double r_min, int threads = 1);

struct RoaReport {
  LevelSetResult level;
  /// roa.certificate.region: component — the sampled level of the origin's component, the
  /// certificate's upper end (found = false otherwise).
  ComponentLevel component_level;
  bool validated_ran = false;
  RoaValidationResult validation;
  RegionBoundary boundary;
  /// The interval certificate (ran = false with the reason when it cannot run).
  RoaCertificate certificate;
  /// 2-D only: areas (400 x 400 grid count of the connected component of the origin within the
  /// domain) of {V < certified c} and of {V < c*} (optimized), and of the true region (shoelace
  /// formula on the boundary), NaN when not computed.
  double certified_area = std::numeric_limits<double>::quiet_NaN();
  double optimized_area = std::numeric_limits<double>::quiet_NaN();
  double boundary_area = std::numeric_limits<double>::quiet_NaN();
  /// Autonomous fields of n >= 3 coordinates: the three fields above hold n-volumes
  /// (certified_area and optimized_area by SublevelComponentVolume on a VolumeGridCells(n)^n
  /// grid, boundary_area by SampleRegionVolume with roa.true_region_samples, when > 0); the
  /// sampled estimate with its standard error here.
  SampledVolume true_region_sampled;
  double seconds = 0;
};

/// Runs the level search, the certificate and (when enabled) the validation. Never throws for
/// numerical outcomes. `progress(done, total)` for the batches of runs, `certificate_progress`
/// (c, boxes) for the certificate's level attempts, `on_level` once c* is known.
/// Cells per axis of the n-D grid count (n >= 3): the largest N with N^n <= 2^21 (128 in 3-D).
int VolumeGridCells(int n);

RoaReport RunRoa(RoaProblem& p, const std::function<void(int, int)>& progress = {},
                 const CertificateProgress& certificate_progress = {},
                 const std::function<void(const LevelSetResult&)>& on_level = {});

/// The certificate of p.V for p.field below c_upper (ran = false with the reason when the
/// field or V has no interval extension or it is disabled).
RoaCertificate CertifyProblem(const RoaProblem& p, double c_upper,
                              const CertificateProgress& progress = {}, const JoinLevel& join = {});

/// For 2-D autonomous fields: the stable limit cycle of the time-reversed field (the boundary of
/// the origin's region of attraction when that is bounded by an unstable limit cycle, e.g. the
/// reversed Van der Pol oscillator), found by integrating -g from near the origin. In 1-D the two
/// nearest equilibria ±. Not computed otherwise.
RegionBoundary ComputeRegionBoundary(const VectorField& g, double radius_limit);

}  // namespace etsdre
