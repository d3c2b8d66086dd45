#include "etsdre/verify/roa/level_set.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <coin/IpIpoptApplication.hpp>
#include <coin/IpTNLP.hpp>
#include <nlopt.hpp>
#include <random>
#include <stdexcept>

#include "etsdre/synthesis/common/random.h"

namespace etsdre {

const char* ToString(LevelSetStatus s) {
  switch (s) {
    case LevelSetStatus::kOk:
      return "ok";
    case LevelSetStatus::kNoCrossing:
      return "no_crossing";
    case LevelSetStatus::kFailed:
      break;
  }
  return "failed";
}
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kNoCrossing = 1e30;  // NLopt objective for rays without a crossing

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

struct Domain {
  Eigen::VectorXd lo, hi;
  /// Largest r with r d in the box (d unit).
  double RayLimit(const VecRef& d) const {
    double r = kInf;
    for (int i = 0; i < d.size(); ++i) {
      if (d[i] > 0) r = std::min(r, hi[i] / d[i]);
      if (d[i] < 0) r = std::min(r, lo[i] / d[i]);
    }
    return r;
  }
};

Domain MakeDomain(int n, const LevelSetOptions& o) {
  Domain D;
  if (o.domain_lower.empty()) {
    D.lo = Eigen::VectorXd::Constant(n, -o.default_domain_radius);
    D.hi = Eigen::VectorXd::Constant(n, o.default_domain_radius);
  } else {
    D.lo = Eigen::Map<const Eigen::VectorXd>(o.domain_lower.data(), n);
    D.hi = Eigen::Map<const Eigen::VectorXd>(o.domain_upper.data(), n);
  }
  return D;
}

// Evaluates V, Vdot and their gradients at one point.
struct Evaluator {
  const VectorField& g;
  const LyapunovCandidate& V;
  Eigen::VectorXd gx, grad;
  Eigen::MatrixXd J, H;
  Evaluator(const VectorField& field, const LyapunovCandidate& cand)
      : g(field),
        V(cand),
        gx(field.dim()),
        grad(field.dim()),
        J(field.dim(), field.dim()),
        H(field.dim(), field.dim()) {}
  bool Vdot(const VecRef& x, double* vdot) {
    if (!g.Eval(x, gx)) return false;
    V.Gradient(x, grad);
    *vdot = grad.dot(gx);
    return std::isfinite(*vdot);
  }
  // grad Vdot = Hess V g + (dg/dx)^T grad V.
  bool VdotGradient(const VecRef& x, VecOut out) {
    if (!g.Eval(x, gx) || !g.Jacobian(x, J)) return false;
    V.Gradient(x, grad);
    V.Hessian(x, H);
    out = H * gx + J.transpose() * grad;
    return out.allFinite();
  }
  // The constraint Ipopt sees is the normalized h(x) = Vdot(x) / |x|^2 (Vdot = O(|x|^2) near the
  // origin: unnormalized, points near r_min would look feasible within the tolerance).
  bool Constraint(const VecRef& x, double* h) {
    if (!Vdot(x, h)) return false;
    *h /= x.squaredNorm();
    return true;
  }
  bool ConstraintGradient(const VecRef& x, VecOut out) {
    double vd = 0;
    if (!Vdot(x, &vd) || !VdotGradient(x, out)) return false;
    const double r2 = x.squaredNorm();
    out = out / r2 - (2 * vd / (r2 * r2)) * x;
    return out.allFinite();
  }
  // Hessian of h: central differences of its exact gradient.
  bool ConstraintHessian(const VecRef& x, MatOut out) {
    const int n = static_cast<int>(x.size());
    Eigen::VectorXd xp = x, gp(n), gm(n);
    for (int j = 0; j < n; ++j) {
      const double h = 1e-5 * (1.0 + std::abs(x[j]));
      xp[j] = x[j] + h;
      if (!ConstraintGradient(xp, gp)) return false;
      xp[j] = x[j] - h;
      if (!ConstraintGradient(xp, gm)) return false;
      xp[j] = x[j];
      out.col(j) = (gp - gm) / (2 * h);
    }
    out = (0.5 * (out + out.transpose())).eval();
    return out.allFinite();
  }
};

// ---- Ipopt: min V(x) s.t. Vdot(x) >= 0, |x|^2 >= r_min^2, x in D ----
class LevelSetNlp final : public Ipopt::TNLP {
 public:
  LevelSetNlp(Evaluator& ev, const Domain& D, double r_min, const Eigen::VectorXd& x0, bool hessian)
      : x_(x0), ev_(ev), D_(D), r_min_(r_min), x0_(x0), hessian_(hessian) {}
  using Index = Ipopt::Index;
  using Number = Ipopt::Number;

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h,
                    IndexStyleEnum& style) override {
    n = static_cast<Index>(x0_.size());
    m = 2;
    nnz_jac = 2 * n;
    nnz_h = hessian_ ? n * (n + 1) / 2 : 0;
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Index n, Number* xl, Number* xu, Index, Number* gl, Number* gu) override {
    for (Index i = 0; i < n; ++i) {
      xl[i] = D_.lo[i];
      xu[i] = D_.hi[i];
    }
    gl[0] = 0.0;
    gu[0] = 2e19;
    gl[1] = r_min_ * r_min_;
    gu[1] = 2e19;
    return true;
  }
  bool get_starting_point(Index n, bool, Number* x, bool, Number*, Number*, Index, bool,
                          Number*) override {
    for (Index i = 0; i < n; ++i) x[i] = x0_[i];
    return true;
  }
  bool eval_f(Index n, const Number* x, bool, Number& f) override {
    f = ev_.V.Value(Map(x, n));
    return std::isfinite(f);
  }
  bool eval_grad_f(Index n, const Number* x, bool, Number* gf) override {
    Eigen::Map<Eigen::VectorXd> out(gf, n);
    ev_.V.Gradient(Map(x, n), out);
    return out.allFinite();
  }
  bool eval_g(Index n, const Number* x, bool, Index, Number* g) override {
    const auto xv = Map(x, n);
    if (!ev_.Constraint(xv, &g[0])) return false;
    g[1] = xv.squaredNorm();
    return true;
  }
  bool eval_jac_g(Index n, const Number* x, bool, Index, Index, Index* iRow, Index* jCol,
                  Number* values) override {
    if (values == nullptr) {
      for (Index i = 0; i < n; ++i) {
        iRow[i] = 0;
        jCol[i] = i;
        iRow[n + i] = 1;
        jCol[n + i] = i;
      }
      return true;
    }
    const auto xv = Map(x, n);
    Eigen::Map<Eigen::VectorXd> row0(values, n);
    if (!ev_.ConstraintGradient(xv, row0)) return false;
    for (Index i = 0; i < n; ++i) values[n + i] = 2 * x[i];
    return true;
  }
  bool eval_h(Index n, const Number* x, bool, Number sigma, Index, const Number* lambda, bool,
              Index, Index* iRow, Index* jCol, Number* values) override {
    if (!hessian_) return false;
    Index k = 0;
    if (values == nullptr) {
      for (Index i = 0; i < n; ++i)
        for (Index j = 0; j <= i; ++j, ++k) {
          iRow[k] = i;
          jCol[k] = j;
        }
      return true;
    }
    const auto xv = Map(x, n);
    Eigen::MatrixXd HV(n, n), HD(n, n);
    ev_.V.Hessian(xv, HV);
    if (!ev_.ConstraintHessian(xv, HD)) return false;
    const Eigen::MatrixXd L =
        sigma * HV + lambda[0] * HD + 2 * lambda[1] * Eigen::MatrixXd::Identity(n, n);
    for (Index i = 0; i < n; ++i)
      for (Index j = 0; j <= i; ++j) values[k++] = L(i, j);
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn status, Index n, const Number* x, const Number*,
                         const Number*, Index, const Number*, const Number*, Number obj,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    status_ = status;
    x_ = Map(x, n);
    obj_ = obj;
  }

  Ipopt::SolverReturn status_ = Ipopt::INTERNAL_ERROR;
  Eigen::VectorXd x_;
  double obj_ = kNaN;

 private:
  static Eigen::Map<const Eigen::VectorXd> Map(const Number* x, Index n) {
    return Eigen::Map<const Eigen::VectorXd>(x, n);
  }
  Evaluator& ev_;
  const Domain& D_;
  double r_min_;
  Eigen::VectorXd x0_;
  bool hessian_;
};

Eigen::VectorXd RandomDirection(int n, std::mt19937_64& rng) {
  std::normal_distribution<double> N(0.0, 1.0);
  Eigen::VectorXd d(n);
  do {
    for (int i = 0; i < n; ++i) d[i] = N(rng);
  } while (d.norm() < 1e-12);
  return d.normalized();
}

// Unit vector from n-1 hyperspherical angles.
Eigen::VectorXd FromAngles(const double* a, int n) {
  Eigen::VectorXd d(n);
  double s = 1.0;
  for (int i = 0; i < n - 1; ++i) {
    d[i] = s * std::cos(a[i]);
    s *= std::sin(a[i]);
  }
  d[n - 1] = s;
  return d;
}

struct RadialProblem {
  const VectorField& g;
  const LyapunovCandidate& V;
  const Domain& D;
  const LevelSetOptions& o;
  int evaluations = 0;
  double best = kInf;
  Eigen::VectorXd best_x;
  double operator()(const Eigen::VectorXd& d) {
    ++evaluations;
    const double r_hi = D.RayLimit(d);
    if (!(r_hi > o.r_min)) return kNoCrossing;
    const double r = FirstDecreaseFailure(g, V, d, o.r_min, r_hi, o.ray_points);
    if (!std::isfinite(r)) return kNoCrossing;
    const double c = V.Value(r * d);
    if (!std::isfinite(c)) return kNoCrossing;
    if (c < best) {
      best = c;
      best_x = r * d;
    }
    return c;
  }
};

NloptCheck RunNlopt(const VectorField& g, const LyapunovCandidate& V, const Domain& D,
                    const LevelSetOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  NloptCheck out;
  out.ran = true;
  const int n = g.dim();
  RadialProblem prob{g, V, D, o, 0, kInf, Eigen::VectorXd()};
  if (n == 1) {
    out.algorithm = "both rays (n = 1)";
    for (double s : {-1.0, 1.0}) prob(Eigen::VectorXd::Constant(1, s));
  } else {
    const int k = n - 1;
    std::vector<double> lo(k, 0.0), hi(k, M_PI);
    hi[k - 1] = 2 * M_PI;
    auto f = [](unsigned dim, const double* a, double*, void* data) -> double {
      auto* p = static_cast<RadialProblem*>(data);
      return (*p)(FromAngles(a, static_cast<int>(dim) + 1));
    };
    std::vector<double> a(k);
    for (int i = 0; i < k; ++i) a[i] = 0.5 * (lo[i] + hi[i]);
    double fval = 0;
    try {
      nlopt::opt global(nlopt::GN_DIRECT_L, k);
      global.set_lower_bounds(lo);
      global.set_upper_bounds(hi);
      global.set_min_objective(f, &prob);
      global.set_maxeval(std::max(10, o.nlopt_max_evaluations * 4 / 5));
      global.optimize(a, fval);
    } catch (const std::exception&) {
      // roundoff-limited or maxeval: the best point seen is kept
    }
    if (prob.best_x.size() == n) {
      // Polish from the best direction.
      const Eigen::VectorXd d0 = prob.best_x.normalized();
      // Angles of d0.
      double rest = 1.0;
      for (int i = 0; i < k; ++i) {
        const double ci = std::clamp(d0[i] / std::max(rest, 1e-300), -1.0, 1.0);
        a[i] = std::acos(ci);
        rest *= std::sin(a[i]);
      }
      if (d0[n - 1] < 0 && k >= 1) a[k - 1] = 2 * M_PI - a[k - 1];
      try {
        nlopt::opt local(nlopt::LN_BOBYQA, k);
        local.set_lower_bounds(lo);
        local.set_upper_bounds(hi);
        local.set_min_objective(f, &prob);
        local.set_maxeval(std::max(10, o.nlopt_max_evaluations / 5));
        local.set_xtol_rel(1e-10);
        local.optimize(a, fval);
      } catch (const std::exception&) {
      }
    }
    out.algorithm = "GN_DIRECT_L + LN_BOBYQA (radial form)";
  }
  out.evaluations = prob.evaluations;
  if (prob.best_x.size() == n) {
    out.c_star = prob.best;
    out.minimizer = prob.best_x;
  }
  out.seconds = Seconds(t0);
  return out;
}

}  // namespace

bool LevelSetOptions::IsValid(int n, std::string* error) const {
  auto fail = [&](const std::string& w) {
    if (error) *error = w;
    return false;
  };
  if (!(r_min > 0) || !std::isfinite(r_min)) return fail("r_min: expected a positive number");
  if (domain_lower.size() != domain_upper.size())
    return fail("domain: lower and upper must have the same size");
  if (!domain_lower.empty()) {
    if (static_cast<int>(domain_lower.size()) != n)
      return fail("domain: expected " + std::to_string(n) + " bounds");
    for (int i = 0; i < n; ++i)
      if (!(domain_lower[i] < 0 && domain_upper[i] > 0))
        return fail(
            "domain: expected lower < 0 < upper in every coordinate (the box must contain "
            "the equilibrium)");
  }
  if (!(default_domain_radius > 0)) return fail("default_domain_radius: expected > 0");
  if (starts < 1) return fail("starts: expected >= 1");
  if (ipopt_max_iterations < 1) return fail("ipopt_max_iterations: expected >= 1");
  if (!(ipopt_tolerance > 0)) return fail("ipopt_tolerance: expected > 0");
  if (!(agreement_tolerance > 0)) return fail("agreement_tolerance: expected > 0");
  if (nlopt_max_evaluations < 10) return fail("nlopt_max_evaluations: expected >= 10");
  if (ray_points < 4) return fail("ray_points: expected >= 4");
  return true;
}

double FirstDecreaseFailure(const VectorField& g, const LyapunovCandidate& V, const VecRef& d,
                            double r_lo, double r_hi, int points, double rel_tol) {
  Evaluator ev(g, V);
  auto bad = [&](double r) {
    double vd = 0;
    // Where the field or V is undefined the decrease condition is not established.
    return !ev.Vdot(r * d, &vd) || vd >= 0;
  };
  const double ratio = std::pow(r_hi / r_lo, 1.0 / (points - 1));
  double prev = 0;
  double r = r_lo;
  for (int i = 0; i < points; ++i, prev = r, r *= ratio) {
    if (i == points - 1) r = r_hi;
    if (!bad(r)) continue;
    if (i == 0) return r_lo;
    double a = prev, b = r;
    while (b - a > rel_tol * b) {
      const double mid = 0.5 * (a + b);
      (bad(mid) ? b : a) = mid;
    }
    return b;
  }
  return kInf;
}

namespace {

// Bisection of V(r d) = c on [a, b], V(a d) < c <= V(b d).
double BisectLevel(const LyapunovCandidate& V, const VecRef& d, double c, double a, double b) {
  for (int i = 0; i < 100 && b - a > 1e-12 * b; ++i) {
    const double mid = 0.5 * (a + b);
    (V.Value(mid * d) < c ? a : b) = mid;
  }
  return 0.5 * (a + b);
}

// LevelRadius's bracket: [a, b] with V(a d) < c <= V(b d), b doubling from min(1, r_max); false
// when V stays below c up to r_max.
bool DoublingBracket(const LyapunovCandidate& V, const VecRef& d, double c, double r_max, double* a,
                     double* b) {
  *a = 0;
  *b = std::min(1.0, r_max);
  while (V.Value(*b * d) < c) {
    *a = *b;
    if (*b >= r_max) return false;
    *b = std::min(2 * *b, r_max);
  }
  return true;
}

}  // namespace

double LevelRadius(const LyapunovCandidate& V, const VecRef& d, double c, double r_max) {
  double a, b;
  if (!DoublingBracket(V, d, c, r_max, &a, &b)) return kInf;
  return BisectLevel(V, d, c, a, b);
}

double FirstLevelRadius(const LyapunovCandidate& V, const VecRef& d, double c, double r_max,
                        int points) {
  double a, b;
  if (!DoublingBracket(V, d, c, r_max, &a, &b)) return kInf;
  double lo = 0;
  for (int k = 1; k <= points && a > 0; ++k) {
    const double r = a * k / points;
    if (V.Value(r * d) >= c) return BisectLevel(V, d, c, lo, r);
    lo = r;
  }
  return BisectLevel(V, d, c, a, b);
}

LevelSetResult FindLevelSet(const VectorField& g, const LyapunovCandidate& V,
                            const LevelSetOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  const int n = g.dim();
  if (V.dim() != n)
    throw std::invalid_argument("FindLevelSet: V has dimension " + std::to_string(V.dim()) +
                                ", the field " + std::to_string(n));
  std::string err;
  if (!o.IsValid(n, &err)) throw std::invalid_argument("LevelSetOptions: " + err);
  const Domain D = MakeDomain(n, o);
  LevelSetResult res;
  res.exact_derivatives = V.exact_derivatives() && g.exact_jacobian();
  res.starts = o.starts;

  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");
  // Exact V and field derivatives: Newton steps with the Hessian of the Lagrangian (Hess Vdot by
  // central differences of its exact gradient). Otherwise limited-memory quasi-Newton.
  const bool exact_hessian = res.exact_derivatives;
  app->Options()->SetStringValue("hessian_approximation",
                                 exact_hessian ? "exact" : "limited-memory");
  app->Options()->SetIntegerValue("max_iter", o.ipopt_max_iterations);
  app->Options()->SetNumericValue("tol", o.ipopt_tolerance);
  app->Options()->SetNumericValue("constr_viol_tol", 1e-10);
  app->Options()->SetStringValue("mu_strategy", "adaptive");
  if (app->Initialize() != Ipopt::Solve_Succeeded) {
    res.message = "Ipopt failed to initialize";
    res.seconds = Seconds(t0);
    return res;
  }

  std::mt19937_64 rng(SplitMix64(o.seed));
  const double r_top = std::min(D.hi.minCoeff(), -D.lo.maxCoeff());
  const double r_bottom = std::min(std::max(10 * o.r_min, 1e-2 * r_top), r_top);
  Evaluator ev(g, V);
  std::vector<Eigen::VectorXd> solutions;
  double best = kInf;
  for (int k = 0; k < o.starts; ++k) {
    // Start on the ray's first decrease failure (a feasible point) when there is one, else on a
    // sphere of log-spaced radius.
    const Eigen::VectorXd d = RandomDirection(n, rng);
    const double r_ray = FirstDecreaseFailure(g, V, d, o.r_min, D.RayLimit(d), o.ray_points);
    const double frac = o.starts == 1 ? 0.5 : static_cast<double>(k % 8) / 7.0;
    const double r = std::isfinite(r_ray) ? r_ray * (1 + 1e-6)
                                          : r_bottom * std::pow(r_top / r_bottom, frac) * 0.9;
    const Eigen::VectorXd x0 = r * d;
    Ipopt::SmartPtr<LevelSetNlp> nlp = new LevelSetNlp(ev, D, o.r_min, x0, exact_hessian);
    app->OptimizeTNLP(nlp);
    const bool ok =
        nlp->status_ == Ipopt::SUCCESS || nlp->status_ == Ipopt::STOP_AT_ACCEPTABLE_POINT;
    if (!ok) continue;
    // Feasibility check independent of Ipopt's scaling.
    double h = 0;
    if (!ev.Constraint(nlp->x_, &h) || h < -o.feasibility_tolerance ||
        nlp->x_.norm() < o.r_min * (1 - 1e-6))
      continue;
    const double c = V.Value(nlp->x_);
    ++res.starts_converged;
    res.start_values.push_back(c);
    if (c < best) {
      best = c;
      res.minimizer = nlp->x_;
    }
  }
  if (res.starts_converged > 0) {
    res.c_star = best;
    for (double c : res.start_values)
      if (std::abs(c - best) <= o.agreement_tolerance * std::max(std::abs(best), 1e-300))
        ++res.starts_agreed;
  }
  if (o.nlopt_check) {
    res.nlopt = RunNlopt(g, V, D, o);
    // The global check may find a lower value than every Ipopt start: then it is c*.
    if (std::isfinite(res.nlopt.c_star) && std::isfinite(res.c_star))
      res.relative_disagreement = std::abs(res.c_star - res.nlopt.c_star) / std::abs(res.c_star);
    if (std::isfinite(res.nlopt.c_star) && !(res.nlopt.c_star >= res.c_star * (1 - 1e-9))) {
      if (std::isfinite(res.c_star))
        res.message = "the NLopt radial search found a lower c than every Ipopt start; ";
      res.c_star = res.nlopt.c_star;
      res.minimizer = res.nlopt.minimizer;
    }
  }
  if (std::isfinite(res.c_star)) {
    res.status = LevelSetStatus::kOk;
    res.message += "c* from " + std::to_string(res.starts_agreed) + " of " +
                   std::to_string(res.starts_converged) + " converged Ipopt starts (" +
                   std::to_string(res.starts) + " started)";
  } else if (res.starts_converged == 0 && o.nlopt_check && res.nlopt.evaluations > 0) {
    res.status = LevelSetStatus::kNoCrossing;
    res.c_star = kInf;
    res.message =
        "no point with Vdot >= 0 was found in the domain (Ipopt: no feasible start; "
        "NLopt radial scan: no crossing)";
  } else {
    res.message = "no Ipopt start converged to a feasible point";
  }
  res.seconds = Seconds(t0);
  return res;
}

}  // namespace etsdre
