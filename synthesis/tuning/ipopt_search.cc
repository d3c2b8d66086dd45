#include "etsdre/synthesis/tuning/ipopt_search.h"

#include <algorithm>
#include <coin/IpIpoptApplication.hpp>
#include <coin/IpTNLP.hpp>

namespace etsdre {
namespace {

using Ipopt::Index;
using Ipopt::Number;

class FiniteDifferenceNlp : public Ipopt::TNLP {
 public:
  FiniteDifferenceNlp(const SmoothProblem& p, std::vector<double> z0, double h)
      : p_(p), z0_(std::move(z0)), h_(h) {}

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = p_.dimension;
    m = p_.constraints;
    nnz_jac_g = n * m;
    nnz_h_lag = 0;
    index_style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l,
                       Number* g_u) override {
    std::fill(x_l, x_l + n, 0.0);
    std::fill(x_u, x_u + n, 1.0);
    std::fill(g_l, g_l + m, -1e19);
    std::fill(g_u, g_u + m, 0.0);
    return true;
  }
  bool get_starting_point(Index n, bool, Number* x, bool, Number*, Number*, Index, bool,
                          Number*) override {
    for (Index i = 0; i < n; ++i) x[i] = std::clamp(z0_[i], 0.0, 1.0);
    return true;
  }
  bool eval_f(Index n, const Number* x, bool, Number& f) override {
    f = Values(x, n, false)[0];
    return true;
  }
  bool eval_g(Index n, const Number* x, bool, Index m, Number* g) override {
    const auto& v = Values(x, n, false);
    for (Index j = 0; j < m; ++j) g[j] = v[1 + j];
    return true;
  }
  bool eval_grad_f(Index n, const Number* x, bool, Number* grad) override {
    Values(x, n, true);
    for (Index i = 0; i < n; ++i) grad[i] = jac_[0][i];
    return true;
  }
  bool eval_jac_g(Index n, const Number* x, bool, Index m, Index, Index* iRow, Index* jCol,
                  Number* values) override {
    if (!values) {
      for (Index j = 0, k = 0; j < m; ++j)
        for (Index i = 0; i < n; ++i, ++k) {
          iRow[k] = j;
          jCol[k] = i;
        }
      return true;
    }
    Values(x, n, true);
    for (Index j = 0, k = 0; j < m; ++j)
      for (Index i = 0; i < n; ++i, ++k) values[k] = jac_[1 + j][i];
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number*,
                         const Number*, Index, const Number*, const Number*, Number obj,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    best_z_.assign(x, x + n);
    best_f_ = obj;
  }

  std::vector<double> best_z_;
  double best_f_ = 0;
  int evaluations_ = 0;

 private:
  // Values at x (one simulation); with `gradient`, also the forward differences (one batch).
  const std::vector<double>& Values(const Number* x, Index n, bool gradient) {
    std::vector<double> z(x, x + n);
    if (z != z_ || values_.empty()) {
      z_ = z;
      have_jac_ = false;
      values_ = p_.batch({z})[0];
      ++evaluations_;
    }
    if (gradient && !have_jac_) {
      std::vector<std::vector<double>> zs;
      std::vector<double> steps(n);
      for (Index i = 0; i < n; ++i) {
        std::vector<double> zi = z;
        steps[i] = z[i] + h_ <= 1.0 ? h_ : -h_;
        zi[i] += steps[i];
        zs.push_back(zi);
      }
      const auto vs = p_.batch(zs);
      evaluations_ += n;
      jac_.assign(values_.size(), std::vector<double>(n));
      for (size_t j = 0; j < values_.size(); ++j)
        for (Index i = 0; i < n; ++i) jac_[j][i] = (vs[i][j] - values_[j]) / steps[i];
      have_jac_ = true;
    }
    return values_;
  }

  const SmoothProblem& p_;
  std::vector<double> z0_, z_, values_;
  std::vector<std::vector<double>> jac_;
  bool have_jac_ = false;
  double h_;
};

const char* StatusText(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded:
      return "solve_succeeded";
    case Ipopt::Solved_To_Acceptable_Level:
      return "solved_to_acceptable_level";
    case Ipopt::Infeasible_Problem_Detected:
      return "infeasible_problem_detected";
    case Ipopt::Maximum_Iterations_Exceeded:
      return "maximum_iterations_exceeded";
    case Ipopt::Restoration_Failed:
      return "restoration_failed";
    case Ipopt::Search_Direction_Becomes_Too_Small:
      return "search_direction_too_small";
    default:
      return "failed";
  }
}

}  // namespace

IpoptOutcome IpoptMinimize(const SmoothProblem& p, std::vector<double> z0,
                           const IpoptSearchOptions& o) {
  IpoptOutcome out;
  Ipopt::SmartPtr<FiniteDifferenceNlp> nlp = new FiniteDifferenceNlp(p, z0, o.fd_step);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetStringValue("hessian_approximation", "limited-memory");
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetIntegerValue("print_level", o.print_level);
  app->Options()->SetIntegerValue("max_iter", o.max_iterations);
  app->Options()->SetNumericValue("tol", o.tol);
  app->Options()->SetNumericValue("acceptable_tol", 10 * o.tol);
  app->Options()->SetStringValue("mu_strategy", "adaptive");
  if (app->Initialize() != Ipopt::Solve_Succeeded) {
    out.status = "ipopt_initialize_failed";
    out.z = z0;
    return out;
  }
  const Ipopt::ApplicationReturnStatus s =
      app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(nlp)));
  out.status = StatusText(s);
  out.z = nlp->best_z_.empty() ? z0 : nlp->best_z_;
  out.f = nlp->best_f_;
  out.evaluations = nlp->evaluations_;
  return out;
}

}  // namespace etsdre
