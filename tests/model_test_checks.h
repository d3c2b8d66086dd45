// Shared checks for the model tests: seeded state samples per built-in plant, the SDC
// identity F(x) x + b1 u + b2 (w0 + w) = f(x) + b1 u + b2 w, and finite-difference Jacobians.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "etsdre/models/model.h"

namespace etsdre::testing {

/// Half-widths of the sampling box of each built-in model (plugins: 1 per state).
inline Eigen::VectorXd SampleHalfWidths(const Model& model) {
  const std::string n = model.name();
  Eigen::VectorXd h = Eigen::VectorXd::Ones(model.num_states());
  if (n == "rov") h << 2.0, 1.0, 10.0, 1.5;  // w, q, z, theta (|theta| up to 1.5 rad)
  if (n == "pendulum") h << 3.14, 5.0;
  if (n == "vanderpol" || n == "vanderpol_reversed") h << 3.0, 3.0;
  if (n == "cubic_1d") h << 2.0;
  return h;
}

/// `count` seeded uniform states in the model's box, plus special states: the origin and, for
/// angles (the last state of the ROV, the first of the pendulum), 0, +-1e-9, and values at the
/// switch of the series in Sinc (|theta| = 0.1).
inline std::vector<Eigen::VectorXd> SampleStates(const Model& model, int count,
                                                 std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Eigen::VectorXd h = SampleHalfWidths(model);
  const int n = model.num_states();
  std::vector<Eigen::VectorXd> xs;
  xs.push_back(Eigen::VectorXd::Zero(n));
  for (int i = 0; i < count; ++i) {
    Eigen::VectorXd x(n);
    for (int j = 0; j < n; ++j) x[j] = h[j] * u(rng);
    xs.push_back(x);
  }
  int angle = -1;
  if (model.name() == "rov") angle = 3;
  if (model.name() == "pendulum") angle = 0;
  if (angle >= 0) {
    for (double th : {0.0, 1e-9, -1e-9, 1e-300, 0.0999999999, 0.1, 0.1000000001, -0.1, 0.2}) {
      for (int i = 0; i < 3; ++i) {
        Eigen::VectorXd x(n);
        for (int j = 0; j < n; ++j) x[j] = h[j] * u(rng);
        x[angle] = th;
        xs.push_back(x);
      }
    }
  }
  return xs;
}

/// max_i |lhs_i - rhs_i| / scale_i for lhs = F_k(x) x + b1 u + b2 (w0 + w), rhs = f(x) + b1 u +
/// b2 w, where scale_i is the sum of the magnitudes of all terms of row i (so that 1e-13 means
/// "as exact as the rounding of the terms allows"). Returns 0 when every term is 0.
inline double SdcIdentityError(const Model& model, int k, const Eigen::VectorXd& x,
                               const Eigen::VectorXd& u, const Eigen::VectorXd& w) {
  const int n = model.num_states(), m = model.num_inputs(), q = model.num_disturbances();
  Eigen::MatrixXd F(n, n), b1(n, m), b2(n, q);
  Eigen::VectorXd f(n), w0(q);
  model.Sdc(k, x, F);
  model.Drift(x, f);
  model.InputMatrix(x, b1);
  model.DisturbanceMatrix(x, b2);
  model.ConstantDisturbance(w0);
  const Eigen::VectorXd lhs = F * x + b1 * u + b2 * (w0 + w);
  const Eigen::VectorXd rhs = f + b1 * u + b2 * w;
  const Eigen::VectorXd scale = F.cwiseAbs() * x.cwiseAbs() + (b1 * u).cwiseAbs() +
                                b2.cwiseAbs() * (w0.cwiseAbs() + w.cwiseAbs()) + f.cwiseAbs();
  double worst = 0;
  for (int i = 0; i < n; ++i) {
    const double err = std::abs(lhs[i] - rhs[i]);
    if (err > 0) worst = std::max(worst, err / scale[i]);
  }
  return worst;
}

/// Central differences of Drift with step h_j = step * max(1, |x_j|).
inline Eigen::MatrixXd FiniteDifferenceJacobian(const Model& model, const Eigen::VectorXd& x,
                                                double step = 1e-6) {
  const int n = model.num_states();
  Eigen::MatrixXd J(n, n);
  Eigen::VectorXd fp(n), fm(n);
  for (int j = 0; j < n; ++j) {
    const double h = step * std::max(1.0, std::abs(x[j]));
    Eigen::VectorXd xp = x, xm = x;
    xp[j] += h;
    xm[j] -= h;
    model.Drift(xp, fp);
    model.Drift(xm, fm);
    J.col(j) = (fp - fm) / (xp[j] - xm[j]);
  }
  return J;
}

}  // namespace etsdre::testing
