// tests/riccati_test_problems.h — Riccati test problems shared by the tests and the benchmark:
// seeded random game problems and the ROV-like tracking form (plant block w, q, z, theta, fin
// angle; 4-state reference block -1e-4 I with a coupling block).
#pragma once

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

#include "etsdre/synthesis/riccati/game_riccati.h"

namespace etsdre::testing {

inline Eigen::MatrixXd Uniform(int rows, int cols, std::mt19937_64& rng, double half_width = 1) {
  std::uniform_real_distribution<double> u(-half_width, half_width);
  Eigen::MatrixXd M(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) M(i, j) = u(rng);
  return M;
}

inline Eigen::MatrixXd SpdMatrix(int n, std::mt19937_64& rng, double lo = 0.1, double hi = 10) {
  const Eigen::MatrixXd U =
      Eigen::HouseholderQR<Eigen::MatrixXd>(Uniform(n, n, rng)).householderQ();
  std::uniform_real_distribution<double> e(lo, hi);
  Eigen::VectorXd d(n);
  for (int i = 0; i < n; ++i) d(i) = e(rng);
  Eigen::MatrixXd S = U * d.asDiagonal() * U.transpose();
  return 0.5 * (S + S.transpose());
}

/// The scalar game a, b1, b2, q, r (closed forms in game_riccati_test.cc and gamma_star_test.cc).
inline GameRiccatiProblem ScalarProblem(double a, double b1, double b2, double q, double r,
                                        double gamma = std::numeric_limits<double>::infinity()) {
  GameRiccatiProblem p;
  p.A = Eigen::MatrixXd::Constant(1, 1, a);
  p.B1 = Eigen::MatrixXd::Constant(1, 1, b1);
  p.B2 = Eigen::MatrixXd::Constant(1, 1, b2);
  p.Q = Eigen::MatrixXd::Constant(1, 1, q);
  p.R = Eigen::MatrixXd::Constant(1, 1, r);
  p.gamma = gamma;
  return p;
}

/// A random problem: A with entries in [-1, 1] / sqrt(n) (spectral radius about 0.6, generically
/// unstable), B1, B2 random (so (A, B1) is controllable with probability one), Q, R symmetric
/// positive definite. Pitfall: with one input and n >~ 15 such pairs are nearly uncontrollable
/// and ||P|| ~ 1e7..1e15 (SB02MD then returns INFO = 0 with a residual of 0.2 at n = 27); the
/// tests use m >= 1 + n / 4 inputs.
inline GameRiccatiProblem RandomProblem(int n, int m, int q, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  GameRiccatiProblem p;
  p.A = Uniform(n, n, rng) / std::sqrt(static_cast<double>(n));
  p.B1 = Uniform(n, m, rng);
  p.B2 = Uniform(n, q, rng);
  p.Q = SpdMatrix(n, rng);
  p.R = SpdMatrix(m, rng, 0.5, 2);
  return p;
}

/// RandomProblem(n, m, 0, seed) with a known mode block `hidden` (h x h) that B1 does not reach:
/// A = V [A0 0; 0 hidden] V^T, B1 = V [B0; 0] with V a random orthogonal matrix, so that
/// (A, B1) has exactly the eigenvalues of `hidden` as uncontrollable modes (A0, B0 from
/// RandomProblem(n - h, m, ...) are controllable with probability one).
inline GameRiccatiProblem HiddenModeProblem(int n, int m, const Eigen::MatrixXd& hidden,
                                            std::uint64_t seed) {
  const int h = static_cast<int>(hidden.rows());
  GameRiccatiProblem p = RandomProblem(n - h, m, 0, seed);
  std::mt19937_64 rng(seed + 1);
  const Eigen::MatrixXd V =
      Eigen::HouseholderQR<Eigen::MatrixXd>(Uniform(n, n, rng)).householderQ();
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n), B = Eigen::MatrixXd::Zero(n, m);
  A.topLeftCorner(n - h, n - h) = p.A;
  A.bottomRightCorner(h, h) = hidden;
  B.topRows(n - h) = p.B1;
  p.A = V * A * V.transpose();
  p.B1 = V * B;
  p.B2.resize(n, 0);
  p.Q = SpdMatrix(n, rng);
  return p;
}

/// ||A^T P + P A - P G P + Q||_F / (||Q|| + ||A^T P + P A|| + ||P G P||), written out
/// independently of the library.
inline double IndependentResidual(const GameRiccatiProblem& p, const Eigen::MatrixXd& P) {
  Eigen::MatrixXd G = p.B1 * p.R.inverse() * p.B1.transpose();
  if (p.B2.cols() > 0 && std::isfinite(p.gamma)) G -= p.B2 * p.B2.transpose() / (p.gamma * p.gamma);
  const Eigen::MatrixXd lin = p.A.transpose() * P + P * p.A, quad = P * G * P;
  return (lin - quad + p.Q).norm() / (p.Q.norm() + lin.norm() + quad.norm());
}

inline double MaxRealEig(const Eigen::MatrixXd& M) {
  return Eigen::EigenSolver<Eigen::MatrixXd>(M, false).eigenvalues().real().maxCoeff();
}

inline Eigen::MatrixXd ClosedLoop(const GameRiccatiProblem& p, const Eigen::MatrixXd& P) {
  Eigen::MatrixXd G = p.B1 * p.R.inverse() * p.B1.transpose();
  if (p.B2.cols() > 0 && std::isfinite(p.gamma)) G -= p.B2 * p.B2.transpose() / (p.gamma * p.gamma);
  return p.A - G * P;
}

/// The tracking form of tracking_riccati.h.
struct TrackingProblem {
  Eigen::MatrixXd Aa, Aad, Ad, B1a, B2a, Qa, R;
  double gamma = 10;

  int na() const { return static_cast<int>(Aa.rows()); }
  int nd() const { return static_cast<int>(Ad.rows()); }
  /// The assembled (na + nd)-state problem.
  GameRiccatiProblem Full() const {
    const int a = na(), d = nd(), n = a + d;
    GameRiccatiProblem p;
    p.A = Eigen::MatrixXd::Zero(n, n);
    p.A << Aa, Aad, Eigen::MatrixXd::Zero(d, a), Ad;
    p.B1 = Eigen::MatrixXd::Zero(n, B1a.cols());
    p.B1.topRows(a) = B1a;
    p.B2 = Eigen::MatrixXd::Zero(n, B2a.cols());
    p.B2.topRows(a) = B2a;
    p.Q = Eigen::MatrixXd::Zero(n, n);
    p.Q.topLeftCorner(a, a) = Qa;
    p.R = R;
    p.gamma = gamma;
    return p;
  }
};

/// ROV-like: plant block (w, q, z, theta) driven by the fin angle u (5th state, first-order
/// actuator), B1 = e5, B2 = [I2; 0] (disturbances on w and q), reference block -1e-4 I4 with a
/// coupling block, Qa = 10 c c^T (depth error) plus a small weight on the other states.
/// gamma* is 14..21 for seeds 1..11 (the same for block (1,1) alone and for the full P >= 0).
inline TrackingProblem RovLikeProblem(std::uint64_t seed = 1, double gamma = 40) {
  std::mt19937_64 rng(seed);
  TrackingProblem t;
  t.Aa.resize(5, 5);
  t.Aa << -0.7, 0.3, 0.0, 0.05, -0.3,  //
      0.1, -0.9, 0.0, -0.2, -1.2,      //
      1.0, 0.0, 0.0, -0.5, 0.0,        //
      0.0, 1.0, 0.0, 0.0, 0.0,         //
      0.0, 0.0, 0.0, 0.0, -10.0;
  t.Aa.topRows(4) += Uniform(4, 5, rng, 0.05);
  t.Aa(2, 2) = 0;  // depth is a pure integrator
  t.Aad = Eigen::MatrixXd::Zero(5, 4);
  t.Aad.topRows(4) = Uniform(4, 4, rng, 0.2);
  t.Ad = -1e-4 * Eigen::MatrixXd::Identity(4, 4);
  t.B1a = Eigen::MatrixXd::Zero(5, 1);
  t.B1a(4, 0) = 1.0;
  t.B2a = Eigen::MatrixXd::Zero(5, 2);
  t.B2a(0, 0) = t.B2a(1, 1) = 1.0;
  Eigen::VectorXd c = Eigen::VectorXd::Zero(5);
  c(2) = 1.0;
  t.Qa = 10.0 * c * c.transpose();
  t.Qa.diagonal() += Eigen::VectorXd::Constant(5, 0.1);
  t.R = Eigen::MatrixXd::Constant(1, 1, 1.0);
  t.gamma = gamma;
  return t;
}

/// One step of the random walk of the state-dependent block (first 4 rows of Aa).
inline void RandomWalkStep(TrackingProblem* t, std::mt19937_64& rng, double step = 1e-3) {
  t->Aa.topRows(4) += Uniform(4, 5, rng, step);
  t->Aa(2, 2) = 0;
}

}  // namespace etsdre::testing
