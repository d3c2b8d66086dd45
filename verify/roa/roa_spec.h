// etsdre/verify/roa/roa_spec.h — the `roa:` section of a scenario, validated strictly.
//
// Every key is optional; unknown keys, wrong types and out-of-range values throw ScenarioError
// "<file>: key 'roa.<key>': expected ...". docs/roa.md lists the keys:
//
//   roa:
//     candidate: lyapunov_equation   # | quadratic | polynomial | sdre | sdre_frozen | sdc_lyapunov
//     | fitted Q: [[1, 0], [0, 1]]            # lyapunov_equation / sdc_lyapunov: A^T P + P A = -Q
//     P: [[1.5, -0.5], [-0.5, 1]]    # quadratic: V = x^T P x
//     terms: [{coefficient: 1, exponents: [2, 0]}]   # polynomial
//     fit: {degree: 2, samples: 300, region_factor: 1.5, ...}       # fitted (lyapunov_fit.h)
//          {target: zubov, sampling: domain, rounds: 8, ...}      # boundary-reaching fits
//     level_set: {r_min: 1.0e-3, domain: {lower: [..], upper: [..]}, starts: 24, ...}
//     certificate: {enabled: true, relative_gap: 1.0e-3, max_boxes: 200000, split: smear, ...}
//     validation: {samples_at_c_star: 1000, samples_per_level: 200, final_samples: 1000, ...}
//     reference_time: 0              # loops: the reference value z_d(t) held constant
//     slices: [[x1, x2]]             # coordinate pairs to plot (names or indices)
#pragma once

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "etsdre/verify/roa/certificate.h"
#include "etsdre/verify/roa/level_set.h"
#include "etsdre/verify/roa/lyapunov_candidate.h"
#include "etsdre/verify/roa/lyapunov_fit.h"
#include "etsdre/verify/roa/roa_validation.h"

namespace etsdre {

struct RoaSpec {
  int dimension = 0;  ///< n, the number of coordinates (set by ParseRoaSpec)
  std::string candidate = "lyapunov_equation";
  Eigen::MatrixXd Q;                  ///< empty: identity
  Eigen::MatrixXd P;                  ///< quadratic
  std::vector<PolynomialTerm> terms;  ///< polynomial
  LyapunovFitOptions fit;
  FitDataOptions fit_data;
  int fit_samples = 300;           ///< training initial states
  int fit_held_out = 300;          ///< held-out states for the check
  double fit_region_factor = 1.5;  ///< training states uniform in {V0 <= factor c0*}
  /// sublevel: training states in {V0 <= region_factor c0*}; domain: uniform in the domain box.
  std::string fit_sampling = "sublevel";
  int fit_rounds = 0;              ///< alternations of fit and level (roa_analysis.cc)
  int fit_boundary_samples = 200;  ///< states added per round near {V = c*}
  double fit_boundary_band = 0.1;  ///< the band |V - c*| <= band c*
  std::uint64_t fit_seed = 1;
  LevelSetOptions level_set;
  CertificateOptions certificate;  ///< roa.certificate (certificate.h)
  bool validate = true;
  RoaValidationOptions validation;
  AutonomousOracleOptions autonomous;
  double horizon = 0;  ///< loops: overrides simulation.t_final when > 0
  double reference_time = 0;
  /// 2-D autonomous fields without a limit-cycle boundary: the true region within the domain by
  /// a grid of N x N simulated initial states (0: not computed).
  int true_region_grid = 0;
  /// Fields of three and more coordinates (autonomous): the true region's volume within the
  /// domain by N uniform initial states in the box, each simulated to convergence (0: not
  /// computed), drawn from SplitMix64(true_region_seed + i).
  int true_region_samples = 0;
  std::uint64_t true_region_seed = 1;
  std::vector<std::pair<int, int>> slices;
};

/// Parses `roa` (may be null: all defaults) for n coordinates named `names` (the field's
/// coordinate names; a name may also be given without its "e_" prefix).
/// @throws ScenarioError naming `source` and the key.
RoaSpec ParseRoaSpec(const YAML::Node& roa, int n, const std::vector<std::string>& names, bool loop,
                     const std::string& source);

/// Every key of the roa: section, dotted ("roa.level_set.starts").
std::vector<std::string> RoaKeys();

/// The spec with every default filled in (for roa.json), written by the key tables that
/// ParseRoaSpec reads (roa_spec.cc: FitFields, LevelSetFields, ValidationFields).
YAML::Node RoaSpecToYaml(const RoaSpec& spec, const std::vector<std::string>& names);

}  // namespace etsdre
