#include "etsdre/synthesis/tuning/nlopt_search.h"

#include <algorithm>
#include <nlopt.hpp>
#include <stdexcept>

namespace etsdre {
namespace {

// NLopt asks for the objective and each constraint separately at the same point: one
// simulation serves them all.
struct CachedObjective {
  const CubeObjective& f;
  std::vector<double> last_z;
  Evaluation last;
  int evaluations = 0;
  const Evaluation& At(const std::vector<double>& z) {
    if (z != last_z || evaluations == 0) {
      last = f(z);
      last_z = z;
      ++evaluations;
    }
    return last;
  }
};

struct Context {
  CachedObjective* cache;
  const LocalPolishOptions* o;
};

double Objective(const std::vector<double>& z, std::vector<double>&, void* data) {
  auto* c = static_cast<Context*>(data);
  const Evaluation& e = c->cache->At(z);
  if (c->o->method == "cobyla") return e.objective / c->o->cost_scale;
  return PenalizedObjective(e, c->o->budget, c->o->cost_scale);
}
double RateConstraint(const std::vector<double>& z, std::vector<double>&, void* data) {
  auto* c = static_cast<Context*>(data);
  return c->cache->At(z).rate - c->o->budget;
}
double ViolationConstraint(const std::vector<double>& z, std::vector<double>&, void* data) {
  auto* c = static_cast<Context*>(data);
  return c->cache->At(z).violation;
}

nlopt::algorithm Algorithm(const std::string& m) {
  if (m == "cobyla") return nlopt::LN_COBYLA;
  if (m == "sbplx") return nlopt::LN_SBPLX;
  if (m == "bobyqa") return nlopt::LN_BOBYQA;
  if (m == "neldermead") return nlopt::LN_NELDERMEAD;
  throw std::invalid_argument("tune: unknown local method '" + m + "'");
}

}  // namespace

double PenalizedObjective(const Evaluation& e, double budget, double cost_scale) {
  const double excess = std::max(0.0, e.rate - budget);
  const double bad = e.violation + excess;
  return std::min(e.objective / cost_scale, 1e3) + 100 * bad + (bad > 0 ? 1.0 : 0.0);
}

int NloptPolish(const CubeObjective& f, std::vector<double> z0, const LocalPolishOptions& o) {
  const unsigned d = static_cast<unsigned>(z0.size());
  if (d == 0 || o.max_evaluations <= 0) return 0;
  CachedObjective cache{f, {}, {}, 0};
  Context ctx{&cache, &o};
  nlopt::opt opt(Algorithm(o.method), d);
  opt.set_lower_bounds(std::vector<double>(d, 0.0));
  opt.set_upper_bounds(std::vector<double>(d, 1.0));
  opt.set_min_objective(&Objective, &ctx);
  if (o.method == "cobyla") {
    opt.add_inequality_constraint(&RateConstraint, &ctx, 0.0);
    opt.add_inequality_constraint(&ViolationConstraint, &ctx, 0.0);
  }
  opt.set_initial_step(std::vector<double>(d, o.step));
  opt.set_maxeval(o.max_evaluations);
  opt.set_xtol_abs(o.xtol);
  for (double& z : z0) z = std::clamp(z, 0.0, 1.0);
  double value = 0;
  try {
    opt.optimize(z0, value);
  } catch (const nlopt::roundoff_limited&) {
  } catch (const nlopt::forced_stop&) {
  } catch (const std::runtime_error&) {
    // NLopt's generic failure (e.g. a degenerate simplex): the evaluations so far count.
  }
  return cache.evaluations;
}

}  // namespace etsdre
