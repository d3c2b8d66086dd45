#include "etsdre/synthesis/tuning/tune_spec.h"

#include <cmath>
#include <functional>
#include <limits>

#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/synthesis/scenario/strict_yaml.h"

namespace etsdre {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The strict mapping reader with the tune section's two additions: every number must be finite,
// and a searched parameter is a fixed number or a range {min, max, scale}.
class Reader : public StrictYamlMap {
 public:
  using StrictYamlMap::StrictYamlMap;
  // A finite number at the full key `key` for which ok holds.
  double Number(const YAML::Node& n, const std::string& key, const std::string& expect,
                const std::function<bool(double)>& ok) const {
    const double v = ParseNumber(n, key, expect);
    if (!std::isfinite(v) || !ok(v))
      Fail(key, "expected " + expect + ", got " + n.as<std::string>());
    return v;
  }
  double Num(const std::string& k, double def, const std::string& expect,
             const std::function<bool(double)>& ok) {
    const YAML::Node n = Get(k);
    return n ? Number(n, Key(k), expect, ok) : def;
  }
  // A fixed number, or {min, max, scale}. `ok` checks each bound/value.
  TuneRange Range(const std::string& k, bool default_log, const std::string& expect,
                  const std::function<bool(double)>& ok) {
    TuneRange r;
    r.value = kNaN;
    r.log = default_log;
    const YAML::Node n = Get(k);
    if (!n) return r;
    const std::string key = Key(k);
    if (n.IsScalar()) {
      r.value = Number(n, key, expect, ok);
      return r;
    }
    Reader m(n, key, source());
    const YAML::Node lo = m.Get("min"), hi = m.Get("max");
    if (!lo || !hi) Fail(key, "expected a number (fixed) or a mapping {min, max[, scale]}");
    r.free = true;
    r.lower = Number(lo, key + ".min", expect, ok);
    r.upper = Number(hi, key + ".max", expect, ok);
    if (!(r.upper > r.lower)) Fail(key + ".max", "expected max > min");
    r.log = m.Choice("scale", default_log ? "log" : "linear", {"log", "linear"}) == "log";
    if (r.log && !(r.lower > 0)) Fail(key + ".min", "expected min > 0 on a log scale");
    m.Finish();
    return r;
  }
};

}  // namespace

int TuneSpec::Dimension(int num_factorizations) const {
  int d = 0;
  for (const TuneRange* r : {&sigma, &gamma_ratio, &alpha, &Q, &R, &sampling_time}) d += r->free;
  if (free_factorization) d += std::max(0, num_factorizations - 1);
  return d;
}

TuneSpec ParseTuneSpec(const YAML::Node& tune, const std::string& source) {
  TuneSpec s;
  Reader top(tune, "tune", source);
  s.objective = top.Choice("objective", s.objective, {"cost", "mse"});
  auto positive = [](double v) { return v > 0; };
  {
    Reader p(top.Get("parameters"), "tune.parameters", source);
    s.sigma =
        p.Range("sigma", false, "a number in (0, 1]", [](double v) { return v > 0 && v <= 1; });
    s.gamma_ratio = p.Range("gamma_ratio", true, "a ratio gamma / gamma*(X0) > 1",
                            [](double v) { return v > 1; });
    s.alpha = p.Range("alpha", true, "a number >= 0", [](double v) { return v >= 0; });
    s.Q = p.Range("Q", true, "a positive weight", positive);
    s.R = p.Range("R", true, "a positive weight", positive);
    s.sampling_time = p.Range("sampling_time", false, "a positive time [s]", positive);
    s.free_factorization = p.Choice("factorization", "fixed", {"free", "fixed"}) == "free";
    p.Finish();
  }
  {
    Reader c(top.Get("constraints"), "tune.constraints", source);
    s.max_infeasible = c.Int("max_infeasible", s.max_infeasible, 0, 1000000);
    s.tracked_at_end = c.Bool("tracked_at_end", s.tracked_at_end);
    s.input_bound_fraction =
        c.Num("input_bound_fraction", s.input_bound_fraction, "a fraction in (0, 1]",
              [](double v) { return v > 0 && v <= 1; });
    c.Finish();
  }
  {
    Reader f(top.Get("front"), "tune.front", source);
    s.points = f.Int("points", s.points, 1, 1000);
    auto rate = [](double v) { return v > 0 && v <= 1; };
    s.min_rate = f.Num("min_rate", s.min_rate, "a rate in (0, 1]", rate);
    s.max_rate = f.Num("max_rate", s.max_rate, "a rate in (0, 1]", rate);
    if (s.max_rate < s.min_rate) f.Fail("tune.front.max_rate", "expected max_rate >= min_rate");
    f.Finish();
  }
  {
    Reader m(top.Get("search"), "tune.search", source);
    s.method = m.Choice("method", s.method, {"nlopt", "ipopt"});
    s.explore = m.Int("explore", s.explore, 1, 10000000);
    s.local = m.Choice("local", s.local, {"cobyla", "sbplx", "bobyqa", "neldermead"});
    s.local_evaluations = m.Int("local_evaluations", s.local_evaluations, 0, 10000000);
    s.rounds = m.Int("rounds", s.rounds, 0, 100);
    s.seed = static_cast<std::uint64_t>(
        m.Num("seed", static_cast<double>(s.seed), "an integer >= 0",
              [](double v) { return v >= 0 && v == std::floor(v) && v < 9e15; }));
    s.threads = m.Int("threads", s.threads, 0, 1024);
    m.Finish();
  }
  {
    Reader r(top.Get("robust"), "tune.robust", source);
    s.robust_plants = r.Int("plants", s.robust_plants, 0, 10000);
    s.robust_spread = r.Num("spread", s.robust_spread, "a relative spread in [0, 1)",
                            [](double v) { return v >= 0 && v < 1; });
    s.robust_seed = static_cast<std::uint64_t>(
        r.Num("seed", static_cast<double>(s.robust_seed), "an integer >= 0",
              [](double v) { return v >= 0 && v == std::floor(v) && v < 9e15; }));
    s.robust_aggregate = r.Choice("aggregate", s.robust_aggregate, {"max", "mean"});
    r.Finish();
  }
  {
    const YAML::Node refs = top.Get("reference_sigmas");
    if (refs) {
      if (!refs.IsSequence())
        top.Fail("tune.reference_sigmas", "expected a list of sigmas in (0, 1]");
      s.reference_sigmas.clear();
      for (size_t i = 0; i < refs.size(); ++i)
        s.reference_sigmas.push_back(
            top.Number(refs[i], "tune.reference_sigmas[" + std::to_string(i) + "]",
                       "a number in (0, 1]", [](double v) { return v > 0 && v <= 1; }));
    }
  }
  top.Finish();
  return s;
}

}  // namespace etsdre
