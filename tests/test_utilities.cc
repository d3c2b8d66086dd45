#include "test_utilities.h"

#include <Eigen/Eigenvalues>
#include <random>
#include <stdexcept>
#include <string>

#include "etsdre/version.h"

namespace etsdre::testing {

Eigen::MatrixXd RandomMatrix(int rows, int cols, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::MatrixXd M(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) M(i, j) = u(rng);
  return M;
}

Eigen::MatrixXd RandomSpd(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> e(0.1, 10.0);
  const Eigen::MatrixXd X = RandomMatrix(n, n, seed + 7919);
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(X);
  const Eigen::MatrixXd U = qr.householderQ();
  Eigen::VectorXd d(n);
  for (int i = 0; i < n; ++i) d(i) = e(rng);
  Eigen::MatrixXd S = U * d.asDiagonal() * U.transpose();
  return 0.5 * (S + S.transpose());
}

std::string InvalidArgumentMessage(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "<no std::invalid_argument thrown>";
}

std::string SourcePath(const std::string& relative) {
  return std::string(ETSDRE_SOURCE_DIR) + "/" + relative;
}

}  // namespace etsdre::testing
