// Shared helpers for the GoogleTest suite: seeded random systems and matrix checks.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>

namespace etsdre::testing {

/// A seeded random n x n matrix with entries uniform in [-1, 1].
Eigen::MatrixXd RandomMatrix(int rows, int cols, std::uint64_t seed);

/// A seeded random symmetric positive definite matrix (eigenvalues in [0.1, 10]).
Eigen::MatrixXd RandomSpd(int n, std::uint64_t seed);

/// The message of the std::invalid_argument that f() throws, or a marker when it throws none.
std::string InvalidArgumentMessage(const std::function<void()>& f);

/// Path of a file in the source tree (tests run from the build tree).
std::string SourcePath(const std::string& relative);

}  // namespace etsdre::testing
