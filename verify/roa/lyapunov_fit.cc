#include "etsdre/verify/roa/lyapunov_fit.h"

#include <ceres/ceres.h>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include <Eigen/Cholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <vector>

#include "etsdre/synthesis/common/parallel.h"
#include "etsdre/synthesis/simulation/integrator.h"

namespace etsdre {
namespace {

// The fit's stopping tolerances, for Ceres's solver and for NormalEquationsLm alike.
constexpr double kFunctionTolerance = 1e-10, kGradientTolerance = 1e-12,
                 kParameterTolerance = 1e-12;

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The variables of m: x, or z = [x; sin x_j; 2 sin^2(x_j / 2)] (LiftedPolynomialLyapunov), and
// their time derivatives along g (cos x_j g_j and sin x_j g_j for the lifted ones).
void LiftedVariables(const std::vector<int>& trig, const VecRef& x, const VecRef& g,
                     Eigen::VectorXd* z, Eigen::VectorXd* dz) {
  const int n = static_cast<int>(x.size()), t = static_cast<int>(trig.size());
  z->resize(n + 2 * t);
  dz->resize(n + 2 * t);
  z->head(n) = x;
  dz->head(n) = g;
  for (int a = 0; a < t; ++a) {
    const int j = trig[a];
    const double h = std::sin(0.5 * x[j]);
    (*z)[n + 2 * a] = std::sin(x[j]);
    (*z)[n + 2 * a + 1] = 2 * h * h;
    (*dz)[n + 2 * a] = std::cos(x[j]) * g[j];
    (*dz)[n + 2 * a + 1] = std::sin(x[j]) * g[j];
  }
}

// m(x) and its time derivative along g: dm = (dm/dz) dz/dt.
void Monomials(const std::vector<std::vector<int>>& mon, const std::vector<int>& trig,
               const VecRef& x, const VecRef& g, Eigen::VectorXd* m, Eigen::VectorXd* dm) {
  const int k = static_cast<int>(mon.size());
  m->resize(k);
  dm->resize(k);
  Eigen::VectorXd z, dz;
  if (trig.empty()) {
    z = x;
    dz = g;
  } else {
    LiftedVariables(trig, x, g, &z, &dz);
  }
  for (int a = 0; a < k; ++a) {
    (*m)[a] = EvaluateMonomial(z, mon[a]);
    double d = 0;
    for (int i = 0; i < z.size(); ++i)
      if (mon[a][i] > 0) d += EvaluateMonomial(z, mon[a], i) * dz[i];
    (*dm)[a] = d;
  }
}

// Shared by both residual kinds: a = L m, b = L dm from the k row blocks.
void RowProducts(double const* const* rows, const Eigen::VectorXd& m, const Eigen::VectorXd& dm,
                 Eigen::VectorXd* a, Eigen::VectorXd* b) {
  const int k = static_cast<int>(m.size());
  for (int j = 0; j < k; ++j) {
    const Eigen::Map<const Eigen::VectorXd> row(rows[j], k);
    (*a)[j] = row.dot(m);
    (*b)[j] = row.dot(dm);
  }
}

/// Smoothed hinge of s = (Vdot + eps V) / |x|^2 + margin, V = |L m|^2 + delta |x|^2.
class DecreaseResidual final : public ceres::CostFunction {
 public:
  DecreaseResidual(Eigen::VectorXd m, Eigen::VectorXd dm, double r2, double xg,
                   const LyapunovFitOptions& o)
      : m_(std::move(m)), dm_(std::move(dm)), r2_(r2), xg_(xg), o_(o) {
    set_num_residuals(1);
    for (int j = 0; j < m_.size(); ++j) mutable_parameter_block_sizes()->push_back(m_.size());
  }
  bool Evaluate(double const* const* rows, double* r, double** J) const override {
    const int k = static_cast<int>(m_.size());
    Eigen::VectorXd a(k), b(k);
    RowProducts(rows, m_, dm_, &a, &b);
    const double eps = o_.decrease_rate, tau = o_.hinge_smoothing;
    const double V = a.squaredNorm() + o_.delta * r2_;
    const double Vdot = 2 * a.dot(b) + 2 * o_.delta * xg_;
    const double s = (Vdot + eps * V) / r2_ + o_.margin;
    const double root = std::sqrt(s * s + tau * tau);
    r[0] = 0.5 * (s + root);
    if (J) {
      const double dr_ds = 0.5 * (1 + s / root);
      for (int j = 0; j < k; ++j) {
        if (!J[j]) continue;
        Eigen::Map<Eigen::VectorXd> Jj(J[j], k);
        Jj = dr_ds / r2_ * (2 * (b[j] * m_ + a[j] * dm_) + 2 * eps * a[j] * m_);
      }
    }
    return true;
  }

 private:
  Eigen::VectorXd m_, dm_;
  double r2_, xg_;
  const LyapunovFitOptions& o_;
};

/// w (V(x) - T): T = J with w = cost_weight / J (cost_to_go), or T = W with w = cost_weight
/// (zubov).
class CostToGoResidual final : public ceres::CostFunction {
 public:
  CostToGoResidual(Eigen::VectorXd m, double r2, double target, double weight,
                   const LyapunovFitOptions& o)
      : m_(std::move(m)), r2_(r2), target_(target), w_(weight), o_(o) {
    set_num_residuals(1);
    for (int j = 0; j < m_.size(); ++j) mutable_parameter_block_sizes()->push_back(m_.size());
  }
  bool Evaluate(double const* const* rows, double* r, double** J) const override {
    const int k = static_cast<int>(m_.size());
    Eigen::VectorXd a(k), b(k);
    RowProducts(rows, m_, m_, &a, &b);
    const double V = a.squaredNorm() + o_.delta * r2_;
    r[0] = w_ * (V - target_);
    if (J)
      for (int j = 0; j < k; ++j)
        if (J[j]) Eigen::Map<Eigen::VectorXd>(J[j], k) = w_ * 2 * a[j] * m_;
    return true;
  }

 private:
  Eigen::VectorXd m_;
  double r2_, target_, w_;
  const LyapunovFitOptions& o_;
};

/// w * smoothed hinge of sigma (1 - V(x) / level). sigma = +1, a floor: V >= level at a state
/// whose trajectory does not converge (level 1 for the Zubov target, outside_level for the
/// cost-to-go target, w = outside_weight). sigma = -1, a ceiling: V <= level at a state whose
/// trajectory converges (inside_level, w = inside_weight).
class LevelHingeResidual final : public ceres::CostFunction {
 public:
  LevelHingeResidual(Eigen::VectorXd m, double r2, double level, double weight, double sigma,
                     const LyapunovFitOptions& o)
      : m_(std::move(m)), r2_(r2), level_(level), w_(weight), sigma_(sigma), o_(o) {
    set_num_residuals(1);
    for (int j = 0; j < m_.size(); ++j) mutable_parameter_block_sizes()->push_back(m_.size());
  }
  bool Evaluate(double const* const* rows, double* r, double** J) const override {
    const int k = static_cast<int>(m_.size());
    Eigen::VectorXd a(k), b(k);
    RowProducts(rows, m_, m_, &a, &b);
    const double s = sigma_ * (1 - (a.squaredNorm() + o_.delta * r2_) / level_),
                 tau = o_.hinge_smoothing;
    const double root = std::sqrt(s * s + tau * tau);
    r[0] = w_ * 0.5 * (s + root);
    if (J) {
      const double dr_ds = w_ * 0.5 * (1 + s / root);
      for (int j = 0; j < k; ++j)
        if (J[j]) Eigen::Map<Eigen::VectorXd>(J[j], k) = -sigma_ * dr_ds * 2 * a[j] * m_ / level_;
    }
    return true;
  }

 private:
  Eigen::VectorXd m_;
  double r2_, level_, w_, sigma_;
  const LyapunovFitOptions& o_;
};

// H += the lower triangle (8 x 4 tiles on and below the diagonal; entries just above it too) of
// G G^T, G = columns [begin, end) of the p x m column-major matrix at `g` (leading dimension p,
// p a multiple of 8), H p x p column-major. Every entry is one fused multiply-add chain over the
// columns in order, h = fma(G(a, i), G(b, i), h), so the AVX2 kernel and the portable one give
// the same bits.
void GramPortable(const double* g, int p, int begin, int end, double* H) {
  for (int a0 = 0; a0 < p; a0 += 8)
    for (int b0 = 0; b0 < a0 + 8; b0 += 4)
      for (int b = b0; b < b0 + 4; ++b)
        for (int a = a0; a < a0 + 8; ++a) {
          double h = H[static_cast<long>(b) * p + a];
          for (int i = begin; i < end; ++i)
            h = std::fma(g[static_cast<long>(i) * p + a], g[static_cast<long>(i) * p + b], h);
          H[static_cast<long>(b) * p + a] = h;
        }
}

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define ETSDRE_GRAM_AVX2 1
__attribute__((target("avx2,fma"))) void GramAvx2(const double* g, int p, int begin, int end,
                                                  double* H) {
  // Blocks of columns packed by 8-row panels (panel t: rows 8t .. 8t + 7 of each column in turn),
  // so that an 8 x 4 tile streams its x panel (reused from L1 over the tiles of a row of tiles)
  // and its y panel contiguously.
  constexpr int kBlock = 256;
  std::vector<double> pack(static_cast<size_t>(p) * kBlock);
  for (int i0 = begin; i0 < end; i0 += kBlock) {
    const int nb = std::min(end, i0 + kBlock) - i0;
    for (int i = 0; i < nb; ++i) {
      const double* col = g + static_cast<long>(i0 + i) * p;
      for (int t = 0; t < p / 8; ++t) {
        double* dst = pack.data() + (static_cast<long>(t) * nb + i) * 8;
        _mm256_storeu_pd(dst, _mm256_loadu_pd(col + 8 * t));
        _mm256_storeu_pd(dst + 4, _mm256_loadu_pd(col + 8 * t + 4));
      }
    }
    for (int a0 = 0; a0 < p; a0 += 8) {
      const double* X = pack.data() + static_cast<long>(a0 / 8) * nb * 8;
      for (int b0 = 0; b0 < a0 + 8; b0 += 4) {
        const double* Y = pack.data() + static_cast<long>(b0 / 8) * nb * 8 + b0 % 8;
        double* h = H + static_cast<long>(b0) * p + a0;
        __m256d c[4][2];
        for (int q = 0; q < 4; ++q) {
          c[q][0] = _mm256_loadu_pd(h + q * p);
          c[q][1] = _mm256_loadu_pd(h + q * p + 4);
        }
        for (int i = 0; i < nb; ++i) {
          const __m256d x0 = _mm256_loadu_pd(X + 8 * i), x1 = _mm256_loadu_pd(X + 8 * i + 4);
          for (int q = 0; q < 4; ++q) {
            const __m256d y = _mm256_broadcast_sd(Y + 8 * i + q);
            c[q][0] = _mm256_fmadd_pd(x0, y, c[q][0]);
            c[q][1] = _mm256_fmadd_pd(x1, y, c[q][1]);
          }
        }
        for (int q = 0; q < 4; ++q) {
          _mm256_storeu_pd(h + q * p, c[q][0]);
          _mm256_storeu_pd(h + q * p + 4, c[q][1]);
        }
      }
    }
  }
}
#endif

// Levenberg-Marquardt in the form of Ceres's trust-region minimizer (TrustRegionMinimizer with
// LevenbergMarquardtStrategy and Ceres's default options: Jacobi scaling from the first
// Jacobian, radius 1e4, LM diagonal clamped to [1e-6, 1e32], step accepted at a relative
// decrease above 1e-3, the same function, gradient and parameter tolerances), run on the same
// cost functions without a ceres::Problem: the rows of J, J^T J and J^T r are computed in fixed
// chunks of rows on `threads` threads and summed in chunk order, so the result does not depend on
// the thread count; a rejected step reuses J^T J (only the k^2 x k^2 Cholesky is redone).
struct NormalLmResult {
  int iterations = 0;
  double initial_cost = 0, final_cost = 0;
  bool usable = false;
  std::string termination, message;
};

class NormalEquationsLm {
 public:
  NormalEquationsLm(const std::vector<std::unique_ptr<ceres::CostFunction>>& f, int k, int threads)
      : f_(f),
        k_(k),
        p_(k * k),
        m_(static_cast<int>(f.size())),
        threads_(threads),
        pad_((p_ + 7) / 8 * 8),
        chunks_((m_ + kChunk - 1) / kChunk),
        r_(m_),
        Jt_(Eigen::MatrixXd::Zero(pad_, m_)),
        H_(chunks_),
        g_(chunks_) {}

  NormalLmResult Solve(Eigen::VectorXd* x, const LyapunovFitOptions& o) {
    NormalLmResult res;
    const double kMinDiagonal = 1e-6, kMaxDiagonal = 1e32, kMaxRadius = 1e16, kMinRadius = 1e-32,
                 kMinRelativeDecrease = 1e-3;
    double radius = 1e4, decrease_factor = 2;
    const double ftol = kFunctionTolerance, gtol = kGradientTolerance, ptol = kParameterTolerance;
    double cost = 0;
    if (!Evaluate(*x, true, &cost)) {
      res.termination = "FAILURE";
      res.message = "residuals or Jacobian not finite at the initial point";
      return res;
    }
    res.initial_cost = res.final_cost = cost;
    res.usable = true;
    // Jacobi scaling s_j = 1 / (1 + |J e_j|), fixed at the first Jacobian.
    const Eigen::VectorXd scale = (1.0 + H.diagonal().array().sqrt()).inverse().matrix();
    Eigen::MatrixXd Hs;
    Eigen::VectorXd gs, diagonal;
    auto scaled = [&] {
      Hs = scale.asDiagonal() * H.selfadjointView<Eigen::Lower>().toDenseMatrix() *
           scale.asDiagonal();
      gs = scale.cwiseProduct(g);
      diagonal = Hs.diagonal().cwiseMax(kMinDiagonal).cwiseMin(kMaxDiagonal);
    };
    scaled();
    if (g.cwiseAbs().maxCoeff() <= gtol)
      return Done(&res, cost, "CONVERGENCE", "gradient tolerance reached");
    int invalid = 0;
    for (int it = 0; it < o.max_iterations; ++it) {
      res.iterations = it + 1;
      Eigen::MatrixXd A = Hs;
      A.diagonal() += diagonal / radius;
      Eigen::LLT<Eigen::MatrixXd> llt(A);
      Eigen::VectorXd step;
      double model_change = -1;
      if (llt.info() == Eigen::Success) {
        step = -llt.solve(gs);
        model_change = -(gs.dot(step) + 0.5 * step.dot(Hs * step));
      }
      if (!(model_change > 0) || !step.allFinite()) {
        if (++invalid > 5) return Done(&res, cost, "FAILURE", "too many invalid steps");
        radius /= decrease_factor;
        decrease_factor *= 2;
        continue;
      }
      invalid = 0;
      const Eigen::VectorXd delta = scale.cwiseProduct(step);
      const Eigen::VectorXd candidate = *x + delta;
      if (delta.norm() <= ptol * (x->norm() + ptol))
        return Done(&res, cost, "CONVERGENCE", "parameter tolerance reached");
      double new_cost = std::numeric_limits<double>::infinity();
      if (!Evaluate(candidate, false, &new_cost))
        new_cost = std::numeric_limits<double>::infinity();
      const double change = cost - new_cost;
      if (std::abs(change) <= ftol * cost)
        return Done(&res, cost, "CONVERGENCE", "function tolerance reached");
      const double rho = change / model_change;
      if (rho > kMinRelativeDecrease) {
        *x = candidate;
        cost = new_cost;
        if (!Evaluate(*x, true, &cost))
          return Done(&res, cost, "FAILURE", "Jacobian not finite at an accepted point");
        scaled();
        radius = std::min(kMaxRadius, radius / std::max(1.0 / 3.0, 1 - std::pow(2 * rho - 1, 3)));
        decrease_factor = 2;
        if (g.cwiseAbs().maxCoeff() <= gtol)
          return Done(&res, cost, "CONVERGENCE", "gradient tolerance reached");
      } else {
        radius /= decrease_factor;
        decrease_factor *= 2;
        if (radius < kMinRadius)
          return Done(&res, cost, "CONVERGENCE", "trust region radius tolerance reached");
      }
    }
    return Done(&res, cost, "NO_CONVERGENCE", "maximum number of iterations");
  }

  Eigen::MatrixXd H;  ///< lower triangle of J^T J at the current point
  Eigen::VectorXd g;  ///< J^T r

 private:
  static constexpr int kChunk = 2048;

  static NormalLmResult& Done(NormalLmResult* r, double cost, const char* termination,
                              const char* message) {
    r->final_cost = cost;
    r->termination = termination;
    r->usable = r->termination != "FAILURE";  // as Ceres's IsSolutionUsable
    r->message = message;
    return *r;
  }

  // r (and with `jacobian` also J, H = J^T J, g = J^T r) at x; false if anything is not finite.
  bool Evaluate(const Eigen::VectorXd& x, bool jacobian, double* cost) {
    std::vector<char> ok(chunks_, 1);
    ParallelFor(chunks_, threads_, [&](int c) {
      const int begin = c * kChunk, end = std::min(m_, begin + kChunk);
      std::vector<const double*> rows(k_);
      std::vector<double*> blocks(k_);
      for (int j = 0; j < k_; ++j) rows[j] = x.data() + j * k_;
      for (int i = begin; i < end; ++i) {
        for (int j = 0; j < k_; ++j) blocks[j] = Jt_.col(i).data() + j * k_;
        if (!f_[i]->Evaluate(rows.data(), &r_[i], jacobian ? blocks.data() : nullptr) ||
            !std::isfinite(r_[i]))
          ok[c] = 0;
      }
      if (!jacobian || !ok[c]) return;
      Eigen::MatrixXd Hc = Eigen::MatrixXd::Zero(pad_, pad_);
      GramLowerFma(Jt_.data(), pad_, begin, end, Hc.data());
      H_[c] = Hc.topLeftCorner(p_, p_);
      g_[c].noalias() = Jt_.block(0, begin, p_, end - begin) * r_.segment(begin, end - begin);
      if (!H_[c].allFinite()) ok[c] = 0;
    });
    for (char c : ok)
      if (!c) return false;
    *cost = 0.5 * r_.squaredNorm();
    if (!jacobian) return true;
    H = H_[0];
    g = g_[0];
    for (int c = 1; c < chunks_; ++c) {
      H += H_[c];
      g += g_[c];
    }
    return true;
  }

  const std::vector<std::unique_ptr<ceres::CostFunction>>& f_;
  const int k_, p_, m_, threads_, pad_, chunks_;
  Eigen::VectorXd r_;
  /// Column i: the gradient of residual i (rows of L in order), rows p_ .. pad_ zero.
  Eigen::MatrixXd Jt_;
  std::vector<Eigen::MatrixXd> H_;
  std::vector<Eigen::VectorXd> g_;
};

}  // namespace

void GramLowerFma(const double* g, int p, int begin, int end, double* H, bool portable) {
#ifdef ETSDRE_GRAM_AVX2
  static const bool avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  if (avx2 && !portable) return GramAvx2(g, p, begin, end, H);
#endif
  GramPortable(g, p, begin, end, H);
}

bool LyapunovFitOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& w) {
    if (error) *error = w;
    return false;
  };
  if (degree < 1 || degree > 6) return fail("degree: expected 1 to 6");
  if (target != "cost_to_go" && target != "zubov")
    return fail("target: expected cost_to_go or zubov");
  if (!(zubov_scale > 0)) return fail("zubov_scale: expected > 0");
  if (!(outside_weight >= 0)) return fail("outside_weight: expected >= 0");
  if (!(outside_level >= 0)) return fail("outside_level: expected >= 0");
  if (!(inside_weight >= 0)) return fail("inside_weight: expected >= 0");
  if (!(inside_level >= 0)) return fail("inside_level: expected >= 0");
  if (!(delta > 0)) return fail("delta: expected > 0");
  if (!(decrease_rate >= 0)) return fail("decrease_rate: expected >= 0");
  if (!(margin >= 0)) return fail("margin: expected >= 0");
  if (!(cost_weight > 0)) return fail("cost_weight: expected > 0");
  if (!(hinge_smoothing > 0)) return fail("hinge_smoothing: expected > 0");
  if (max_iterations < 1) return fail("max_iterations: expected >= 1");
  if (linear_solver != "auto" && linear_solver != "dense_qr" &&
      linear_solver != "dense_normal_cholesky" && linear_solver != "sparse_normal_cholesky" &&
      linear_solver != "parallel_normal_cholesky")
    return fail(
        "linear_solver: expected auto, dense_qr, dense_normal_cholesky, sparse_normal_cholesky or "
        "parallel_normal_cholesky");
  if (threads < 1) return fail("threads: expected >= 1");
  for (size_t a = 0; a < trig_coordinates.size(); ++a)
    for (size_t b = 0; b < a; ++b)
      if (trig_coordinates[a] == trig_coordinates[b])
        return fail("trig_coordinates: expected distinct coordinates");
  return true;
}

FitData SimulateFitData(const VectorField& field, const std::vector<Eigen::VectorXd>& initial,
                        const FitDataOptions& o) {
  const int n = field.dim();
  // Augmented state [x; integral of |x|^2].
  auto rhs = [&](double, const Eigen::VectorXd& y, Eigen::VectorXd& dy) {
    Eigen::VectorXd g(n);
    if (!field.Eval(y.head(n), g)) g.setConstant(std::numeric_limits<double>::quiet_NaN());
    dy.head(n) = g;
    dy[n] = y.head(n).squaredNorm();
  };
  const double dt = o.horizon / o.points_per_trajectory;
  // One FitData per trajectory (on o.threads threads), appended in order.
  std::vector<FitData> one(initial.size());
  ParallelFor(static_cast<int>(initial.size()), o.threads, [&](int t) {
    FitData& data = one[t];
    ++data.trajectories;
    DormandPrince dp(n + 1, {.rtol = 1e-9, .atol = 1e-12});
    Eigen::VectorXd y(n + 1);
    y << initial[t], 0.0;
    std::vector<Eigen::VectorXd> pts;
    std::vector<double> acc;
    bool ok = true;
    for (int k = 0; k < o.points_per_trajectory && ok; ++k) {
      if (y.head(n).norm() >= o.min_radius) {
        pts.push_back(y.head(n));
        acc.push_back(y[n]);
      }
      ok = dp.Integrate(rhs, k * dt, (k + 1) * dt, y) && y.head(n).norm() < o.divergence_radius;
    }
    if (!ok || y.head(n).norm() > o.converge_radius) {
      if (o.keep_outside)
        for (const Eigen::VectorXd& x : pts) {
          bool in = true;
          for (size_t i = 0; i < o.box_lower.size(); ++i)
            in = in && x[i] >= o.box_lower[i] && x[i] <= o.box_upper[i];
          if (in) data.outside_states.push_back(x);
        }
      return;
    }
    ++data.converged;
    // Cost-to-go from each kept point: total - accumulated so far (the tail beyond the horizon is
    // below converge_radius^2 / (2 * decay): neglected).
    for (size_t i = 0; i < pts.size(); ++i) {
      data.decrease_states.push_back(pts[i]);
      const double J = y[n] - acc[i];
      if (J > 0) {
        data.cost_states.push_back(pts[i]);
        data.costs.push_back(J);
      }
    }
  });
  FitData data;
  for (const FitData& d : one) AppendFitData(&data, d);
  return data;
}

LyapunovFitResult FitLyapunov(const VectorField& field, const FitData& data,
                              const Eigen::MatrixXd& P0_in, const LyapunovFitOptions& o,
                              const Eigen::MatrixXd& L0) {
  const auto t0 = std::chrono::steady_clock::now();
  std::string err;
  if (!o.IsValid(&err)) throw std::invalid_argument("LyapunovFitOptions: " + err);
  const int n = field.dim();
  if (data.costs.size() != data.cost_states.size())
    throw std::invalid_argument("FitLyapunov: cost_states and costs differ in length");
  for (const auto& x : data.decrease_states)
    if (x.size() != n) throw std::invalid_argument("FitLyapunov: a state has the wrong dimension");
  const bool zubov = o.target == "zubov";
  // Near 0, W = 1 - exp(-J / s) ~ J / s ~ x^T P0 x / s.
  const Eigen::MatrixXd P0 =
      (P0_in.size() ? P0_in : Eigen::MatrixXd::Identity(n, n)) / (zubov ? o.zubov_scale : 1.0);
  LyapunovFitResult res;
  res.delta = o.delta;
  for (int j : o.trig_coordinates)
    if (j < 0 || j >= n) throw std::invalid_argument("FitLyapunov: trig coordinate out of range");
  const int nz = n + 2 * static_cast<int>(o.trig_coordinates.size());
  res.monomials = MonomialExponents(nz, 1, o.degree);
  const int k = static_cast<int>(res.monomials.size());
  // Initial L: chol(P0 - delta I)^T on the linear monomials (the first n), zero elsewhere.
  res.L = Eigen::MatrixXd::Zero(k, k);
  Eigen::LLT<Eigen::MatrixXd> llt(P0 - o.delta * Eigen::MatrixXd::Identity(n, n));
  if (llt.info() != Eigen::Success)
    throw std::invalid_argument("FitLyapunov: P0 - delta I is not positive definite");
  res.L.topLeftCorner(n, n) = llt.matrixU();
  if (L0.size()) {
    if (L0.rows() != k || L0.cols() != k)
      throw std::invalid_argument("FitLyapunov: L0 must be " + std::to_string(k) + " x " +
                                  std::to_string(k));
    res.L = L0;
  }
  // The residuals, in order: decrease, cost-to-go, outside (floor), inside (ceiling).
  std::vector<std::unique_ptr<ceres::CostFunction>> costs;
  Eigen::VectorXd g(n), m, dm;
  for (const auto& x : data.decrease_states) {
    if (!field.Eval(x, g)) continue;
    Monomials(res.monomials, o.trig_coordinates, x, g, &m, &dm);
    costs.push_back(std::make_unique<DecreaseResidual>(m, dm, x.squaredNorm(), x.dot(g), o));
  }
  for (size_t i = 0; i < data.cost_states.size(); ++i) {
    const Eigen::VectorXd& x = data.cost_states[i];
    g.setZero();
    Monomials(res.monomials, o.trig_coordinates, x, g, &m, &dm);
    const double J = data.costs[i];
    const double target = zubov ? -std::expm1(-J / o.zubov_scale) : J;
    const double weight = zubov ? o.cost_weight : o.cost_weight / J;
    costs.push_back(std::make_unique<CostToGoResidual>(m, x.squaredNorm(), target, weight, o));
  }
  const double outside_level = zubov ? 1.0 : o.outside_level;
  if (outside_level > 0 && o.outside_weight > 0)
    for (const Eigen::VectorXd& x : data.outside_states) {
      g.setZero();
      Monomials(res.monomials, o.trig_coordinates, x, g, &m, &dm);
      costs.push_back(std::make_unique<LevelHingeResidual>(m, x.squaredNorm(), outside_level,
                                                           o.outside_weight, 1.0, o));
    }
  if (o.inside_level > 0 && o.inside_weight > 0)
    for (const Eigen::VectorXd& x : data.decrease_states) {
      g.setZero();
      Monomials(res.monomials, o.trig_coordinates, x, g, &m, &dm);
      costs.push_back(std::make_unique<LevelHingeResidual>(m, x.squaredNorm(), o.inside_level,
                                                           o.inside_weight, -1.0, o));
    }
  res.residuals = static_cast<int>(costs.size());
  res.parameters = k * k;
  if (res.residuals == 0) {
    res.message = "no training data (no converged trajectory)";
    res.seconds = Seconds(t0);
    return res;
  }
  // L row by row (row-major blocks), as Ceres sees it.
  std::vector<Eigen::VectorXd> rows(k);
  for (int j = 0; j < k; ++j) rows[j] = res.L.row(j).transpose();
  if (o.linear_solver == "parallel_normal_cholesky") {
    Eigen::VectorXd x(k * k);
    for (int j = 0; j < k; ++j) x.segment(j * k, k) = rows[j];
    NormalEquationsLm lm(costs, k, o.threads);
    const NormalLmResult r = lm.Solve(&x, o);
    for (int j = 0; j < k; ++j) rows[j] = x.segment(j * k, k);
    res.linear_solver = "parallel_normal_cholesky";
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "Levenberg-Marquardt on the normal equations (%d threads): Iterations: %d, "
                  "Initial cost: %e, Final cost: %e, Termination: %s",
                  o.threads, r.iterations, r.initial_cost, r.final_cost, r.termination.c_str());
    res.ceres_report = buf;
    res.initial_cost = r.initial_cost;
    res.final_cost = r.final_cost;
    res.success = r.usable;
    res.message = r.message;
  } else {
    ceres::Problem problem;
    std::vector<double*> blocks;
    for (auto& r : rows) blocks.push_back(r.data());
    for (auto& c : costs) problem.AddResidualBlock(c.release(), nullptr, blocks);
    ceres::Solver::Options so;
    const long entries = static_cast<long>(res.residuals) * res.parameters;
    const bool sparse = o.linear_solver == "sparse_normal_cholesky" ||
                        (o.linear_solver == "auto" && entries > o.sparse_threshold &&
                         ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE));
    const bool normal = o.linear_solver == "dense_normal_cholesky";
    so.linear_solver_type = sparse   ? ceres::SPARSE_NORMAL_CHOLESKY
                            : normal ? ceres::DENSE_NORMAL_CHOLESKY
                                     : ceres::DENSE_QR;
    if (sparse) so.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
    res.linear_solver = sparse   ? "sparse_normal_cholesky (SuiteSparse)"
                        : normal ? "dense_normal_cholesky"
                                 : "dense_qr";
    so.max_num_iterations = o.max_iterations;
    so.num_threads = o.threads;
    so.function_tolerance = kFunctionTolerance;
    so.gradient_tolerance = kGradientTolerance;
    so.parameter_tolerance = kParameterTolerance;
    so.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    res.ceres_report = summary.BriefReport();
    res.initial_cost = summary.initial_cost;
    res.final_cost = summary.final_cost;
    res.success = summary.IsSolutionUsable();
    res.message = summary.message;
  }
  for (int j = 0; j < k; ++j) res.L.row(j) = rows[j].transpose();
  // Expand V = m^T (L^T L) m + delta |x|^2 into polynomial terms (in z when lifted).
  const Eigen::MatrixXd S = res.L.transpose() * res.L;
  std::vector<PolynomialTerm> terms;
  for (int a = 0; a < k; ++a)
    for (int b = 0; b < k; ++b) {
      std::vector<int> e(nz);
      for (int i = 0; i < nz; ++i) e[i] = res.monomials[a][i] + res.monomials[b][i];
      terms.push_back({S(a, b), e});
    }
  for (int i = 0; i < n; ++i) {
    std::vector<int> e(nz, 0);
    e[i] = 2;
    terms.push_back({o.delta, e});
  }
  PolynomialLyapunov poly(nz, std::move(terms), "fitted");
  if (o.trig_coordinates.empty())
    res.V = std::make_unique<PolynomialLyapunov>(std::move(poly));
  else
    res.V = std::make_unique<LiftedPolynomialLyapunov>(n, o.trig_coordinates, std::move(poly));
  res.seconds = Seconds(t0);
  return res;
}

void AppendFitData(FitData* a, const FitData& b) {
  auto add = [](auto& x, const auto& y) { x.insert(x.end(), y.begin(), y.end()); };
  add(a->decrease_states, b.decrease_states);
  add(a->cost_states, b.cost_states);
  add(a->costs, b.costs);
  add(a->outside_states, b.outside_states);
  a->trajectories += b.trajectories;
  a->converged += b.converged;
}

FitCheck CheckFit(const LyapunovCandidate& V, const VectorField& field,
                  const std::vector<Eigen::VectorXd>& states, double eps) {
  FitCheck c;
  c.worst_ratio = -std::numeric_limits<double>::infinity();
  c.min_v_over_r2 = std::numeric_limits<double>::infinity();
  for (const auto& x : states) {
    const double r2 = x.squaredNorm();
    if (r2 == 0) continue;
    ++c.states;
    const double v = V.Value(x);
    const double vdot = LyapunovDerivative(V, field, x);
    const double ratio = (vdot + eps * v) / r2;
    c.worst_ratio = std::max(c.worst_ratio, ratio);
    c.min_v_over_r2 = std::min(c.min_v_over_r2, v / r2);
    if (vdot <= -eps * v)
      ++c.decrease_satisfied;
    else
      ++c.decrease_violated;
  }
  return c;
}

}  // namespace etsdre
