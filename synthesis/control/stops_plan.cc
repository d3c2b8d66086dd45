#include "etsdre/synthesis/control/stops_plan.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "etsdre/synthesis/control/hold_analysis.h"

namespace etsdre {
namespace {

void Clamp(const Eigen::VectorXd& lo, const Eigen::VectorXd& hi, Eigen::VectorXd& y) {
  y = y.cwiseMax(lo).cwiseMin(hi);
}

double Quadratic(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const Eigen::VectorXd& y) {
  return 0.5 * y.dot(A * y) + b.dot(y);
}

}  // namespace

BoxQpResult SolveBoxQp(const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
                       const Eigen::VectorXd& lo, const Eigen::VectorXd& hi, Eigen::VectorXd& y,
                       int max_iterations, double tolerance) {
  const int n = static_cast<int>(b.size());
  if (A.rows() != n || A.cols() != n || lo.size() != n || hi.size() != n || y.size() != n)
    throw std::invalid_argument("SolveBoxQp: inconsistent sizes");
  BoxQpResult r;
  // The working set: -1 fixed at lo, +1 fixed at hi, 0 free. It starts with the bounds the
  // clamped start touches.
  std::vector<int> w(n, 0);
  for (int i = 0; i < n; ++i) {
    if (y(i) <= lo(i)) w[i] = -1, y(i) = lo(i);
    if (y(i) >= hi(i)) w[i] = 1, y(i) = hi(i);
  }
  const double scale = std::max(1.0, b.cwiseAbs().maxCoeff());
  Eigen::VectorXd g(n), p(n);
  std::vector<int> free;
  free.reserve(n);
  const auto residual = [&]() {
    g.noalias() = A * y;
    g += b;
    p = y - g;
    Clamp(lo, hi, p);
    return (y - p).cwiseAbs().maxCoeff();
  };
  for (r.iterations = 0; r.iterations < max_iterations; ++r.iterations) {
    g.noalias() = A * y;
    g += b;
    // The minimizer over the free coordinates with the working set fixed: the step p.
    free.clear();
    for (int i = 0; i < n; ++i)
      if (w[i] == 0) free.push_back(i);
    p.setZero();
    const int nf = static_cast<int>(free.size());
    if (nf > 0) {
      Eigen::MatrixXd Aff(nf, nf);
      Eigen::VectorXd gf(nf);
      for (int a = 0; a < nf; ++a) {
        gf(a) = g(free[a]);
        for (int c = 0; c < nf; ++c) Aff(a, c) = A(free[a], free[c]);
      }
      const Eigen::VectorXd pf = Aff.llt().solve(-gf);
      if (!pf.allFinite()) break;
      for (int a = 0; a < nf; ++a) p(free[a]) = pf(a);
    }
    // The longest step along p inside the box; a blocking bound joins the working set.
    double t = 1.0;
    int block = -1;
    for (int i : free) {
      if (p(i) < 0 && lo(i) - y(i) > t * p(i)) t = (lo(i) - y(i)) / p(i), block = i;
      if (p(i) > 0 && hi(i) - y(i) < t * p(i)) t = (hi(i) - y(i)) / p(i), block = i;
    }
    y += t * p;
    if (block >= 0) {
      w[block] = p(block) < 0 ? -1 : 1;
      y(block) = p(block) < 0 ? lo(block) : hi(block);
      Clamp(lo, hi, y);
      continue;
    }
    Clamp(lo, hi, y);
    // At the minimizer over the working set: the multipliers are the gradients of the fixed
    // coordinates; a bound whose gradient points into the box is released (the one pointing most).
    g.noalias() = A * y;
    g += b;
    int release = -1;
    double worst = 0;
    for (int i = 0; i < n; ++i) {
      const double pull = w[i] == -1 ? -g(i) : w[i] == 1 ? g(i) : 0.0;
      if (pull > worst) worst = pull, release = i;
    }
    if (release < 0) break;  // KKT: optimal
    w[release] = 0;
  }
  r.kkt_residual = residual();
  r.converged = r.kkt_residual <= tolerance * scale;
  return r;
}

StopsPlanner::StopsPlanner(const TrackingForm& form, const Eigen::MatrixXd& Qa,
                           const Eigen::MatrixXd& R, double T, int horizon)
    : form_(form), Qa_(Qa), R_(R), T_(T), H_(horizon), bounds_(form.model().input_bounds()) {
  const int m = form.m();
  if (!form.augmented())
    throw std::invalid_argument(
        "packet_plan: stops needs input augmentation (saturation: augment)");
  if (form.integral_states())
    throw std::invalid_argument("packet_plan: stops needs a form without integral states");
  if (Qa.rows() != form.na() || Qa.cols() != form.na() || R.rows() != m || R.cols() != m)
    throw std::invalid_argument("packet_plan: Qa or R of the wrong size");
  if (!(T > 0) || !std::isfinite(T) || horizon < 1)
    throw std::invalid_argument("packet_plan: expected T > 0 and a horizon >= 1");
  rates_.setZero(m, H_);
  positions_.setZero(m, H_);
}

double StopsPlanner::Objective(const Eigen::VectorXd& y) const { return Quadratic(A_, b_, y); }

bool StopsPlanner::Plan(const Eigen::VectorXd& e, const Eigen::VectorXd& z,
                        const Eigen::VectorXd& u, const Eigen::MatrixXd& P11,
                        const Eigen::MatrixXd& P12) {
  const int na = form_.na(), nd = form_.nd(), ns = na + nd, m = form_.m(), H = H_;
  // The frozen form without the discount shift: s' = (A + alpha I) s + B1 v.
  Eigen::MatrixXd A = form_.FullA();
  A.diagonal().array() += form_.alpha();
  Eigen::MatrixXd Phi, G;
  if (!A.allFinite()) return false;
  HeldExponentials(A, form_.FullB1(), T_, &Phi, &G);
  if (!Phi.allFinite() || !G.allFinite()) return false;
  Eigen::VectorXd s(ns);
  s << e, z;
  // Sv: the response of s_i to the rates (ns x m H); sf: the free response Phi^i s_0.
  Eigen::MatrixXd Sv = Eigen::MatrixXd::Zero(ns, m * H), next(ns, m * H);
  Eigen::VectorXd sf = s, sn(ns);
  Eigen::MatrixXd Hv = Eigen::MatrixXd::Zero(m * H, m * H);
  Eigen::VectorXd fv = Eigen::VectorXd::Zero(m * H);
  const Eigen::MatrixXd TQ = T_ * Qa_;
  Eigen::MatrixXd WS(ns, m * H);
  for (int i = 1; i <= H; ++i) {
    // Only the first c = i m columns of Sv are nonzero (s_i depends on v_0 .. v_{i-1}).
    const int c = i * m;
    next.leftCols(c - m).noalias() = Phi * Sv.leftCols(c - m);
    Sv.leftCols(c - m) = next.leftCols(c - m);
    Sv.middleCols(c - m, m) = G;
    sn.noalias() = Phi * sf;
    sf = sn;
    // s_i^T W_i s_i: T Qa on e for i < H; [[P11, P12], [P12^T, 0]] at i = H.
    const auto Se = Sv.topRows(na).leftCols(c);
    if (i < H) {
      WS.topRows(na).leftCols(c).noalias() = TQ * Se;
      Hv.topLeftCorner(c, c).noalias() += Se.transpose() * WS.topRows(na).leftCols(c);
      fv.head(c).noalias() += Se.transpose() * (TQ * sf.head(na));
    } else {
      const auto Sz = Sv.bottomRows(nd).leftCols(c);
      WS.leftCols(c).setZero();
      WS.topRows(na).leftCols(c).noalias() = P11 * Se;
      WS.topRows(na).leftCols(c).noalias() += P12 * Sz;
      WS.bottomRows(nd).leftCols(c).noalias() = P12.transpose() * Se;
      Eigen::VectorXd wf(ns);
      wf.head(na).noalias() = P11 * sf.head(na);
      wf.head(na).noalias() += P12 * sf.tail(nd);
      wf.tail(nd).noalias() = P12.transpose() * sf.head(na);
      Hv.noalias() += Sv.transpose() * WS;
      fv.noalias() += Sv.transpose() * wf;
    }
  }
  for (int i = 0; i < H; ++i) Hv.block(i * m, i * m, m, m) += T_ * R_;
  Hv = (0.5 * (Hv + Hv.transpose())).eval();
  // v = Dm y + v0 with y = (u_1 .. u_H): v_0 = (u_1 - u_0) / T, v_i = (u_{i+1} - u_i) / T, so
  // Dm = (I - S) / T with S the shift by one block; Dm^T X = (X - S^T X) / T row blocks.
  const auto DmT = [&](const Eigen::MatrixXd& X) {
    Eigen::MatrixXd Y = X / T_;
    if (H > 1) Y.topRows(m * (H - 1)) -= X.bottomRows(m * (H - 1)) / T_;
    return Y;
  };
  Eigen::VectorXd v0 = Eigen::VectorXd::Zero(m * H);
  v0.head(m) = -u / T_;
  const Eigen::MatrixXd HvDm = DmT(Hv).transpose();  // Hv symmetric: Hv Dm = (Dm^T Hv)^T
  A_ = DmT(HvDm);
  A_ = (0.5 * (A_ + A_.transpose())).eval();
  b_ = DmT(Hv * v0 + fv);
  if (!A_.allFinite() || !b_.allFinite()) return false;
  Eigen::VectorXd lo(m * H), hi(m * H);
  for (int i = 0; i < H; ++i)
    for (int j = 0; j < m; ++j) {
      lo(i * m + j) = bounds_[j].lower;
      hi(i * m + j) = bounds_[j].upper;
    }
  Eigen::VectorXd y = A_.llt().solve(-b_);
  if (!y.allFinite()) return false;
  bool active = false;
  for (int k = 0; k < m * H; ++k) {
    const double tol = 1e-9 * std::max(1.0, std::abs(hi(k) - lo(k)));
    active = active || y(k) < lo(k) - tol || y(k) > hi(k) + tol;
  }
  last_ = BoxQpResult();
  last_.converged = true;
  if (active) last_ = SolveBoxQp(A_, b_, lo, hi, y);
  positions_ = Eigen::Map<const Eigen::MatrixXd>(y.data(), m, H);
  rates_.col(0) = (positions_.col(0) - u) / T_;
  for (int i = 1; i < H; ++i) rates_.col(i) = (positions_.col(i) - positions_.col(i - 1)) / T_;
  return active;
}

}  // namespace etsdre
