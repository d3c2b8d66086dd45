// Shared helpers for the GoogleTest suite: seeded random systems and matrix checks.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>

namespace etsdre::testing {

/// A seeded random n x n matrix with entries uniform in [-1, 1].
Eigen::MatrixXd RandomMatrix(int rows, int cols, std::uint64_t seed);

/// A seeded random symmetric positive definite matrix (eigenvalues in [0.1, 10]).
Eigen::MatrixXd RandomSpd(int n, std::uint64_t seed);

/// Path of a file in the source tree (tests run from the build tree).
std::string SourcePath(const std::string& relative);

}  // namespace etsdre::testing
