// etsdre/apps/care_input.h — the reader of `etsdre care FILE.json` (cmd_care.cc), split out so
// that the fuzz harness (tests/fuzz/care_json_fuzz.cc) runs the same checks.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>

#include "etsdre/synthesis/riccati/game_riccati.h"
#include "etsdre/synthesis/riccati/gamma_star.h"

namespace etsdre::cli {

/// The largest input file of `etsdre care` (bytes): a 1000-state problem in JSON is ~40 MB.
inline constexpr std::size_t kMaxCareFileBytes = 64u << 20;
/// The most states `etsdre care` accepts (the 2n x 2n Hamiltonian's Schur form: ~200 n^3 flops).
inline constexpr int kMaxCareStates = 1000;

struct CareInput {
  GameRiccatiProblem problem;
  Eigen::MatrixXd P0;
  /// Key "tolerances" (docs/riccati.md, "Input of etsdre care"); the library defaults otherwise.
  GameRiccatiOptions options;
  /// Key "gamma_star": the search of `etsdre care --gamma-star`.
  GammaStarOptions gamma_star;
};

/// Reads the optional object doc["tolerances"] into `options` (keys of GameRiccatiOptions by
/// name: docs/riccati.md, "Input of etsdre care"; the Python package's care and gamma_star take
/// the same keys). @throws InputError "<file>: key 'tolerances.<k>': expected ..." (exit 2).
void ReadCareTolerances(const nlohmann::json& doc, GameRiccatiOptions* options,
                        const std::string& file);

/// Parses and validates the JSON text of `file`: keys A, B1, B2, Q, R (matrices, Q and R also a
/// number s for s I), gamma, P0, tolerances, gamma_star.
/// @throws InputError "<file>: key '<k>': <expectation>" (exit 2).
CareInput ParseCareInput(const std::string& text, const std::string& file);

}  // namespace etsdre::cli
